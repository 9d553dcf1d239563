//! Settings of the Clarabel solvers.

use crate::SettingsError;
use crate::settings::{SolverSettings, settings_basics, unknown_modifier};
use std::str::FromStr;

/// Which convex QP is handed to Clarabel (see the [module docs](super)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Form {
    /// Primal when the problem has a Jacobian operator, dual for a Delassus-only problem.
    #[default]
    Auto,
    /// Velocity form: unknowns are the velocities of the movable dofs, `P = M` (diagonal),
    /// one cone-face row per contact face. Needs [`crate::Operator::Jacobian`].
    Primal,
    /// Impulse form: unknowns are the impulses of the present rows, `P = W` (sparse).
    Dual,
}

impl Form {
    /// Stable name (`"auto"`, `"primal"`, `"dual"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Form::Auto => "auto",
            Form::Primal => "primal",
            Form::Dual => "dual",
        }
    }
}

/// Clarabel's sparse LDLᵀ backend (`direct_solve_method`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum LinearSolver {
    /// QDLDL, Clarabel's built-in default (`"qdldl"`).
    #[default]
    Qdldl,
    /// faer's supernodal LDLᵀ through Clarabel's `faer-sparse` feature (`"faer"`).
    Faer,
}

impl LinearSolver {
    /// The value of Clarabel's `direct_solve_method` setting (also our stable name).
    pub fn as_str(self) -> &'static str {
        match self {
            LinearSolver::Qdldl => "qdldl",
            LinearSolver::Faer => "faer",
        }
    }
}

/// A QP form or linear-solver name that does not exist.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown {what} '{name}' (choose one of: {choices})")]
pub struct UnknownName {
    /// What was being named.
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The admissible names.
    pub choices: &'static str,
}

impl FromStr for Form {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [Form::Auto, Form::Primal, Form::Dual]
            .into_iter()
            .find(|f| f.as_str() == s)
            .ok_or_else(|| UnknownName {
                what: "Clarabel form",
                name: s.to_string(),
                choices: "auto, primal, dual",
            })
    }
}

impl FromStr for LinearSolver {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [LinearSolver::Qdldl, LinearSolver::Faer]
            .into_iter()
            .find(|f| f.as_str() == s)
            .ok_or_else(|| UnknownName {
                what: "linear solver",
                name: s.to_string(),
                choices: "qdldl, faer",
            })
    }
}

/// Settings of [`super::Clarabel`].
#[derive(Clone, Debug, PartialEq)]
pub struct ClarabelSettings {
    /// QP form.
    pub form: Form,
    /// Exact Coulomb law by the fixed point (true, solver `"clarabel"`) or the relaxed
    /// (associated) QP only (false, solver `"clarabel-relaxed"`).
    pub exact: bool,
    /// Target of the external residual [`crate::residuals`]: `.exact` for the fixed point,
    /// `.relaxed` for the relaxed solver (which reports `Stalled` when Clarabel stopped with
    /// `Solved` above it).
    pub tol: f64,
    /// Clarabel's own `tol_gap_abs`, `tol_gap_rel` and `tol_feas`. `None`: `tol/100` (not
    /// below `1e-12`) in the primal form, `tol/10⁴` (not below `1e-13`) in the dual form,
    /// whose measured accuracy floor is about 100× higher. Tighter than `tol` because an
    /// interior-point solution is only `O(√μ)`-complementary on degenerate contacts, so the
    /// natural-map residual is 1–10⁴ × Clarabel's tolerance (`notes/clarabel.md`); not much
    /// tighter because Clarabel then stops early ("going backwards" test, `AlmostSolved` at
    /// its reduced 5e-5 accuracy), which was measured to break the fixed point.
    pub ipm_tol: Option<f64>,
    /// Interior-point iteration cap of each inner solve.
    pub max_iter: u32,
    /// Cap on the outer fixed-point iterations (inner QP solves) of the exact law.
    pub max_outer: usize,
    /// Exact law: start the fixed point from the shift `μ|u_t| + μ_R|u_r|` of the impulses
    /// passed in (with zero impulses: of the free velocities `q`). `false`: start from the
    /// relaxed problem (`s = 0`).
    pub warm_start: bool,
    /// Exact law: largest relaxation θ ∈ (0, 1] of the shift update `s ← s + θ (s_new − s)`
    /// (θ adapts between `relaxation/16` and `relaxation`, see the module docs).
    pub relaxation: f64,
    /// Sparse LDLᵀ backend.
    pub linear_solver: LinearSolver,
    /// Print Clarabel's iteration log.
    pub verbose: bool,
}

impl Default for ClarabelSettings {
    fn default() -> Self {
        ClarabelSettings {
            form: Form::Auto,
            exact: true,
            tol: 1e-9,
            ipm_tol: None,
            max_iter: 200,
            max_outer: 200,
            warm_start: true,
            relaxation: 1.0,
            linear_solver: LinearSolver::Qdldl,
            verbose: false,
        }
    }
}

impl ClarabelSettings {
    /// Clarabel's tolerance actually used in `form` (resolves `ipm_tol = None`).
    pub fn effective_ipm_tol(&self, form: Form) -> f64 {
        self.ipm_tol.unwrap_or(match form {
            Form::Dual => (1e-4 * self.tol).max(1e-13),
            Form::Primal | Form::Auto => (1e-2 * self.tol).max(1e-12),
        })
    }

    /// Check every setting; the first invalid one is reported.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(self.tol.is_finite() && self.tol > 0.0 && self.tol < 1.0) {
            return Err(SettingsError::OutOfRange {
                name: "tol",
                value: self.tol.to_string(),
                why: "must be finite and in (0, 1)",
            });
        }
        if let Some(t) = self.ipm_tol
            && !(t.is_finite() && t > 0.0 && t < 1.0)
        {
            return Err(SettingsError::OutOfRange {
                name: "ipm_tol",
                value: t.to_string(),
                why: "must be finite and in (0, 1)",
            });
        }
        if self.max_iter == 0 {
            return Err(SettingsError::OutOfRange {
                name: "max_iter",
                value: self.max_iter.to_string(),
                why: "must be at least 1",
            });
        }
        if self.max_outer == 0 {
            return Err(SettingsError::OutOfRange {
                name: "max_outer",
                value: self.max_outer.to_string(),
                why: "must be at least 1",
            });
        }
        if !(self.relaxation > 0.0 && self.relaxation <= 1.0) {
            return Err(SettingsError::OutOfRange {
                name: "relaxation",
                value: self.relaxation.to_string(),
                why: "must be in (0, 1]",
            });
        }
        Ok(())
    }
}

impl SolverSettings for ClarabelSettings {
    fn name(&self) -> &'static str {
        if self.exact {
            "clarabel"
        } else {
            "clarabel-relaxed"
        }
    }
    settings_basics!(super::Clarabel);
    fn set_max_iter(&mut self, max_iter: usize) {
        self.max_iter = max_iter.min(u32::MAX as usize) as u32;
    }
    fn apply_modifier(&mut self, m: &str) -> Result<(), String> {
        match m {
            "primal" => self.form = Form::Primal,
            "dual" => self.form = Form::Dual,
            "auto" => self.form = Form::Auto,
            "faer" => self.linear_solver = LinearSolver::Faer,
            "qdldl" => self.linear_solver = LinearSolver::Qdldl,
            _ => {
                return Err(unknown_modifier(
                    m,
                    self.name(),
                    "primal, dual, auto, faer, qdldl",
                ));
            }
        }
        Ok(())
    }
    fn modifiers(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.form != Form::Auto {
            v.push(self.form.as_str().to_string());
        }
        if self.linear_solver != LinearSolver::Qdldl {
            v.push(self.linear_solver.as_str().to_string());
        }
        v
    }
}
