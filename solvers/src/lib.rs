//! # ccp-solvers
//!
//! Cone complementarity problems (CCP) of 2D contact dynamics with Coulomb friction, rolling
//! resistance and cohesion, solver-independent residuals, and solvers.
//!
//! One time step of Moreau–Jean contact dynamics is the CCP
//!
//! ```text
//!   u = W r̃ + q,    K ∋ r̃ ⊥ û ∈ K*,
//!   K = ×_α { r̃_n ≥ 0, |r_t| ≤ μ_α r̃_n, |m_r| ≤ μ_R,α r̃_n },
//!   û_α = u_α + (μ_α |u_t| + μ_R,α |u_r|) e_n   (exact Coulomb law)
//! ```
//!
//! with `r̃_n = r_n + c_α` the normal impulse shifted by the cohesion impulse `c_α = F_c h`.
//! See [`problem`] for the data, [`residual`] for the one error measure every solver is judged
//! by, and the [`Solver`] trait for the solvers. The crate knows nothing of particles.

#![warn(missing_docs)]

pub mod admm;
pub mod apgd;
pub mod clarabel;
pub mod cone;
pub mod error;
pub mod io;
pub mod newton;
pub mod nsgs;
pub mod problem;
pub mod registry;
pub mod residual;
mod rng;
pub mod settings;
pub mod status;
pub mod testing;
pub mod torture;

pub use error::{ProblemError, SettingsError, SolveError};
pub use problem::{Ccp, ContactLaw, DOF, DelassusOp, JacobianOp, N, Operator, R, Rows, T};
pub use registry::{SOLVERS, SolverSettings, SolverSpec, UnknownSolver};
pub use residual::{Residuals, residuals};
pub use status::{SolveInfo, Status};

/// A CCP solver. Implementations keep their workspace across calls (`&mut self`).
pub trait Solver {
    /// Stable short name used in CSV columns and bench ids (`"nsgs"`, `"clarabel"`, ...).
    fn name(&self) -> String;

    /// Solve `p`. `r` holds the initial guess on entry (used by solvers that warm start) and
    /// the solution on exit (absent rows zero). Invalid problems or settings are an `Err`;
    /// a solve that did not converge is `Ok` with the corresponding [`Status`].
    fn solve(&mut self, p: &Ccp, r: &mut [[f64; 3]]) -> Result<SolveInfo, SolveError>;

    /// The stopping tolerance of the next solves.
    fn tol(&self) -> f64;

    /// Change the stopping tolerance of the next solves (the overlap guard tightens it), so
    /// that no one has to rebuild a solver from its settings to do so.
    fn set_tol(&mut self, tol: f64);
}
