//! Nonsmooth Gauss–Seidel (NSGS), the contact-dynamics (CD) method.
//!
//! One sweep visits every contact α once (in index order, alternately forward and backward, or in
//! a fresh random permutation) and
//! replaces its impulse by the exact solution of its one-contact problem with all other impulses
//! frozen,
//!
//! ```text
//!   u_α = W_αα r̃_α + q_loc,   q_loc = u_α(current) − W_αα r̃_α(current),
//!   r̃_α ← (1 − ω) r̃_α + ω · solve_local(law_α, W_αα, q_loc),
//! ```
//!
//! see [`local`] for the closed-form case enumeration of the exact Coulomb / De Saxcé law. In the
//! Jacobian form the body velocities `v = v_free + M⁻¹ Hᵀ r̃` are kept and updated by each
//! increment, so a visit is O(1) and no Delassus matrix is formed; in the Delassus form
//! `u_α = q_α + Σ_β W_αβ r̃_β` is a block-row product.
//!
//! **Stopping criterion** (max norm, so that no single contact can stay unresolved behind an
//! average): at each visit, before the update, the exact-law natural map
//! `e_α = r̃_α − Π_K(r̃_α − û_α)` of the current state is evaluated (its inputs are already at
//! hand, so it costs no extra products) and
//!
//! ```text
//!   ε = max_α |e_α| / max_α max(|r̃_α|, |u_α|, |q_α|)
//! ```
//!
//! is accumulated over the sweep (`|·|` the Euclidean norm of a contact's rows,
//! `q = W·0 + q` the velocities at zero impulse). The solve stops with
//! [`Status::Converged`](crate::Status) when `ε ≤ tol` after a sweep; this is
//! [`crate::Residuals::exact_max`] evaluated Gauss–Seidel style (each contact seen in the state
//! of its visit). When it passes, `exact_max` is recomputed on the impulses themselves and the
//! solve only stops if that passes too, so `Converged` guarantees
//! `residuals(p, r).exact_max ≤ tol` for the impulses returned. The recomputation is
//! [`crate::residual::ExactMaxCheck`]: the same decision bit for bit, but a rejection stops at
//! the first contact above the tolerance. `SolveInfo::solver_residual` is then a lower bound on
//! that sweep's residual, except after the last sweep, where it is the residual itself.
//!
//! **Focus sweeps** (`NsgsSettings::focus = K`, Jacobian form). On warm-started kneading steps
//! the residual left after a few sweeps sits on a handful of contacts (measured on recorded
//! 1300-contact steps: one contact above tolerance for 750 consecutive sweeps), whose impulses
//! drift slowly through a soft local mode; every full sweep re-solves the other 99.9 % of the
//! contacts for nothing. After each full sweep in which at most a quarter of the contacts were
//! above `tol · scale`, K extra sweeps visit only those contacts and two rings of neighbours
//! (contacts sharing a moving body; walls do not couple). This is still Gauss–Seidel on the
//! same problem (each visit the exact local solve), only with a non-uniform visiting schedule,
//! and convergence is judged on full sweeps only, so `Converged` keeps its meaning. The work is
//! reported as sweep equivalents in `SolveInfo::inner_iterations`.
//!
//! **Accelerations** (issue 36, Jacobian form; the Delassus form ignores them): Anderson
//! acceleration of the sweep map with a safeguard ([`anderson`], `NsgsSettings::anderson`,
//! modifier `aaM`), and a truncated coarse correction every K sweeps: one sparse LDLᵀ solve on
//! the subspace where the law is smooth in the sweep's current cases, projected and
//! line-searched in the relaxed energy with the De Saxcé shift frozen ([`coarse`],
//! `NsgsSettings::coarse`, modifier `cK`, proximal weight `pX`). Both change the iterate
//! between sweeps only; the stopping test is made on the sweeps as before, so `Converged`
//! keeps its guarantee. Measured in `notes/fast-solver.md`.

pub(crate) mod anderson;
pub(crate) mod coarse;
pub mod local;
pub(crate) mod sweep;

pub use local::solve_local;

use std::time::Instant;

use crate::error::SettingsError;
use crate::problem::Operator;
use crate::rng::SplitMix64;
use crate::settings::{
    RANDOM_ORDER_SEED, SolverSettings, has_suffix, settings_basics, suffix_number, unknown_modifier,
};
use crate::status::Status;
use crate::{Ccp, SolveError, SolveInfo, Solver};
use sweep::Workspace;

/// Rings of neighbours added around the contacts above tolerance in a focus sweep.
const FOCUS_RINGS: usize = 2;

/// Order in which contacts are visited in a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Order {
    /// 0, 1, ..., n−1 every sweep.
    Sequential,
    /// Symmetric Gauss–Seidel: 0, 1, ..., n−1 on odd sweeps, n−1, ..., 0 on even ones, so that
    /// a correction travels through the whole contact list in one of every two sweeps whichever
    /// way it has to go.
    Symmetric,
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
    /// Focus sweeps (Jacobian form; 0 = off): after each full sweep that leaves at most a
    /// quarter of the contacts above the tolerance, this many extra sweeps over those contacts
    /// and two rings of their neighbours. Convergence is still judged on full sweeps only.
    pub focus: usize,
    /// Anderson acceleration of the sweep map (Jacobian form; 0 = off): the depth `m` of its
    /// history ([`anderson`]). Modifier `aaM`.
    pub anderson: usize,
    /// Truncated coarse correction (Jacobian form; 0 = off): one after every this many full
    /// sweeps ([`coarse`]). Modifier `cK`.
    pub coarse: usize,
    /// Proximal weight of the coarse correction, relative to each unknown's diagonal.
    /// Modifier `pX`.
    pub coarse_prox: f64,
    /// Inexact coarse solves (0 = off, every correction factorises): at most this many CG
    /// iterations preconditioned by the last factorisation, kept across corrections and solves
    /// while the contact pattern stays; a fresh factorisation only when CG stops at the cap
    /// or the pattern changes ([`coarse`]). Modifier `iK`.
    pub coarse_pcg: usize,
}

/// Default proximal weight of the coarse correction ([`NsgsSettings::coarse_prox`]).
pub const COARSE_PROX: f64 = 1e-2;

impl Default for NsgsSettings {
    fn default() -> Self {
        NsgsSettings {
            tol: 1e-10,
            max_iter: 10_000,
            relaxation: 1.0,
            order: Order::Sequential,
            warm_start: true,
            focus: 0,
            anderson: 0,
            coarse: 0,
            coarse_prox: COARSE_PROX,
            coarse_pcg: 0,
        }
    }
}

impl NsgsSettings {
    /// Check the settings: `tol` finite and > 0, `max_iter ≥ 1`, `0 < relaxation < 2`.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(self.tol.is_finite() && self.tol > 0.0) {
            return Err(SettingsError::OutOfRange {
                name: "tol",
                value: self.tol.to_string(),
                why: "must be finite and > 0",
            });
        }
        if self.max_iter < 1 {
            return Err(SettingsError::OutOfRange {
                name: "max_iter",
                value: self.max_iter.to_string(),
                why: "must be at least 1",
            });
        }
        if !(self.relaxation > 0.0 && self.relaxation < 2.0) {
            return Err(SettingsError::OutOfRange {
                name: "relaxation",
                value: self.relaxation.to_string(),
                why: "must lie in (0, 2)",
            });
        }
        if !(self.coarse_prox.is_finite() && self.coarse_prox >= 0.0) {
            return Err(SettingsError::OutOfRange {
                name: "coarse_prox",
                value: self.coarse_prox.to_string(),
                why: "must be finite and >= 0",
            });
        }
        Ok(())
    }
}

impl SolverSettings for NsgsSettings {
    settings_basics!(Nsgs);
    fn name(&self) -> &'static str {
        "nsgs"
    }
    fn set_max_iter(&mut self, max_iter: usize) {
        self.max_iter = max_iter;
    }
    fn apply_modifier(&mut self, m: &str) -> Result<(), String> {
        match m {
            "cold" => self.warm_start = false,
            "sym" => self.order = Order::Symmetric,
            "random" => {
                self.order = Order::Random {
                    seed: RANDOM_ORDER_SEED,
                }
            }
            a if has_suffix(a, "aa") => {
                self.anderson = suffix_number(a, "aa", "anderson depth", "aaDEPTH")?
            }
            c if has_suffix(c, "c") => {
                self.coarse = suffix_number(c, "c", "coarse period", "cSWEEPS")?
            }
            x if has_suffix(x, "p") => {
                self.coarse_prox = suffix_number(x, "p", "proximal weight", "pNUMBER")?
            }
            i if has_suffix(i, "i") => {
                self.coarse_pcg = suffix_number(i, "i", "inexact coarse solve", "iCG_ITERATIONS")?
            }
            f if has_suffix(f, "f") => self.focus = suffix_number(f, "f", "focus", "fCOUNT")?,
            w if has_suffix(w, "w") => {
                self.relaxation = suffix_number(w, "w", "relaxation", "wNUMBER")?
            }
            _ => {
                return Err(unknown_modifier(
                    m,
                    "nsgs",
                    "cold, sym, random, fCOUNT, wNUMBER, aaDEPTH, cSWEEPS, pNUMBER, iCG_ITERATIONS",
                ));
            }
        }
        Ok(())
    }
    fn modifiers(&self) -> Vec<String> {
        let d = NsgsSettings::default();
        let mut v = Vec::new();
        if !self.warm_start {
            v.push("cold".to_string());
        }
        match self.order {
            Order::Random { .. } => v.push("random".into()),
            Order::Symmetric => v.push("sym".into()),
            Order::Sequential => {}
        }
        if self.focus != d.focus {
            v.push(format!("f{}", self.focus));
        }
        if self.relaxation != d.relaxation {
            v.push(format!("w{}", self.relaxation));
        }
        if self.anderson != d.anderson {
            v.push(format!("aa{}", self.anderson));
        }
        if self.coarse != d.coarse {
            v.push(format!("c{}", self.coarse));
        }
        if self.coarse_prox != d.coarse_prox {
            v.push(format!("p{}", self.coarse_prox));
        }
        if self.coarse_pcg != d.coarse_pcg {
            v.push(format!("i{}", self.coarse_pcg));
        }
        v
    }
}

/// The NSGS solver. Keeps its buffers across solves (no allocation once warm).
#[derive(Clone, Debug, Default)]
pub struct Nsgs {
    /// Settings.
    pub settings: NsgsSettings,
    ws: Workspace,
    aa: anderson::Anderson,
    coarse: coarse::Coarse,
    /// The iterate before the last sweep (Anderson).
    before: Vec<[f64; 3]>,
    /// The stopping test on the impulses returned.
    check: crate::residual::ExactMaxCheck,
}

impl Nsgs {
    /// A solver with these settings.
    pub fn new(settings: NsgsSettings) -> Self {
        Nsgs {
            settings,
            ..Nsgs::default()
        }
    }
}

impl Solver for Nsgs {
    fn name(&self) -> String {
        "nsgs".into()
    }

    fn tol(&self) -> f64 {
        self.settings.tol
    }

    fn set_tol(&mut self, tol: f64) {
        self.settings.tol = tol;
    }

    fn solve(&mut self, p: &Ccp, r: &mut [[f64; 3]]) -> Result<SolveInfo, SolveError> {
        let start = Instant::now();
        self.settings.validate()?;
        p.validate()?;
        let nc = p.len();
        let s = self.settings.clone();
        p.start_impulses(r, s.warm_start)?;

        match &p.op {
            Operator::Jacobian(j) => self.ws.setup_jacobian(&p.laws, j, r),
            Operator::Delassus(d) => self.ws.setup_delassus(&p.laws, d),
        }
        self.ws.init_hints(r);
        self.ws.order.clear();
        self.ws.order.extend(0..nc as u32);
        // Symmetric and random orders visit through `self.ws.order`; sequential goes 0..n.
        let permuted = s.order != Order::Sequential;
        let mut rng = SplitMix64(match s.order {
            Order::Random { seed } => seed,
            _ => 0,
        });

        let jac = match &p.op {
            Operator::Jacobian(j) => Some(j),
            Operator::Delassus(_) => None,
        };
        let use_aa = s.anderson > 0 && jac.is_some();
        if use_aa {
            self.aa.reset(s.anderson, nc);
        }
        self.coarse.begin();
        self.check.begin();
        // |f| of the sweep an extrapolated iterate came from (the safeguard's reference).
        let mut aa_reference: Option<f64> = None;
        let (mut corrections, mut coarse_taken, mut coarse_unknowns) = (0usize, 0usize, 0usize);
        let mut info = SolveInfo::new(Status::MaxIterations);
        let mut focus_visits = 0u64;
        if nc == 0 {
            info.status = Status::Converged;
            info.solver_residual = 0.0;
        }
        while nc > 0 && info.iterations < s.max_iter {
            match s.order {
                Order::Random { .. } => rng.shuffle(&mut self.ws.order),
                // Forward on the first sweep, then alternate.
                Order::Symmetric if info.iterations > 0 => self.ws.order.reverse(),
                _ => {}
            }
            if use_aa {
                self.before.clear();
                self.before.extend_from_slice(r);
            }
            let res = match &p.op {
                Operator::Jacobian(_) => self.ws.sweep_jacobian(r, s.relaxation, permuted),
                Operator::Delassus(d) => self.ws.sweep_delassus(d, r, s.relaxation, permuted),
            };
            info.iterations += 1;
            if let Some(a) = res.failed {
                info.status = Status::NumericalFailure;
                info.failed_contact = Some(a);
                info.detail = format!(
                    "non-finite local solution at contact {a} in sweep {}",
                    info.iterations
                );
                break;
            }
            let (emax, scale) = (res.emax2.sqrt(), res.scale2.sqrt());
            info.solver_residual = if scale > f64::EPSILON {
                emax / scale
            } else {
                emax
            };
            if info.solver_residual <= s.tol {
                // The in-sweep measure sees each contact in the state of its visit; confirm on
                // the impulses actually returned, so that `Converged` means
                // `residuals(p, r).exact_max <= tol` (otherwise keep sweeping).
                match self.check.within(p, r, s.tol) {
                    Ok(verified) => {
                        info.solver_residual = verified;
                        info.status = Status::Converged;
                        break;
                    }
                    // After the last sweep the residual is reported: the whole of it. Before,
                    // the next sweep overwrites it, so a lower bound (above tol) is enough.
                    Err(_) if info.iterations >= s.max_iter => {
                        info.solver_residual = crate::residual::residuals(p, r).exact_max;
                    }
                    Err(lower) => info.solver_residual = lower,
                }
            }
            if let (true, Some(j)) = (use_aa, jac) {
                let f = r
                    .iter()
                    .flatten()
                    .zip(self.before.iter().flatten())
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    .sqrt();
                if aa_reference.is_some_and(|f0| !(f < f0)) {
                    // The extrapolated iterate did not lower the fixed-point residual: back
                    // to the plain sweep it came from, and restart the history.
                    self.aa.restore(r);
                    self.aa.reject();
                    self.ws.resync_jacobian(j, r);
                    aa_reference = None;
                } else if self.aa.step(&self.before, r) {
                    for (x, law) in r.iter_mut().zip(&p.laws) {
                        *x = crate::cone::project(law, *x);
                    }
                    self.ws.resync_jacobian(j, r);
                    aa_reference = Some(f);
                } else {
                    aa_reference = None;
                }
            }
            if let (true, Some(j)) = (s.coarse > 0, jac)
                && info.iterations.is_multiple_of(s.coarse)
            {
                let out =
                    self.coarse
                        .correct(&mut self.ws, j, &p.laws, r, s.coarse_prox, s.coarse_pcg);
                corrections += 1;
                coarse_unknowns += out.unknowns;
                if out.step > 0.0 {
                    coarse_taken += 1;
                    if use_aa {
                        self.aa.restart();
                        aa_reference = None;
                    }
                }
            }
            if s.focus > 0
                && matches!(p.op, Operator::Jacobian(_))
                && self.ws.build_focus(s.tol * s.tol * res.scale2, FOCUS_RINGS)
            {
                let mut failed = None;
                for _ in 0..s.focus {
                    let f = self.ws.sweep_focus(r, s.relaxation);
                    focus_visits += self.ws.focus.len() as u64;
                    if f.failed.is_some() {
                        failed = f.failed;
                        break;
                    }
                }
                if let Some(a) = failed {
                    info.status = Status::NumericalFailure;
                    info.failed_contact = Some(a);
                    info.detail =
                        format!("non-finite local solution at contact {a} in a focus sweep");
                    break;
                }
            }
        }
        if use_aa {
            info.detail = format!(
                "anderson: {} extrapolated, {} rejected",
                self.aa.extrapolated, self.aa.rejected
            );
        }
        if corrections > 0 {
            info.detail = format!(
                "{}{}coarse: {coarse_taken} of {corrections} corrections taken, {:.0} unknowns each, {} factorisations, {} CG iterations",
                info.detail,
                if info.detail.is_empty() { "" } else { "; " },
                coarse_unknowns as f64 / corrections as f64,
                self.coarse.factorisations,
                self.coarse.pcg_iterations
            );
        }
        if focus_visits > 0 {
            info.detail = format!(
                "{}{}focus: {focus_visits} extra visits ({:.2} sweeps)",
                info.detail,
                if info.detail.is_empty() { "" } else { "; " },
                focus_visits as f64 / nc.max(1) as f64
            );
        }
        // Work in sweep equivalents: full sweeps plus the focus visits.
        info.inner_iterations = info.iterations + focus_visits.div_ceil(nc.max(1) as u64) as usize;
        info.time_s = start.elapsed().as_secs_f64();
        Ok(info)
    }
}
