//! Choosing a solver by name: the one place where `"nsgs"`, `"clarabel"` and
//! `"clarabel-relaxed"` become solver objects, shared by scene files, the CLI, benches and
//! studies.
//!
//! A [`SolverConfig`] holds the settings common to all solvers (kind, tolerance, iteration cap)
//! and the variant knobs of each (NSGS order / relaxation / warm start; Clarabel form and
//! linear-solver backend). [`SolverConfig::build`] makes the solver; [`SolverConfig::label`]
//! names the variant in CSV files (`nsgs`, `nsgs-cold-random-w1.3`, `clarabel-dual-faer`, ...).

use crate::clarabel::{Clarabel, ClarabelSettings, Form, LinearSolver};
use crate::nsgs::{Nsgs, NsgsSettings, Order};
use crate::{SettingsError, Solver};
use std::fmt;
use std::str::FromStr;

/// The solver families.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SolverKind {
    /// Nonsmooth Gauss–Seidel, exact Coulomb law.
    Nsgs,
    /// Clarabel, exact Coulomb law by the Acary–Cadoux–Lemaréchal–Malick fixed point.
    Clarabel,
    /// Clarabel, one relaxed (associated) QP.
    ClarabelRelaxed,
}

impl SolverKind {
    /// All kinds, in a stable order.
    pub const ALL: [SolverKind; 3] = [
        SolverKind::Nsgs,
        SolverKind::Clarabel,
        SolverKind::ClarabelRelaxed,
    ];

    /// Stable name.
    pub fn as_str(self) -> &'static str {
        match self {
            SolverKind::Nsgs => "nsgs",
            SolverKind::Clarabel => "clarabel",
            SolverKind::ClarabelRelaxed => "clarabel-relaxed",
        }
    }
}

impl fmt::Display for SolverKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// An unknown solver, form or backend name.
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

impl FromStr for SolverKind {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SolverKind::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| UnknownName {
                what: "solver",
                name: s.to_string(),
                choices: "nsgs, clarabel, clarabel-relaxed",
            })
    }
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

/// Everything needed to build a solver.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverConfig {
    /// Which solver.
    pub kind: SolverKind,
    /// Tolerance: NSGS's max-norm exact residual; Clarabel's exact-law residual target (fixed
    /// point) or, for the relaxed QP, the interior-point tolerance is derived from it.
    pub tol: f64,
    /// Iteration cap: NSGS sweeps, or Clarabel interior-point iterations per QP. `None`: the
    /// solver's default.
    pub max_iter: Option<usize>,
    /// NSGS visiting order.
    pub order: Order,
    /// NSGS relaxation ω.
    pub relaxation: f64,
    /// NSGS warm start from the previous impulses.
    pub warm_start: bool,
    /// NSGS focus sweeps per full sweep (0 = off).
    pub focus: usize,
    /// Clarabel QP form.
    pub form: Form,
    /// Clarabel LDLᵀ backend.
    pub linear_solver: LinearSolver,
    /// Clarabel fixed-point cap (outer iterations). `None`: default.
    pub max_outer: Option<usize>,
}

impl SolverConfig {
    /// Defaults for `kind` with tolerance `tol`.
    pub fn new(kind: SolverKind, tol: f64) -> Self {
        let n = NsgsSettings::default();
        SolverConfig {
            kind,
            tol,
            max_iter: None,
            order: n.order,
            relaxation: n.relaxation,
            warm_start: n.warm_start,
            focus: n.focus,
            form: Form::Auto,
            linear_solver: LinearSolver::Qdldl,
            max_outer: None,
        }
    }

    /// NSGS settings of this configuration.
    pub fn nsgs_settings(&self) -> NsgsSettings {
        let d = NsgsSettings::default();
        NsgsSettings {
            tol: self.tol,
            max_iter: self.max_iter.unwrap_or(d.max_iter),
            relaxation: self.relaxation,
            order: self.order,
            warm_start: self.warm_start,
            focus: self.focus,
        }
    }

    /// Clarabel settings of this configuration.
    pub fn clarabel_settings(&self) -> ClarabelSettings {
        let d = ClarabelSettings::default();
        ClarabelSettings {
            form: self.form,
            exact: self.kind == SolverKind::Clarabel,
            tol: self.tol,
            max_iter: self
                .max_iter
                .map(|m| m.min(u32::MAX as usize) as u32)
                .unwrap_or(d.max_iter),
            max_outer: self.max_outer.unwrap_or(d.max_outer),
            linear_solver: self.linear_solver,
            ..d
        }
    }

    /// Check the settings of the selected solver.
    pub fn validate(&self) -> Result<(), SettingsError> {
        match self.kind {
            SolverKind::Nsgs => self.nsgs_settings().validate(),
            SolverKind::Clarabel | SolverKind::ClarabelRelaxed => {
                self.clarabel_settings().validate()
            }
        }
    }

    /// Build the solver.
    pub fn build(&self) -> Result<Box<dyn Solver + Send>, SettingsError> {
        self.validate()?;
        Ok(match self.kind {
            SolverKind::Nsgs => Box::new(Nsgs::new(self.nsgs_settings())),
            SolverKind::Clarabel | SolverKind::ClarabelRelaxed => {
                Box::new(Clarabel::new(self.clarabel_settings()))
            }
        })
    }

    /// Variant name for tables: the kind, plus whatever differs from the defaults.
    pub fn label(&self) -> String {
        let mut s = self.kind.as_str().to_string();
        let d = SolverConfig::new(self.kind, self.tol);
        match self.kind {
            SolverKind::Nsgs => {
                if !self.warm_start {
                    s.push_str("-cold");
                }
                match self.order {
                    Order::Random { .. } => s.push_str("-random"),
                    Order::Symmetric => s.push_str("-sym"),
                    Order::Sequential => {}
                }
                if self.focus != d.focus {
                    s.push_str(&format!("-f{}", self.focus));
                }
                if self.relaxation != d.relaxation {
                    s.push_str(&format!("-w{}", self.relaxation));
                }
            }
            SolverKind::Clarabel | SolverKind::ClarabelRelaxed => {
                if self.form != Form::Auto {
                    s.push('-');
                    s.push_str(self.form.as_str());
                }
                if self.linear_solver != LinearSolver::Qdldl {
                    s.push('-');
                    s.push_str(self.linear_solver.as_str());
                }
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_is_an_error() {
        for k in SolverKind::ALL {
            assert_eq!(k.as_str().parse::<SolverKind>().unwrap(), k);
        }
        let e = "gauss".parse::<SolverKind>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown solver 'gauss' (choose one of: nsgs, clarabel, clarabel-relaxed)"
        );
    }

    #[test]
    fn labels_name_the_variant() {
        let mut c = SolverConfig::new(SolverKind::Nsgs, 1e-8);
        assert_eq!(c.label(), "nsgs");
        c.warm_start = false;
        c.order = Order::Random { seed: 1 };
        c.relaxation = 1.3;
        assert_eq!(c.label(), "nsgs-cold-random-w1.3");
        let mut c = SolverConfig::new(SolverKind::Clarabel, 1e-8);
        c.form = Form::Dual;
        c.linear_solver = LinearSolver::Faer;
        assert_eq!(c.label(), "clarabel-dual-faer");
    }

    #[test]
    fn invalid_settings_are_refused() {
        let mut c = SolverConfig::new(SolverKind::Nsgs, -1.0);
        assert!(c.build().is_err());
        c.kind = SolverKind::Clarabel;
        assert!(c.build().is_err());
    }
}
