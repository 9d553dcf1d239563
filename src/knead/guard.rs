//! An overlap guard around a solver: tighten the tolerance when the solution lets discs
//! overlap.
//!
//! The solvers stop on a *relative* residual, `max_α |e_α| / max_α max(|r̃_α|, |u_α|, |q_α|)`
//! (the NSGS criterion). Its scale is set by the largest impulse, so when a force chain carries
//! an impulse far above the rest (a strut between approaching walls), the velocity error
//! allowed at every other contact grows with it. In kneading this feeds back: a loosely solved
//! strut lets discs interpenetrate at a fraction of the wall speed, the overlap grows step after
//! step, the gap term and the forces grow with it, and the relative criterion loosens further
//! (measured: at tol 1e-3 overlaps reached 3 r and σ r/F_c ≈ 7 in a run where tol 1e-4 keeps
//! them below 4e-4 r and 0.13; `notes/kneading.md`).
//!
//! The guard checks the physical error the solver does not see: the predicted overlap at the end
//! of the step, `δ = h · max_α max(0, −u_n,α)` (u_n includes the gap term, so `g + h u_n ≥ 0` is
//! non-penetration). If `δ` exceeds the budget `δ_max`, the solve is continued (warm start from
//! its own solution) with the tolerance divided by 10, up to `levels` times. Iterations of all
//! levels are summed; if the budget is still exceeded at the tightest level the status is
//! [`Status::Stalled`] with the overlap in the detail (never hidden).

use ccp_solvers::{
    Ccp, SettingsError, SolveError, SolveInfo, Solver, SolverConfig, Status, residuals,
};

/// Default overlap budget per step (units of r).
pub const DEFAULT_OVERLAP_BUDGET: f64 = 1e-3;
/// Default number of ten-fold tightenings.
pub const DEFAULT_LEVELS: usize = 2;

/// The guarded solver.
pub struct Guarded {
    solvers: Vec<(f64, Box<dyn Solver + Send>)>,
    /// Time step h (to turn penetration velocities into overlaps).
    pub h: f64,
    /// Overlap budget δ_max (length).
    pub budget: f64,
    /// Solves that needed tightening, per level (index 0: none needed).
    pub level_counts: Vec<u64>,
}

impl Guarded {
    /// Guard `cfg`'s solver with `levels` ten-fold tightenings for step `h` and budget
    /// `budget`.
    pub fn new(
        cfg: &SolverConfig,
        levels: usize,
        h: f64,
        budget: f64,
    ) -> Result<Self, SettingsError> {
        let mut solvers = Vec::with_capacity(levels + 1);
        for k in 0..=levels {
            let mut c = cfg.clone();
            c.tol = cfg.tol / 10f64.powi(k as i32);
            solvers.push((c.tol, c.build()?));
        }
        Ok(Guarded {
            solvers,
            h,
            budget,
            level_counts: vec![0; levels + 1],
        })
    }
}

impl Solver for Guarded {
    fn name(&self) -> String {
        format!("guarded-{}", self.solvers[0].1.name())
    }

    fn solve(&mut self, p: &Ccp, r: &mut [[f64; 3]]) -> Result<SolveInfo, SolveError> {
        let mut total: Option<SolveInfo> = None;
        let n = self.solvers.len();
        for (k, (tol, s)) in self.solvers.iter_mut().enumerate() {
            let info = s.solve(p, r)?;
            let overlap = self.h * residuals(p, r).max_penetration_velocity;
            let mut t = match total.take() {
                None => info.clone(),
                Some(mut t) => {
                    t.iterations += info.iterations;
                    t.inner_iterations += info.inner_iterations;
                    t.time_s += info.time_s;
                    t.status = info.status;
                    t.solver_residual = info.solver_residual;
                    t.failed_contact = info.failed_contact;
                    t
                }
            };
            let ok = overlap <= self.budget;
            if ok
                || k + 1 == n
                || !matches!(
                    info.status,
                    Status::Converged | Status::MaxIterations | Status::Stalled
                )
            {
                self.level_counts[k] += 1;
                if k > 0 {
                    t.detail = format!("{}; guard: tightened to tol {tol:e}", t.detail);
                }
                if !ok && t.status == Status::Converged {
                    t.status = Status::Stalled;
                    t.detail = format!(
                        "{}; guard: predicted overlap {overlap:.3e} > budget {:e} at tol {tol:e}",
                        t.detail, self.budget
                    );
                }
                return Ok(t);
            }
            total = Some(t);
        }
        unreachable!("the last level returns")
    }
}
