//! Fallback attempts (see the module docs, "Fallback attempts"): a solve that ends neither
//! converged nor infeasible is tried again from the best impulses so far, in the other form
//! and with the lagged shift only, each attempt with its own budget.

use std::time::Instant;

use super::{LAGGED_ONLY, Newton, NewtonSettings};
use crate::problem::{Ccp, Operator};
use crate::residual::residuals;
use crate::status::Status;
use crate::{SolveError, SolveInfo};

/// Whether the face form of a Jacobian-form problem stays sparse: its block pattern has
/// `Σ_b k_b²` blocks (`k_b` the contacts of movable body b), here at most
/// [`FACE_BLOCKS_PER_CONTACT`] per contact. A movable wall or piston that touches many
/// contacts makes that block dense, and its LDLᵀ costs minutes where the body-space one costs
/// milliseconds (measured on the hard case `quasistatic_compression`: 445 s a step with the
/// face-form attempt, 1.1 s without).
pub(super) fn face_form_is_sparse(j: &crate::problem::JacobianOp) -> bool {
    use crate::problem::DOF;
    let nb = j.inv_mass.len() / DOF;
    let mut k = vec![0usize; nb];
    for pair in &j.bodies {
        for &b in pair {
            let b = b as usize;
            if b < nb && j.inv_mass[b * DOF..b * DOF + DOF].iter().any(|&m| m != 0.0) {
                k[b] += 1;
            }
        }
    }
    let blocks: usize = k.iter().map(|&x| x * x).sum();
    blocks <= FACE_BLOCKS_PER_CONTACT * j.bodies.len().max(1)
}

/// See `face_form_is_sparse`: a disc packing has about 10 blocks per contact (a disc touches
/// up to 6 contacts, and each contact two bodies).
const FACE_BLOCKS_PER_CONTACT: usize = 32;

/// The attempts tried after a configured solve that ends neither converged nor infeasible, in
/// order: the other form (when `other_form`: body space ↔ face space, a Jacobian-form problem
/// whose face form is sparse), then the configured form and the other form with the
/// exact-shift phase off (the lagged shift to the end). Measured on 40 recorded kneading steps
/// (N = 200, ν = 0.63, DLA) at tol 1e-10: the configured solve converges on 35, the attempts
/// bring it to 39 (`notes/newton.md`).
fn fallback_attempts(s: &NewtonSettings, other_form: bool) -> Vec<(&'static str, NewtonSettings)> {
    let lagged = NewtonSettings {
        exact_from: LAGGED_ONLY,
        ..s.clone()
    };
    let mut out = Vec::new();
    if other_form {
        out.push((
            "other form",
            NewtonSettings {
                face_form: !s.face_form,
                ..s.clone()
            },
        ));
    }
    if s.exact_from > LAGGED_ONLY {
        out.push(("lagged shift", lagged.clone()));
        if other_form {
            out.push((
                "other form, lagged shift",
                NewtonSettings {
                    face_form: !s.face_form,
                    ..lagged
                },
            ));
        }
    }
    out
}

impl Newton {
    /// A problem without caps: the configured attempt and, unless it converges (or proves the
    /// problem infeasible), the fallback attempts of `fallback_attempts`, each from the best
    /// impulses of the attempts before it and with its own budget of `max_iter`
    /// factorisations. The result is the best candidate of all attempts.
    pub(super) fn solve_uncapped(
        &mut self,
        p: &Ccp,
        r: &mut [[f64; 3]],
    ) -> Result<SolveInfo, SolveError> {
        let start = Instant::now();
        self.attempt = 0;
        let first = self.solve_attempt(p, r)?;
        if !self.settings.fallback
            || first.status.is_converged()
            || first.status == Status::Infeasible
        {
            return Ok(first);
        }
        // The other form is an attempt only where it is cheap: a Jacobian-form problem solved in
        // body space, whose face form stays sparse (or one solved in face space already).
        let other_form = match &p.op {
            Operator::Jacobian(j) => self.settings.face_form || face_form_is_sparse(j),
            Operator::Delassus(_) => false,
        };
        let configured = self.settings.clone();
        let mut best = first;
        let res = residuals(p, r);
        best.solver_residual = res.exact.max(res.exact_max);
        if best.solver_residual <= self.settings.fallback_above {
            return Ok(best);
        }
        let mut best_r = r.to_vec();
        let (mut iterations, mut factorizations) = (best.iterations, best.inner_iterations);
        let mut tried = vec![format!(
            "configured: {} {:.2e}",
            best.status.as_str(),
            best.solver_residual
        )];
        for (name, settings) in fallback_attempts(&configured, other_form) {
            self.settings = settings;
            self.attempt += 1;
            let mut rr = best_r.clone();
            let outcome = self.solve_attempt(p, &mut rr);
            self.settings = configured.clone();
            let mut info = outcome?;
            // Judged on the problem as given: an attempt in the other form measured its own.
            let res = residuals(p, &rr);
            info.solver_residual = res.exact.max(res.exact_max);
            iterations += info.iterations;
            factorizations += info.inner_iterations;
            tried.push(format!(
                "{name}: {} {:.2e}",
                info.status.as_str(),
                info.solver_residual
            ));
            let better = info.status.is_converged()
                || info.status == Status::Infeasible
                || info.solver_residual < best.solver_residual;
            if better {
                best = info;
                best_r = rr;
            }
            // An attempt that cannot improve on the impulses it started from ends the chain:
            // measured, the steps where that happens are at the method's accuracy floor
            // (1e-10 … 1e-8 on N = 1000 kneading steps), where no later attempt improved either.
            if !better || best.status.is_converged() || best.status == Status::Infeasible {
                break;
            }
        }
        r.copy_from_slice(&best_r);
        best.iterations = iterations;
        best.inner_iterations = factorizations;
        best.detail = format!("fallbacks [{}]; {}", tried.join(", "), best.detail);
        best.time_s = start.elapsed().as_secs_f64();
        Ok(best)
    }

    /// One attempt: in the problem's own form, or (modifier `face`) a Jacobian-form problem in
    /// its Delassus form, judged on the problem as given.
    pub(super) fn solve_attempt(
        &mut self,
        p: &Ccp,
        r: &mut [[f64; 3]],
    ) -> Result<SolveInfo, SolveError> {
        if !(self.settings.face_form && matches!(p.op, Operator::Jacobian(_))) {
            return self.solve_form(p, r);
        }
        let start = Instant::now();
        self.settings.validate()?;
        p.validate()?;
        let d = p.to_delassus();
        let mut info = self.solve_form(&d, r)?;
        // The status is judged on the problem as given: W = H M⁻¹ Hᵀ is exact up to
        // round-off, which must not turn a residual just above tol into a convergence.
        if info.status.is_converged() {
            let res = residuals(p, r);
            let m = res.exact.max(res.exact_max);
            if m > self.settings.tol {
                info.status = Status::Stalled;
                info.detail = format!(
                    "converged in the Delassus form, but the Jacobian form's residual is {m:.3e}; {}",
                    info.detail
                );
            }
            info.solver_residual = m;
        }
        info.time_s = start.elapsed().as_secs_f64();
        Ok(info)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{RandomCcpOptions, random_ccp};

    /// 100 contacts: a chain of discs (each touches two) keeps the face form sparse; one
    /// movable piston under all of them (10⁴ blocks) does not, and a kinematic one does not count.
    #[test]
    fn the_face_form_attempt_is_skipped_where_a_body_touches_many_contacts() {
        let op = |bodies: Vec<[u32; 2]>, nb: usize, piston_moves: bool| {
            let mut inv_mass = vec![1.0; 3 * nb];
            if !piston_moves {
                inv_mass[0..3].fill(0.0);
            }
            crate::problem::JacobianOp {
                inv_mass,
                bodies,
                ..Default::default()
            }
        };
        let chain: Vec<[u32; 2]> = (0..100).map(|a| [a + 1, a + 2]).collect();
        assert!(face_form_is_sparse(&op(chain, 102, true)));
        let piston: Vec<[u32; 2]> = (0..100).map(|a| [0, a + 1]).collect();
        assert!(!face_form_is_sparse(&op(piston.clone(), 101, true)));
        assert!(face_form_is_sparse(&op(piston, 101, false)));
        // A random packing, as the kneading steps are.
        let p = random_ccp(3, RandomCcpOptions::packing(8, 8));
        let Operator::Jacobian(j) = &p.op else {
            panic!("a Jacobian-form packing")
        };
        assert!(face_form_is_sparse(j));
    }
}
