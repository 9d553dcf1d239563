//! Capped normal impulses (yielding walls, [`crate::ContactLaw::cap`]) by an outer active set
//! on the caps around the uncapped Newton solve.
//!
//! For a frictionless contact (rows `N` only) the truncated law `0 ≤ r̃_n ≤ cap` splits into
//! three states: open (`r̃_n = 0, u_n ≥ 0`), closed (`0 < r̃_n < cap, u_n = 0`) and **at the
//! cap** (`r̃_n = cap, u_n ≤ 0`). A contact at the cap has a known impulse, so it leaves the
//! CCP: its impulse `cap · e_n` goes into the free velocity (`v_free += M⁻¹ H_nᵀ cap`), and the
//! remaining contacts form an ordinary CCP that Newton solves as it is. Then
//!
//! - a free capped contact whose impulse exceeds its cap joins the set at the cap;
//! - a contact at the cap whose normal velocity is positive (it would open, which the
//!   law does not allow at the cap) leaves it;
//!
//! until the set does not change (a primal–dual active-set iteration on the caps, Hüeber,
//! Stadler and Wohlmuth 2008, with the inner problems solved exactly), or after [`MAX_OUTER`]
//! rounds. An inner problem can be infeasible before the right contacts are at their caps (a
//! strut between rigid walls): then the capped contacts that are pushed into (`u_n < 0`) join.
//!
//! The status is judged on the problem as given, with the shared residual. A cap on a contact
//! with friction or rolling rows would leave a box-bounded friction row at the cap, which is not
//! a cone row: such problems, and Delassus-form problems with caps, are refused by name.

use std::time::Instant;

use super::Newton;
use crate::problem::{Ccp, DOF, JacobianOp, N, Operator, Rows};
use crate::residual::residuals;
use crate::status::Status;
use crate::{SolveError, SolveInfo};

/// Rounds of the outer active set before the solve reports `max_iter`.
pub const MAX_OUTER: usize = 20;

fn unsupported(why: &'static str) -> SolveError {
    SolveError::Unsupported {
        solver: "newton".into(),
        why,
    }
}

/// Solve `p`, which has capped contacts, by the outer active set (module docs).
pub(super) fn solve(
    newton: &mut Newton,
    p: &Ccp,
    r: &mut [[f64; 3]],
) -> Result<SolveInfo, SolveError> {
    let start = Instant::now();
    newton.settings.validate()?;
    p.validate()?;
    let Operator::Jacobian(j) = &p.op else {
        return Err(unsupported(
            "a normal-impulse cap (yielding wall) in the Delassus form; newton takes caps in the Jacobian form",
        ));
    };
    if p.laws.iter().any(|l| l.is_capped() && l.rows != Rows::N) {
        return Err(unsupported(
            "a normal-impulse cap on a contact with friction or rolling rows; newton takes caps on frictionless contacts",
        ));
    }
    p.start_impulses(r, newton.settings.warm_start)?;
    let nc = p.len();
    let cap = |a: usize| p.laws[a].cap;
    // Start: the contacts whose warm start is at (or beyond) the cap.
    let mut at_cap: Vec<bool> = (0..nc).map(|a| p.laws[a].at_cap(r[a][N])).collect();
    let mut total = SolveInfo::new(Status::MaxIterations);
    let mut inner_status = Status::MaxIterations;
    let mut inner_detail = String::new();
    let mut rounds = 0;
    let mut settled = false;
    let mut keep: Vec<usize> = Vec::with_capacity(nc);
    while rounds < MAX_OUTER {
        rounds += 1;
        // The reduced problem: the contacts not at their caps, the others' impulses in v_free.
        keep.clear();
        keep.extend((0..nc).filter(|&a| !at_cap[a]));
        let mut v_free = j.v_free.clone();
        for a in (0..nc).filter(|&a| at_cap[a]) {
            let [bi, bj] = j.bodies[a];
            let (bi, bj) = (bi as usize, bj as usize);
            for k in 0..DOF {
                v_free[bi * DOF + k] += j.inv_mass[bi * DOF + k] * j.jac[a][N][k] * cap(a);
                v_free[bj * DOF + k] += j.inv_mass[bj * DOF + k] * j.jac[a][N][DOF + k] * cap(a);
            }
        }
        // Only the contacts' arrays are subset; masses are copied once per round.
        let op = JacobianOp {
            inv_mass: j.inv_mass.clone(),
            v_free,
            bodies: keep.iter().map(|&a| j.bodies[a]).collect(),
            jac: keep.iter().map(|&a| j.jac[a]).collect(),
            b: keep.iter().map(|&a| j.b[a]).collect(),
        };
        let laws = keep
            .iter()
            .map(|&a| {
                let mut l = p.laws[a];
                l.cap = f64::INFINITY;
                l
            })
            .collect();
        let reduced = Ccp {
            laws,
            op: Operator::Jacobian(op),
        };
        let mut rr: Vec<[f64; 3]> = keep.iter().map(|&a| r[a]).collect();
        // Warm start from the current impulses in every round (the first round's start was
        // already decided by `start_impulses`).
        let warm = std::mem::replace(&mut newton.settings.warm_start, true);
        let inner = newton.solve_uncapped(&reduced, &mut rr);
        newton.settings.warm_start = warm;
        let inner = inner?;
        total.iterations += inner.iterations;
        total.inner_iterations += inner.inner_iterations;
        inner_status = inner.status;
        inner_detail = inner.detail;
        for (&a, x) in keep.iter().zip(&rr) {
            r[a] = *x;
        }
        for a in (0..nc).filter(|&a| at_cap[a]) {
            r[a] = [cap(a), 0.0, 0.0];
        }
        // Update the set at the cap.
        let u = p.velocities(r);
        let mut changed = false;
        for a in 0..nc {
            if !p.laws[a].is_capped() {
                continue;
            }
            if !at_cap[a] && r[a][N] > cap(a) {
                at_cap[a] = true;
                changed = true;
            } else if at_cap[a] && u[a][N] > 0.0 {
                at_cap[a] = false;
                changed = true;
            }
        }
        if !changed && inner_status == Status::Infeasible {
            for a in 0..nc {
                if p.laws[a].is_capped() && !at_cap[a] && u[a][N] < 0.0 {
                    at_cap[a] = true;
                    changed = true;
                }
            }
        }
        if !changed {
            settled = true;
            break;
        }
    }
    let res = residuals(p, r);
    let m = res.exact.max(res.exact_max);
    let n_cap = at_cap.iter().filter(|&&x| x).count();
    total.solver_residual = m;
    total.status = if m <= newton.settings.tol {
        Status::Converged
    } else if !settled {
        Status::MaxIterations
    } else if inner_status.is_converged() {
        Status::Stalled
    } else {
        inner_status
    };
    total.detail = format!(
        "caps: {rounds} rounds{}, {n_cap} contacts at the cap; last inner solve {inner_status}: {inner_detail}",
        if settled { "" } else { " (not settled)" }
    );
    total.time_s = start.elapsed().as_secs_f64();
    Ok(total)
}
