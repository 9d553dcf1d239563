//! What a solve returns (see the module docs, "Statuses"): the best bounded candidate of all
//! iterates ([`Candidate`]), the flat exact-shift phase that ends an attempt as stalled
//! ([`FlatRun`]), and the detail line of the solve ([`describe`]).

use super::work::Work;
use super::{FLAT_RATIO, Phase, infeasible};
use crate::SolveInfo;

/// An iterate whose impulses exceed `BOUNDED` times the larger of the problem's impulse scale and
/// the warm start is no candidate: it is never returned and cannot converge, however small its
/// residual (which is relative to the impulses). Measured on the full hard cases before: floor
/// forces of 1e15 instead of 3.8e3, discs thrown 1e6 r, and a "converged" iterate 1e9 times the
/// warm start that threw `mass_ratio`'s bed apart. (The certificate of an infeasible step is
/// tested from `infeasible::GROWTH` = 1e7 on.)
pub(super) const BOUNDED: f64 = 1e4;

/// The best candidate so far: its shared residual (its impulses are in the solve's `r`) and
/// the bound on a candidate's impulses ([`BOUNDED`]). `r` only ever holds the start or a
/// candidate within the bound, so whatever status the solve ends with, it hands no diverging
/// iterate to the time stepper.
pub(super) struct Candidate {
    /// Shared residual `max(exact, exact_max)` of the impulses in `r`.
    pub(super) best: f64,
    /// The bound on a candidate's impulses.
    pub(super) limit: f64,
}

impl Candidate {
    /// Offer the iterate's impulses `rk` with shared residual `measure`: kept in `r` (and as
    /// `info.solver_residual`) when bounded and better. Returns whether it is bounded.
    pub(super) fn offer(
        &mut self,
        rk: &[[f64; 3]],
        measure: f64,
        r: &mut [[f64; 3]],
        info: &mut SolveInfo,
    ) -> bool {
        let sane = infeasible::max_abs(rk) <= self.limit;
        if sane && measure < self.best {
            self.best = measure;
            r.copy_from_slice(rk);
            info.solver_residual = measure;
        }
        sane
    }
}

/// Shared residuals of the current run of consecutive exact-shift iterates, against the window
/// [`super::NewtonSettings::flat_window`] (0: never flat).
pub(super) struct FlatRun {
    run: Vec<f64>,
    window: usize,
}

impl FlatRun {
    /// An empty run judged over `window` iterates.
    pub(super) fn new(window: usize) -> FlatRun {
        FlatRun {
            run: Vec::new(),
            window,
        }
    }

    /// Add the iterate of `phase` with residual `measure`; `Some(detail)` when the last
    /// `window` exact-shift iterates lie within [`FLAT_RATIO`] of each other.
    pub(super) fn push(&mut self, phase: Phase, measure: f64) -> Option<String> {
        if phase == Phase::ExactShift {
            self.run.push(measure);
        } else {
            self.run.clear();
        }
        let flat_window = self.window;
        if flat_window > 0 && self.run.len() >= flat_window {
            let tail = &self.run[self.run.len() - flat_window..];
            let lo = tail.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = tail.iter().cloned().fold(0.0f64, f64::max);
            if hi <= FLAT_RATIO * lo {
                return Some(format!(
                    "exact-shift phase flat at {lo:.2e} for {flat_window} factorizations"
                ));
            }
        }
        None
    }
}

/// The solve's detail: its notes (presolve, start polish), the status's own detail, then the
/// form, system size and counters (`t_sym` the symbolic analysis's time).
pub(super) fn describe(
    info: &mut SolveInfo,
    mut notes: Vec<String>,
    w: &Work,
    t_sym: f64,
    polishes: usize,
) {
    let n = w.kkt.size();
    let (nnz, nl) = w.kkt.nnz();
    if !notes.is_empty() {
        notes.push(std::mem::take(&mut info.detail));
        notes.retain(|n| !n.is_empty());
        info.detail = notes.join("; ");
    }
    let prefix = if info.detail.is_empty() {
        String::new()
    } else {
        format!("{}; ", info.detail)
    };
    info.detail = format!(
        "{prefix}{} n={} nnz={} L={} symbolic={:.2e}s factor={:.2e}s factorizations={} solves={} polish_attempts={}",
        if w.kkt.is_body() { "body" } else { "face" },
        n,
        nnz,
        nl,
        t_sym,
        w.t_factor,
        w.factorizations,
        w.solves,
        polishes
    );
}
