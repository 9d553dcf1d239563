//! What a solve reports: a [`Status`] and a [`SolveInfo`].

use std::fmt;

/// Outcome of a solve. Non-convergence is a status, not an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Status {
    /// The solver's stopping criterion was met.
    Converged,
    /// The iteration cap was hit before the criterion was met.
    MaxIterations,
    /// NaN/Inf appeared, a factorization failed, or the solver reported a numerical error.
    NumericalFailure,
    /// The solver declared the problem infeasible (should not happen for a well-posed step).
    Infeasible,
    /// The solver stopped early: insufficient progress or close to but not at the tolerance.
    Stalled,
}

impl Status {
    /// Stable name used in CSV files.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::MaxIterations => "max_iter",
            Status::NumericalFailure => "numerical_failure",
            Status::Infeasible => "infeasible",
            Status::Stalled => "stalled",
        }
    }
    /// True for [`Status::Converged`].
    pub fn is_converged(self) -> bool {
        self == Status::Converged
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Statistics of one solve.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveInfo {
    /// Outcome.
    pub status: Status,
    /// Iterations of the solver's main loop (each solver's docs say what one is, e.g. an NSGS
    /// sweep or a Clarabel fixed-point iteration).
    pub iterations: usize,
    /// Total work in the solver's inner unit (each solver's docs say which; equals
    /// `iterations` for a solver without inner iterations).
    pub inner_iterations: usize,
    /// The solver's own stopping measure at exit (see each solver's docs). Judge solvers by
    /// [`crate::residual`] instead.
    pub solver_residual: f64,
    /// Wall time of the solve in seconds.
    pub time_s: f64,
    /// For a numerical failure: the contact where it was detected, when known.
    pub failed_contact: Option<usize>,
    /// Set by a solver that continued the solve at a tighter tolerance than it was given
    /// (kneader's overlap guard): the tightest tolerance it used. `None` for plain solvers.
    pub tightened_to: Option<f64>,
    /// Set by a solver wrapper whose impulses come from its fallback solver (kneader's overlap
    /// guard, `--guard-fallback`). `false` for plain solvers.
    pub fallback: bool,
    /// Free-form detail (backend name, failure cause), for people: code reads the fields.
    pub detail: String,
}

impl SolveInfo {
    /// The report a solve starts from: `status`, no iterations, residual NaN, no detail.
    pub fn new(status: Status) -> SolveInfo {
        SolveInfo {
            status,
            iterations: 0,
            inner_iterations: 0,
            solver_residual: f64::NAN,
            time_s: 0.0,
            failed_contact: None,
            tightened_to: None,
            fallback: false,
            detail: String::new(),
        }
    }
}
