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
//! [`Status::Stalled`] with the overlap in the detail (never hidden), and the impulses returned
//! are those of the level with the least overlap: on a near-infeasible step (a strut) the
//! tighter solves run into their iteration cap with impulses that keep growing, and returning
//! that last iterate put stress spikes of σ r/F_c ≈ 40 into the period averages of the plateau
//! study (`notes/kneading.md` §2).
//!
//! With a **fallback** solver (`--guard-fallback VARIANT:TOL`, e.g. `newton:1e-10`) a step that
//! ends over budget at the tightest level, or within budget but not converged, is solved once
//! more by the fallback, warm-started from the returned impulses. Over budget its solution is
//! kept if it overlaps less (status the fallback's if within budget, `stalled` otherwise); within
//! budget only if it converged and stays within budget. A kept solution sets
//! `SolveInfo::fallback` (counted per run). The fallback's tolerance must be tight: its
//! criterion is the same relative residual, so on a strut step `newton:1e-6` finds the impulses
//! the guard hands it already converged and returns them at once with a predicted overlap of
//! 3e-3 r; `newton:1e-10` does not. Measured on monodisperse discs, where NSGS at 1e-4 stalls
//! on straight cohesive floor rows: it removes the overlaps of one of three failing runs, not of
//! the other two (`notes/kneading.md` §3).

use ccp_solvers::{Ccp, SolveError, SolveInfo, Solver, SolverSpec, Status, residuals};

/// A bad `--guard-fallback VARIANT:TOL`.
#[derive(Debug, thiserror::Error)]
pub enum FallbackError {
    /// Not of the form `VARIANT:TOL`.
    #[error("--guard-fallback {0}: expected VARIANT:TOL, e.g. newton:1e-10")]
    Format(String),
    /// The tolerance is not a positive number.
    #[error("--guard-fallback {0}: the tolerance must be a positive number")]
    Tol(String),
    /// The variant is not a solver.
    #[error("--guard-fallback {given}: {source}")]
    Solver {
        /// What was given.
        given: String,
        /// Why the variant is refused.
        source: ccp_solvers::UnknownSolver,
    },
}

/// Parse `VARIANT:TOL` (e.g. `newton:1e-10`) into the fallback solver at that tolerance.
pub fn parse_fallback(s: &str) -> Result<SolverSpec, FallbackError> {
    let (v, t) = s
        .rsplit_once(':')
        .ok_or_else(|| FallbackError::Format(s.to_string()))?;
    let tol = t
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite() && *x > 0.0)
        .ok_or_else(|| FallbackError::Tol(s.to_string()))?;
    let spec: SolverSpec = v.trim().parse().map_err(|source| FallbackError::Solver {
        given: s.to_string(),
        source,
    })?;
    Ok(spec.with_tol(tol))
}

/// Default overlap budget per step (units of r).
pub const DEFAULT_OVERLAP_BUDGET: f64 = 1e-3;
/// Default number of ten-fold tightenings.
pub const DEFAULT_LEVELS: usize = 2;

/// The guarded solver.
pub struct Guarded {
    solver: Box<dyn Solver + Send>,
    /// Tried once on a step that ends over budget or unconverged (module docs).
    fallback: Option<Box<dyn Solver + Send>>,
    /// Steps where the fallback was tried, and where its solution was kept.
    pub fallback_counts: [u64; 2],
    /// Tolerance of level 0 (level k solves at `tol / 10^k`).
    tol: f64,
    /// Time step h (to turn penetration velocities into overlaps).
    pub h: f64,
    /// Overlap budget δ_max (length).
    pub budget: f64,
    /// Solves that needed tightening, per level (index 0: none needed).
    pub level_counts: Vec<u64>,
}

impl Guarded {
    /// Guard `solver` (at its present tolerance) with `levels` ten-fold tightenings for step
    /// `h` and budget `budget`.
    pub fn new(solver: Box<dyn Solver + Send>, levels: usize, h: f64, budget: f64) -> Self {
        Guarded {
            tol: solver.tol(),
            solver,
            fallback: None,
            fallback_counts: [0; 2],
            h,
            budget,
            level_counts: vec![0; levels + 1],
        }
    }
}

/// A status whose impulses can be handed on (not infeasible, not a numerical failure).
fn usable(status: Status) -> bool {
    matches!(
        status,
        Status::Converged | Status::MaxIterations | Status::Stalled
    )
}

impl Guarded {
    /// Add a fallback solver (at its own tolerance), tried on a step that ends over budget or
    /// unconverged.
    pub fn with_fallback(mut self, fallback: Box<dyn Solver + Send>) -> Self {
        self.fallback = Some(fallback);
        self
    }

    /// Try the fallback from `r` (the impulses the guard would return, of predicted overlap
    /// `overlap`); keep its solution in `r` by the rule of the module docs. Adds its work to `t`
    /// and returns whether it was kept.
    fn try_fallback(
        &mut self,
        p: &Ccp,
        r: &mut [[f64; 3]],
        overlap: f64,
        t: &mut SolveInfo,
    ) -> Result<bool, SolveError> {
        let Some(f) = self.fallback.as_mut() else {
            return Ok(false);
        };
        self.fallback_counts[0] += 1;
        let mut rf = r.to_vec();
        let info = f.solve(p, &mut rf)?;
        let of = self.h * residuals(p, &rf).max_penetration_velocity;
        t.iterations += info.iterations;
        t.inner_iterations += info.inner_iterations;
        t.time_s += info.time_s;
        // Over budget: any usable solution that overlaps less. Within budget (the step did
        // not converge): only a converged solution within budget.
        let kept = if overlap > self.budget {
            of < overlap && usable(info.status)
        } else {
            info.status == Status::Converged && of <= self.budget
        };
        t.detail = format!(
            "{}; guard: fallback {} {} with predicted overlap {of:.3e}, {}",
            t.detail,
            f.name(),
            info.status,
            if kept { "kept" } else { "not kept" }
        );
        if kept {
            self.fallback_counts[1] += 1;
            r.copy_from_slice(&rf);
            t.fallback = true;
            t.solver_residual = info.solver_residual;
            t.failed_contact = info.failed_contact;
            t.status = if of <= self.budget {
                info.status
            } else {
                Status::Stalled
            };
            if of > self.budget {
                t.detail = format!(
                    "{}; guard: predicted overlap {of:.3e} > budget {:e}",
                    t.detail, self.budget
                );
            }
        }
        Ok(kept)
    }
}

impl Solver for Guarded {
    fn name(&self) -> String {
        format!("guarded-{}", self.solver.name())
    }

    fn tol(&self) -> f64 {
        self.tol
    }

    fn set_tol(&mut self, tol: f64) {
        self.tol = tol;
    }

    fn solve(&mut self, p: &Ccp, r: &mut [[f64; 3]]) -> Result<SolveInfo, SolveError> {
        let mut total: Option<SolveInfo> = None;
        // The least-overlap solution seen so far: (overlap, level, impulses).
        let mut best: Option<(f64, usize, Vec<[f64; 3]>)> = None;
        let n = self.level_counts.len();
        for k in 0..n {
            // The solvers keep no state between solves that changes their result, so one
            // solver at a tighter tolerance is the same as a fresh solver at that tolerance.
            let tol = self.tol / 10f64.powi(k as i32);
            self.solver.set_tol(tol);
            let info = self.solver.solve(p, r);
            self.solver.set_tol(self.tol);
            let info = info?;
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
            let usable = usable(info.status);
            if ok || k + 1 == n || !usable {
                self.level_counts[k] += 1;
                if k > 0 {
                    t.tightened_to = Some(tol);
                    t.detail = format!("{}; guard: tightened to tol {tol:e}", t.detail);
                }
                if ok && usable && info.status != Status::Converged {
                    // Within budget but not converged (NSGS at its sweep cap on a long stiff
                    // chain: the onset of a strut, measured in notes/kneading.md §3).
                    self.try_fallback(p, r, overlap, &mut t)?;
                }
                if !ok && usable {
                    // Over budget at every level. A tighter solve that runs into its
                    // iteration cap on a near-infeasible step (a strut) can leave the
                    // impulses far larger than the looser solve did and the overlap no
                    // smaller; return the level with the least overlap instead.
                    let mut kept = (overlap, k);
                    if let Some((o, kb, rb)) = best.take()
                        && o < overlap
                    {
                        r.copy_from_slice(&rb);
                        kept = (o, kb);
                        t.detail = format!("{}; guard: kept the level-{kb} solution", t.detail);
                    }
                    if self.try_fallback(p, r, kept.0, &mut t)? {
                        return Ok(t);
                    }
                    if t.status == Status::Converged || kept.1 != k {
                        t.status = Status::Stalled;
                    }
                    t.detail = format!(
                        "{}; guard: predicted overlap {:.3e} > budget {:e}",
                        t.detail, kept.0, self.budget
                    );
                }
                return Ok(t);
            }
            if best.as_ref().is_none_or(|(o, _, _)| overlap < *o) {
                best = Some((overlap, k, r.to_vec()));
            }
            total = Some(t);
        }
        unreachable!("the last level returns")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ccp_solvers::{ContactLaw, JacobianOp, Operator};
    use std::sync::{Arc, Mutex};

    /// Scripted solver: each call sets the impulses and returns the status of its script, and
    /// logs the tolerance it was called at.
    struct Script {
        calls: usize,
        script: Vec<([f64; 3], Status)>,
        tol: f64,
        tols: Arc<Mutex<Vec<f64>>>,
    }

    impl Solver for Script {
        fn name(&self) -> String {
            "script".into()
        }
        fn tol(&self) -> f64 {
            self.tol
        }
        fn set_tol(&mut self, tol: f64) {
            self.tol = tol;
        }
        fn solve(&mut self, _p: &Ccp, r: &mut [[f64; 3]]) -> Result<SolveInfo, SolveError> {
            let (x, status) = self.script[self.calls.min(self.script.len() - 1)];
            self.calls += 1;
            self.tols.lock().unwrap().push(self.tol);
            r[0] = x;
            Ok(SolveInfo {
                status,
                iterations: 1,
                inner_iterations: 1,
                solver_residual: 0.0,
                time_s: 0.0,
                failed_contact: None,
                tightened_to: None,
                fallback: false,
                detail: String::new(),
            })
        }
    }

    /// One frictionless contact of a unit mass moving at speed 1 towards a fixed wall:
    /// u_n = r_n − 1, so the overlap after a step of h = 1 is max(0, 1 − r_n).
    fn one_contact() -> Ccp {
        let mut row = [[0.0; 6]; 3];
        row[0][0] = -1.0;
        row[0][3] = 1.0;
        let op = JacobianOp {
            inv_mass: vec![1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
            v_free: vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            bodies: vec![[0, 1]],
            jac: vec![row],
            b: vec![[0.0; 3]],
        };
        Ccp {
            laws: vec![ContactLaw::new(0.0, 0.0, 0.0)],
            op: Operator::Jacobian(op),
        }
    }

    /// The guard (2 levels, h = 1, budget 1e-3) around a script at tol 1e-4, and the log of
    /// the tolerances the script was called at.
    fn guarded(script: Vec<([f64; 3], Status)>) -> (Guarded, Arc<Mutex<Vec<f64>>>) {
        let tols = Arc::new(Mutex::new(Vec::new()));
        let s = Script {
            calls: 0,
            script,
            tol: 1e-4,
            tols: tols.clone(),
        };
        (Guarded::new(Box::new(s), 2, 1.0, 1e-3), tols)
    }

    #[test]
    fn keeps_the_least_overlap_level_when_every_level_is_over_budget() {
        let p = one_contact();
        // Level 0 converges with overlap 0.01; levels 1 and 2 hit the cap further off.
        let (mut g, tols) = guarded(vec![
            ([0.99, 0.0, 0.0], Status::Converged),
            ([0.5, 0.0, 0.0], Status::MaxIterations),
            ([0.2, 0.0, 0.0], Status::MaxIterations),
        ]);
        let mut r = vec![[0.0; 3]];
        let info = g.solve(&p, &mut r).unwrap();
        assert_eq!(r[0][0], 0.99);
        assert_eq!(info.status, Status::Stalled, "{info:?}");
        assert!(
            info.detail.contains("kept the level-0 solution"),
            "{}",
            info.detail
        );
        assert_eq!(g.level_counts, vec![0, 0, 1]);
        assert_eq!(*tols.lock().unwrap(), [1e-4, 1e-4 / 10.0, 1e-4 / 100.0]);
        assert_eq!(info.tightened_to, Some(1e-4 / 100.0));
        assert_eq!(g.solver.tol(), 1e-4, "the tolerance is restored");
    }

    /// The guard of [`guarded`] with a scripted fallback.
    fn with_fallback(script: Vec<([f64; 3], Status)>, fallback: ([f64; 3], Status)) -> Guarded {
        let (g, _) = guarded(script);
        let f = Script {
            calls: 0,
            script: vec![fallback],
            tol: 1e-6,
            tols: Arc::new(Mutex::new(Vec::new())),
        };
        g.with_fallback(Box::new(f))
    }

    #[test]
    fn the_fallback_solution_is_kept_when_it_overlaps_less() {
        let p = one_contact();
        let over = vec![
            ([0.99, 0.0, 0.0], Status::Converged),
            ([0.5, 0.0, 0.0], Status::MaxIterations),
            ([0.2, 0.0, 0.0], Status::MaxIterations),
        ];
        let mut g = with_fallback(over.clone(), ([1.0, 0.0, 0.0], Status::Converged));
        let mut r = vec![[0.0; 3]];
        let info = g.solve(&p, &mut r).unwrap();
        assert_eq!(r[0][0], 1.0);
        assert_eq!(info.status, Status::Converged, "{info:?}");
        assert!(info.fallback);
        assert_eq!(info.iterations, 4, "three levels and the fallback");
        assert_eq!(g.fallback_counts, [1, 1]);

        // A fallback that overlaps more is not kept: the least-overlap level, stalled.
        let mut g = with_fallback(over, ([0.5, 0.0, 0.0], Status::Converged));
        let mut r = vec![[0.0; 3]];
        let info = g.solve(&p, &mut r).unwrap();
        assert_eq!(r[0][0], 0.99);
        assert_eq!(info.status, Status::Stalled, "{info:?}");
        assert!(!info.fallback);
        assert!(info.detail.contains("not kept"), "{}", info.detail);
        assert_eq!(g.fallback_counts, [1, 0]);
    }

    #[test]
    fn an_unconverged_step_within_budget_takes_a_converged_fallback() {
        let p = one_contact();
        let mut g = with_fallback(
            vec![([1.0, 0.0, 0.0], Status::MaxIterations)],
            ([1.0005, 0.0, 0.0], Status::Converged),
        );
        let mut r = vec![[0.0; 3]];
        let info = g.solve(&p, &mut r).unwrap();
        assert_eq!(
            (r[0][0], info.status, info.fallback),
            (1.0005, Status::Converged, true)
        );
        // An unconverged fallback is not kept: the step's own solution and status stay.
        let mut g = with_fallback(
            vec![([1.0, 0.0, 0.0], Status::MaxIterations)],
            ([1.0005, 0.0, 0.0], Status::MaxIterations),
        );
        let mut r = vec![[0.0; 3]];
        let info = g.solve(&p, &mut r).unwrap();
        assert_eq!(
            (r[0][0], info.status, info.fallback),
            (1.0, Status::MaxIterations, false)
        );
        assert_eq!(g.fallback_counts, [1, 0]);
    }

    #[test]
    fn the_fallback_is_not_tried_on_a_converged_step_within_budget() {
        let p = one_contact();
        let mut g = with_fallback(
            vec![([1.0, 0.0, 0.0], Status::Converged)],
            ([0.0, 0.0, 0.0], Status::Converged),
        );
        let mut r = vec![[0.0; 3]];
        let info = g.solve(&p, &mut r).unwrap();
        assert_eq!((r[0][0], info.fallback), (1.0, false));
        assert_eq!(g.fallback_counts, [0, 0]);
    }

    #[test]
    fn returns_the_first_level_within_budget() {
        let p = one_contact();
        let (mut g, tols) = guarded(vec![
            ([0.9, 0.0, 0.0], Status::Converged),
            ([1.0, 0.0, 0.0], Status::Converged),
            ([0.0, 0.0, 0.0], Status::Converged),
        ]);
        let mut r = vec![[0.0; 3]];
        let info = g.solve(&p, &mut r).unwrap();
        assert_eq!(r[0][0], 1.0);
        assert_eq!(info.status, Status::Converged, "{info:?}");
        assert_eq!(g.level_counts, vec![0, 1, 0]);
        assert_eq!(*tols.lock().unwrap(), [1e-4, 1e-4 / 10.0]);
        assert_eq!(info.tightened_to, Some(1e-4 / 10.0));
    }
}
