//! Presolves (see the module docs, "Presolves"): before the first attempt an NSGS run may move
//! the start, to a fixed tolerance ([`NewtonSettings::presolve_tol`]) or to the solve's own
//! ([`NewtonSettings::presolve_to_tol`], in chunks judged by their rate).

use super::{NewtonSettings, PRETOL_CHUNK, PRETOL_FLOOR, infeasible};
use crate::problem::Ccp;
use crate::residual::residuals;
use crate::status::Status;
use crate::{SolveError, SolveInfo, Solver};

/// The presolve ([`NewtonSettings::presolve_tol`], [`NewtonSettings::presolve_to_tol`]):
/// NSGS with focus sweeps from `r` towards `target`, kept when it lowers the shared residual.
/// Returns a line for the solve's detail and whether it reached its target.
pub(super) fn presolve(
    p: &Ccp,
    s: &NewtonSettings,
    target: PresolveTarget,
    r: &mut [[f64; 3]],
) -> Result<(String, bool), SolveError> {
    let before = residuals(p, r);
    let before = before.exact.max(before.exact_max);
    let mut rr = r.to_vec();
    let (info, gave_up) = match target {
        PresolveTarget::Fixed(tol) => (
            presolve_nsgs(tol, s.presolve_sweeps).solve(p, &mut rr)?,
            false,
        ),
        PresolveTarget::Projected(tol) => projected_presolve(p, tol, s.presolve_sweeps, &mut rr)?,
    };
    let after = residuals(p, &rr);
    let after = after.exact.max(after.exact_max);
    let kept = after.is_finite() && after < before && infeasible::max_abs(&rr).is_finite();
    if kept {
        r.copy_from_slice(&rr);
    }
    let note = format!(
        "presolve: nsgs {} sweeps {}{} {before:.2e} -> {after:.2e}{}",
        info.iterations,
        info.status.as_str(),
        if gave_up { " (rate too slow)" } else { "" },
        if kept { "" } else { " (not kept)" }
    );
    Ok((note, kept && info.status.is_converged()))
}

/// The presolve's NSGS: focus sweeps (`nsgs-f3`) from the start it is given.
fn presolve_nsgs(tol: f64, max_iter: usize) -> crate::nsgs::Nsgs {
    crate::nsgs::Nsgs::new(crate::nsgs::NsgsSettings {
        tol,
        max_iter,
        focus: 3,
        warm_start: true,
        ..Default::default()
    })
}

/// What a presolve aims at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum PresolveTarget {
    /// NSGS to this tolerance within the sweep cap (`presolve_tol`).
    Fixed(f64),
    /// NSGS to this tolerance (the solve's own) in chunks, given up when its rate cannot make
    /// it within the cap (`presolve_to_tol`).
    Projected(f64),
}

impl NewtonSettings {
    /// The presolve this solve makes, if any.
    pub(super) fn presolve_target(&self) -> Option<PresolveTarget> {
        if self.presolve_to_tol && self.tol >= PRETOL_FLOOR {
            Some(PresolveTarget::Projected(self.tol))
        } else if self.presolve_tol > 0.0 {
            Some(PresolveTarget::Fixed(self.presolve_tol))
        } else {
            None
        }
    }
}

/// NSGS towards `tol` in chunks of [`PRETOL_CHUNK`] sweeps, at most `cap` in all. After each
/// chunk but the first, the geometric rate `q` of the residual since the first chunk,
/// `(res_k / res_1)^(1/sweeps since)`, projects
/// `ln(tol / res_k) / ln q` more sweeps; when that exceeds what is left of the cap (or the
/// residual did not fall) the presolve ends there. Returns NSGS's last info, with the sweeps of
/// all chunks, and whether it gave up early.
fn projected_presolve(
    p: &Ccp,
    tol: f64,
    cap: usize,
    r: &mut [[f64; 3]],
) -> Result<(SolveInfo, bool), SolveError> {
    let mut nsgs = presolve_nsgs(tol, PRETOL_CHUNK);
    let mut done = 0;
    // The residual after the first chunk: the rate is judged from there on, over every chunk
    // since, because the in-sweep residual of a single chunk wanders.
    let mut first: Option<(usize, f64)> = None;
    loop {
        let chunk = PRETOL_CHUNK.min(cap - done);
        nsgs.settings.max_iter = chunk;
        let mut info = nsgs.solve(p, r)?;
        done += info.iterations;
        info.iterations = done;
        if info.status != Status::MaxIterations || done >= cap {
            return Ok((info, false));
        }
        let res = info.solver_residual;
        match first {
            None => first = Some((done, res)),
            Some((at, res1)) => {
                let q = (res / res1).powf(1.0 / (done - at) as f64);
                let needed = if q < 1.0 {
                    (tol / res).ln() / q.ln()
                } else {
                    f64::INFINITY
                };
                if !(needed <= (cap - done) as f64) {
                    return Ok((info, true));
                }
            }
        }
    }
}
