//! Nonsmooth Gauss–Seidel (NSGS). SCAFFOLD: the NSGS helper replaces this file.

use crate::{Ccp, SolveError, SolveInfo, Solver};

/// Order in which contacts are visited in a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Order {
    /// 0, 1, ..., n−1 every sweep.
    Sequential,
    /// A fresh random permutation every sweep, from this seed (deterministic).
    Random {
        /// Seed of the permutation generator.
        seed: u64,
    },
}

/// NSGS settings.
#[derive(Clone, Debug, PartialEq)]
pub struct NsgsSettings {
    /// Stopping tolerance on the max-norm exact-law residual (dimensionless).
    pub tol: f64,
    /// Maximum number of sweeps.
    pub max_iter: usize,
    /// Relaxation ω ∈ (0, 2): r ← (1−ω) r_old + ω r_local.
    pub relaxation: f64,
    /// Visiting order.
    pub order: Order,
    /// Start from the impulses passed in (true) or from zero (false).
    pub warm_start: bool,
}

impl Default for NsgsSettings {
    fn default() -> Self {
        NsgsSettings { tol: 1e-10, max_iter: 10_000, relaxation: 1.0, order: Order::Sequential, warm_start: true }
    }
}

/// The NSGS solver.
#[derive(Clone, Debug, Default)]
pub struct Nsgs {
    /// Settings.
    pub settings: NsgsSettings,
}

impl Nsgs {
    /// A solver with these settings.
    pub fn new(settings: NsgsSettings) -> Self {
        Nsgs { settings }
    }
}

impl Solver for Nsgs {
    fn name(&self) -> String {
        "nsgs".into()
    }
    fn solve(&mut self, _p: &Ccp, _r: &mut [[f64; 3]]) -> Result<SolveInfo, SolveError> {
        Err(SolveError::Unsupported { solver: self.name(), why: "scaffold: not implemented yet" })
    }
}
