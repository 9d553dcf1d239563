//! The CCP by the Clarabel interior-point solver: the relaxed (associated) problem as one
//! convex QP, and the exact Coulomb law by the fixed point of Acary, Cadoux, Lemaréchal and
//! Malick (2011).
//!
//! # The relaxed problem
//!
//! With `û = u` the CCP `K ∋ r̃ ⊥ u = W r̃ + q ∈ K*` is the optimality system of the convex
//! QP `min ½ r̃ᵀ W r̃ + qᵀ r̃, r̃ ∈ K` (the dual form, [`dual`]), and equivalently of
//! `min ½ (v − v_free)ᵀ M (v − v_free), H v + b ∈ K*` (the primal velocity form, [`primal`]),
//! whose multipliers are the impulses. In 2D every `K_α` and `K_α*` is polyhedral, so both are
//! written with `NonnegativeConeT` face rows:
//!
//! ```text
//!   K_α  = { μ r̃_n ≥ |r_t|, μ_R r̃_n ≥ |m_r| }        (faces of K, dual form),
//!   K_α* = { u_n − σ_t μ u_t − σ_r μ_R u_r ≥ 0 }     (σ = ±1, faces of K*, primal form).
//! ```
//!
//! The primal form is the default: `P = M` is diagonal and each face row touches at most the
//! 6 dofs of two bodies, so its KKT matrix has `O(dofs + 6·faces)` nonzeros, while `P = W`
//! couples every pair of contacts that share a body (`O(Σ_bodies deg²)` 3×3 blocks).
//!
//! # The exact law: fixed point
//!
//! The exact law `K ∋ r̃ ⊥ û = u + s e_n ∈ K*` with `s_α = μ|u_t| + μ_R|u_r|` is the relaxed
//! law of a problem whose normal constant is shifted by `s`. With `s` frozen it is again a
//! convex QP (primal: `b_f += s_α` on every face of α; dual: `q_n,α += s_α`). Iterate
//!
//! ```text
//!   r̃ᵏ = QP(sᵏ);   uᵏ = W r̃ᵏ + q;   tᵏ_α = μ|uᵏ_t| + μ_R|uᵏ_r|;   sᵏ⁺¹ = sᵏ + θₖ (tᵏ − sᵏ)
//! ```
//!
//! until the exact-law residual [`crate::residuals`]`(p, r̃ᵏ).exact ≤ tol` (status
//! `Converged`) or `max_outer` QPs were solved (`MaxIterations`). Each QP is a fresh
//! interior-point solve (Clarabel has no warm start); the solver object is kept and only `b`
//! (primal) or `q` (dual) is updated, which reuses the equilibration, the KKT pattern and the
//! symbolic factorisation. `iterations` counts the QPs, `inner_iterations` the interior-point
//! iterations of all of them.
//!
//! Three safeguards, each measured to matter on random packings (`notes/clarabel.md`):
//! - **start**: `s⁰` is the shift of the impulses passed in (`warm_start`, default), which for
//!   zero impulses is the shift of the free velocities `q`; `warm_start = false` gives `s⁰ = 0`,
//!   the relaxed problem.
//! - **damping**: the plain iteration (θ = 1) often falls into a 2-cycle of contacts switching
//!   between stick and slip. θ starts at `relaxation` (1), halves whenever the residual
//!   increases (down to `relaxation/16`) and grows by 1.25 when it decreases.
//! - **feasibility**: `{v : H v + c + s e_n ∈ K*}` only grows with `s` (the certificate of
//!   infeasibility is an `r̃ ∈ K`, `Hᵀ r̃ = 0`, with `(c + s e_n)·r̃ < 0`, and `r̃_n ≥ 0`), and the
//!   set of feasible `s` is convex. An infeasible QP after a feasible one is retried with θ
//!   halved from the last feasible shift (down to θ/64); an infeasible first QP is retried
//!   with `s ← 2s + s(q)` (up to 4 times). The relaxed problem of a confined packing is
//!   often infeasible — it must dilate by `μ|u_t|` where walls do not let it — while the
//!   exact one is not.
//!
//! The fixed point is declared `Stalled` when 30 consecutive QPs fail to reduce the best
//! exact residual by 10%. It is not guaranteed to converge (the exact problem is non-convex
//! and may have several solutions); non-convergence is reported, never hidden.
//!
//! # Statuses
//!
//! Every Clarabel `SolverStatus` is mapped explicitly ([`map_status`]):
//!
//! | Clarabel | ours | why |
//! |---|---|---|
//! | `Solved` | `Converged` | its tolerances are met |
//! | `AlmostSolved` | `Stalled` | only the *reduced* tolerances are met: it stopped for lack of progress close to the tolerance |
//! | `MaxIterations` | `MaxIterations` | |
//! | `MaxTime` | `MaxIterations` | a budget ran out (we set no time limit) |
//! | `NumericalError` | `NumericalFailure` | failed factorisation or NaN |
//! | `InsufficientProgress` | `Stalled` | |
//! | `PrimalInfeasible`, `AlmostPrimalInfeasible`, `DualInfeasible`, `AlmostDualInfeasible` | `Infeasible` | |
//! | `CallbackTerminated` | `Stalled` | (we install no callback) |
//! | `Unsolved` | `NumericalFailure` | the solver did not run |
//!
//! For the relaxed solver this is the reported status, except that `Solved` with a
//! relaxed-law residual above `tol` is reported `Stalled` (an interior-point solution is only
//! `O(√μ)`-complementary on degenerate contacts, see [`ClarabelSettings::ipm_tol`]). For the
//! exact solver the stopping
//! criterion is the external residual: an inner `AlmostSolved` does not stop the fixed point,
//! and once the exact residual is below `tol` the status is `Converged`; any other inner
//! status stops it with the mapped status (`InsufficientProgress` is treated like
//! `AlmostSolved` there: the iterate is judged by the residual; an infeasible QP first goes
//! through the feasibility safeguard). A non-finite solution is a `NumericalFailure`, a panic
//! inside Clarabel is caught and reported the same way.

pub mod dual;
pub mod primal;
pub mod settings;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

use ::clarabel::algebra::CscMatrix;
use ::clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

pub use settings::{ClarabelSettings, Form, LinearSolver};

use crate::error::ProblemError;
use crate::problem::{Operator, R, T};
use crate::{Ccp, SolveError, SolveInfo, Solver, Status, residuals};

/// The fixed point is declared `Stalled` when `STALL_WINDOW` consecutive QPs fail to bring
/// the exact residual below `STALL_FACTOR` × the best so far: it has reached the accuracy
/// floor of the inner solves, or converges too slowly (rate > 0.98 per QP) to be worth it.
const STALL_WINDOW: usize = 30;
const STALL_FACTOR: f64 = 0.9;
/// Attempts to make an infeasible first QP feasible by enlarging its shift.
const MAX_RESTORATIONS: usize = 4;

/// One QP in Clarabel's form `min ½ xᵀPx + qᵀx, Ax + s = b, s ∈ cones`.
pub(crate) struct Qp {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

/// Why a QP could not be assembled.
pub(crate) enum BuildError {
    /// Bad problem data (e.g. a non-symmetric `W`).
    Problem(ProblemError),
    /// An internal failure, reported as a numerical failure.
    Numerical(String),
}

/// The assembled form and its map back to impulses.
enum Map {
    Primal(primal::PrimalMap),
    Dual(dual::DualMap),
}

/// Map a Clarabel status to ours (see the module docs for the table).
pub fn map_status(s: SolverStatus) -> Status {
    match s {
        SolverStatus::Solved => Status::Converged,
        SolverStatus::AlmostSolved => Status::Stalled,
        SolverStatus::MaxIterations | SolverStatus::MaxTime => Status::MaxIterations,
        SolverStatus::NumericalError | SolverStatus::Unsolved => Status::NumericalFailure,
        SolverStatus::InsufficientProgress | SolverStatus::CallbackTerminated => Status::Stalled,
        SolverStatus::PrimalInfeasible
        | SolverStatus::DualInfeasible
        | SolverStatus::AlmostPrimalInfeasible
        | SolverStatus::AlmostDualInfeasible => Status::Infeasible,
    }
}

/// The Clarabel solver (relaxed QP or exact law by fixed point, see the module docs).
#[derive(Clone, Debug, Default)]
pub struct Clarabel {
    /// Settings.
    pub settings: ClarabelSettings,
}

impl Clarabel {
    /// A solver with these settings.
    pub fn new(settings: ClarabelSettings) -> Self {
        Clarabel { settings }
    }

    /// The form used for `p` (resolves [`Form::Auto`]).
    pub fn form_for(&self, p: &Ccp) -> Form {
        match (self.settings.form, &p.op) {
            (Form::Auto, Operator::Jacobian(_)) => Form::Primal,
            (Form::Auto, Operator::Delassus(_)) => Form::Dual,
            (f, _) => f,
        }
    }

    fn clarabel_settings(&self, form: Form) -> DefaultSettings<f64> {
        let s = &self.settings;
        let tol = s.effective_ipm_tol(form);
        DefaultSettings {
            max_iter: s.max_iter,
            verbose: s.verbose,
            tol_gap_abs: tol,
            tol_gap_rel: tol,
            tol_feas: tol,
            direct_solve_method: s.linear_solver.as_str().to_string(),
            // Data updates (b or q between fixed-point iterations) need the original structure.
            presolve_enable: false,
            input_sparse_dropzeros: false,
            max_threads: 1,
            ..DefaultSettings::default()
        }
    }
}

/// Contact-wise normal shift `s_α = μ|u_t| + μ_R|u_r|` of the impulses `r`.
fn normal_shift(p: &Ccp, r: &[[f64; 3]]) -> Vec<f64> {
    p.velocities(r)
        .iter()
        .zip(&p.laws)
        .map(|(u, l)| {
            let mut s = 0.0;
            if l.rows.has_t() {
                s += l.mu * u[T].abs();
            }
            if l.rows.has_r() {
                s += l.mu_r * u[R].abs();
            }
            s
        })
        .collect()
}

fn panic_message(e: &(dyn std::any::Any + Send)) -> String {
    e.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| e.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

impl Solver for Clarabel {
    fn name(&self) -> String {
        if self.settings.exact {
            "clarabel".into()
        } else {
            "clarabel-relaxed".into()
        }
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
        if r.len() != p.len() {
            return Err(SolveError::ImpulseLength {
                expected: p.len(),
                found: r.len(),
            });
        }
        p.validate()?;
        let form = self.form_for(p);
        let detail = format!("{}/{}", form.as_str(), self.settings.linear_solver.as_str());
        let mut info = SolveInfo {
            solver_residual: 0.0,
            detail: detail.clone(),
            ..SolveInfo::new(Status::Converged)
        };
        if p.is_empty() {
            info.time_s = start.elapsed().as_secs_f64();
            return Ok(info);
        }

        let built = match (form, &p.op) {
            (Form::Primal, Operator::Jacobian(j)) => {
                let (qp, map) = primal::build(p, j);
                Ok((qp, Map::Primal(map)))
            }
            (Form::Primal, Operator::Delassus(_)) => {
                return Err(SolveError::Unsupported {
                    solver: self.name(),
                    why: "the primal form needs a Jacobian operator; use the dual form",
                });
            }
            _ => dual::build(p).map(|(qp, map)| (qp, Map::Dual(map))),
        };
        let (qp, map) = match built {
            Ok(x) => x,
            Err(BuildError::Problem(e)) => return Err(e.into()),
            Err(BuildError::Numerical(msg)) => {
                info.status = Status::NumericalFailure;
                info.detail = format!("{detail}: {msg}");
                info.time_s = start.elapsed().as_secs_f64();
                return Ok(info);
            }
        };

        let settings = self.clarabel_settings(form);
        let created = catch_unwind(AssertUnwindSafe(|| {
            DefaultSolver::new(&qp.p, &qp.q, &qp.a, &qp.b, &qp.cones, settings)
        }));
        let mut solver = match created {
            Ok(Ok(s)) => s,
            Ok(Err(e)) => {
                info.status = Status::NumericalFailure;
                info.detail = format!("{detail}: clarabel setup failed: {e}");
                info.time_s = start.elapsed().as_secs_f64();
                return Ok(info);
            }
            Err(e) => {
                info.status = Status::NumericalFailure;
                info.detail = format!(
                    "{detail}: clarabel panicked in setup: {}",
                    panic_message(&*e)
                );
                info.time_s = start.elapsed().as_secs_f64();
                return Ok(info);
            }
        };

        let exact = self.settings.exact;
        let theta_max = self.settings.relaxation;
        let mut theta = theta_max;
        let zero = vec![[0.0; 3]; p.len()];
        // Shift of the free velocities, used to restore feasibility.
        let s_free = normal_shift(p, &zero);
        let warm = exact && self.settings.warm_start && r.iter().flatten().all(|x| x.is_finite());
        let mut shift = if warm {
            normal_shift(p, r)
        } else {
            vec![0.0; p.len()]
        };
        // The last feasible QP's shift and the shift its solution asks for.
        let mut accepted: Option<(Vec<f64>, Vec<f64>)> = None;
        let mut restorations = 0;
        let mut rk = zero.clone();
        let (mut out, mut best_res): (Option<Vec<[f64; 3]>>, f64) = (None, f64::INFINITY);
        let mut notes = Vec::new();
        let (mut best, mut since_best, mut prev_res) = (f64::INFINITY, 0, f64::INFINITY);
        let update = |solver: &mut DefaultSolver<f64>, shift: &[f64]| match &map {
            Map::Primal(m) => solver.update_b(&m.shifted_b(shift)),
            Map::Dual(m) => solver.update_q(&m.shifted_q(shift)),
        };
        let mut pending_update = shift.iter().any(|&x| x != 0.0);
        loop {
            if pending_update && let Err(e) = update(&mut solver, &shift) {
                info.status = Status::NumericalFailure;
                notes.push(format!("clarabel data update failed: {e}"));
                break;
            }
            pending_update = true;
            info.iterations += 1;
            if let Err(e) = catch_unwind(AssertUnwindSafe(|| solver.solve())) {
                info.status = Status::NumericalFailure;
                notes.push(format!("clarabel panicked: {}", panic_message(&*e)));
                break;
            }
            let sol = &solver.solution;
            info.inner_iterations += sol.iterations as usize;
            let status = map_status(sol.status);
            if !sol.x.iter().chain(&sol.z).all(|v| v.is_finite()) {
                info.status = Status::NumericalFailure;
                notes.push(format!(
                    "non-finite solution (clarabel {:?}) in QP {}",
                    sol.status, info.iterations
                ));
                break;
            }
            if exact && status == Status::Infeasible && info.iterations < self.settings.max_outer {
                // The QP's feasible set grows with s (module docs): back off towards the last
                // feasible shift, or enlarge the first one.
                match &accepted {
                    Some((s_acc, t_acc)) if theta > theta_max / 64.0 => {
                        theta *= 0.5;
                        for ((s, a), t) in shift.iter_mut().zip(s_acc).zip(t_acc) {
                            *s = a + theta * (t - a);
                        }
                        continue;
                    }
                    None if restorations < MAX_RESTORATIONS => {
                        restorations += 1;
                        for (s, f) in shift.iter_mut().zip(&s_free) {
                            *s = 2.0 * *s + f;
                        }
                        continue;
                    }
                    _ => {}
                }
            }
            if status == Status::Infeasible {
                // A certificate, not a solution: keep the last solution.
                info.status = status;
                notes.push(format!(
                    "clarabel {:?} in QP {}",
                    sol.status, info.iterations
                ));
                break;
            }
            match &map {
                Map::Primal(m) => m.impulses(&sol.z, &mut rk),
                Map::Dual(m) => m.impulses(&sol.x, &mut rk),
            }
            // Exact law: the external residual decides, so an inner solve that stopped close
            // to its tolerance (AlmostSolved, InsufficientProgress) still feeds the fixed point.
            let usable = matches!(
                sol.status,
                SolverStatus::Solved | SolverStatus::AlmostSolved
            ) || (exact && sol.status == SolverStatus::InsufficientProgress);
            if !usable {
                info.status = status;
                notes.push(format!(
                    "clarabel {:?} in QP {}",
                    sol.status, info.iterations
                ));
                // A failed QP's iterate is returned only when there is nothing better.
                if out.is_none() {
                    out = Some(rk.clone());
                }
                break;
            }
            if !exact {
                // Judged like the exact solver: by the external (relaxed-law) residual.
                let res = residuals(p, &rk).relaxed;
                out = Some(rk.clone());
                info.status = status;
                if status == Status::Converged && (res > self.settings.tol || res.is_nan()) {
                    info.status = Status::Stalled;
                    notes.push(format!(
                        "clarabel Solved, but relaxed residual {res:e} > tol"
                    ));
                }
                break;
            }
            let res = residuals(p, &rk).exact;
            if res < best_res || out.is_none() {
                best_res = res;
                out = Some(rk.clone());
            }
            if res <= self.settings.tol {
                info.status = Status::Converged;
                if sol.status != SolverStatus::Solved {
                    notes.push(format!("last QP {:?}", sol.status));
                }
                break;
            }
            if res < STALL_FACTOR * best {
                best = res;
                since_best = 0;
            } else {
                since_best += 1;
                if since_best >= STALL_WINDOW {
                    info.status = Status::Stalled;
                    notes.push(format!("fixed point stalled at exact residual {best:e}"));
                    break;
                }
            }
            if info.iterations >= self.settings.max_outer {
                info.status = Status::MaxIterations;
                break;
            }
            // Adaptive damping: an increase of the residual (typically a 2-cycle of contacts
            // switching between stick and slip) halves θ, a decrease lets it grow back.
            theta = if res > prev_res {
                (0.5 * theta).max(theta_max / 16.0)
            } else {
                (1.25 * theta).min(theta_max)
            };
            prev_res = res;
            let target = normal_shift(p, &rk);
            accepted = Some((shift.clone(), target.clone()));
            for (s, t) in shift.iter_mut().zip(&target) {
                *s += theta * (t - *s);
            }
        }
        // The returned impulses: the relaxed QP's solution, or the fixed point's best iterate
        // (its last one when converged). Left as passed in when no QP produced one.
        if let Some(x) = out {
            r.copy_from_slice(&x);
            let res = residuals(p, r);
            info.solver_residual = if exact { res.exact } else { res.relaxed };
        }
        if !notes.is_empty() {
            info.detail = format!("{detail}: {}", notes.join("; "));
        }
        info.time_s = start.elapsed().as_secs_f64();
        Ok(info)
    }
}
