//! Phase 1, the interior point (see the module docs): one solve in the problem's own form (body
//! space for the Jacobian form, face space for the Delassus form). The start is pushed into the
//! interior; each iteration is one Mehrotra predictor–corrector step, with the lagged shift far
//! from the solution and the exact one ([`super::exact_shift`]) once μ is small, and the
//! active-set phase ([`super::polish`]) is tried whenever the iterate is accurate.

use std::time::Instant;

use super::exact_shift::{newton_solve, slip_coefficients, slip_term};
use super::kkt::{self, Kkt};
use super::polish::{PolishOutcome, polish};
use super::presolve::presolve;
use super::status::{BOUNDED, Candidate, FlatRun, describe};
use super::work::{Point, Work};
use super::{Newton, NewtonSettings, Phase, infeasible};
use crate::problem::Ccp;
use crate::residual::residuals;
use crate::status::Status;
use crate::{SolveError, SolveInfo};

/// Re-centrings of a blocked interior-point step before the solver reports a stall.
const MAX_RECENTERS: usize = 3;

/// Largest step in (0, 1] keeping `x + α dx ≥ 0` (fraction `frac` of the way to the boundary).
fn step_to_boundary(x: &[f64], dx: &[f64], frac: f64) -> f64 {
    let mut a = 1.0f64;
    for (xi, di) in x.iter().zip(dx) {
        if *di < 0.0 {
            a = a.min(-frac * xi / di);
        }
    }
    a
}

impl Newton {
    /// One solve in the problem's own form (body space for the Jacobian form, face space for
    /// the Delassus form).
    pub(super) fn solve_form(
        &mut self,
        p: &Ccp,
        r: &mut [[f64; 3]],
    ) -> Result<SolveInfo, SolveError> {
        let start = Instant::now();
        let s = self.settings.clone();
        s.validate()?;
        p.validate()?;
        let nc = p.len();
        p.start_impulses(r, s.warm_start)?;
        let mut info = SolveInfo::new(Status::MaxIterations);
        let mut notes = Vec::new();
        // Whether the start is one the active-set phase can finish from: a presolve that did
        // not reach its tolerance within its sweeps leaves a step in transient motion, from
        // which the phase converges too rarely to pay for itself.
        let mut polish_start = s.start_polish > 0 && self.attempt == 0;
        if let Some(target) = s.presolve_target().filter(|_| self.attempt == 0 && nc > 0) {
            let (note, reached) = presolve(p, &s, target, r)?;
            notes.push(note);
            polish_start &= reached;
        }
        if nc == 0 {
            info.status = Status::Converged;
            info.solver_residual = 0.0;
            info.time_s = start.elapsed().as_secs_f64();
            return Ok(info);
        }
        // Converged already (a warm start that solves the step)?
        let res0 = residuals(p, r);
        if res0.exact.max(res0.exact_max) <= s.tol {
            info.status = Status::Converged;
            info.solver_residual = res0.exact.max(res0.exact_max);
            info.detail = notes.join("; ");
            info.time_s = start.elapsed().as_secs_f64();
            return Ok(info);
        }

        let t_sym = Instant::now();
        let kkt = match Kkt::new_cached(p, &mut self.symbolic) {
            Ok(k) => k,
            Err(e) => {
                info.status = Status::NumericalFailure;
                info.detail = e.to_string();
                info.time_s = start.elapsed().as_secs_f64();
                return Ok(info);
            }
        };
        let t_sym = t_sym.elapsed().as_secs_f64();
        let mut w = Work::new(p, kkt, s.ac_weight, self.trace.take(), self.attempt);
        let (mut ipm, start_point) = Interior::start(&w, r, polish_start);
        // The start is a candidate too: `r` holds it, and an iterate replaces it only when its
        // residual is smaller (the interior point's first iterates, pushed into the interior,
        // are often far worse than a good warm start: measured 1.0e-10 -> 4.5e-2 on a stalled
        // hard-case step).
        let mut cand = Candidate {
            best: res0.exact.max(res0.exact_max),
            limit: BOUNDED * infeasible::impulse_scale(p).max(infeasible::max_abs(r)),
        };
        info.solver_residual = cand.best;
        // The active-set phase from the start ([`NewtonSettings::start_polish`]); the interior
        // point only where it does not converge.
        let done = match start_point {
            Some((x0, u0)) => {
                start_polish(&mut w, &s, &x0, &u0, &mut cand, r, &mut info, &mut notes)
            }
            None => false,
        };
        if !done {
            ipm.run(&mut w, &s, &mut cand, r, &mut info);
        }
        self.trace = w.trace.take();
        info.inner_iterations = w.factorizations;
        describe(&mut info, notes, &w, t_sym, ipm.polishes);
        info.time_s = start.elapsed().as_secs_f64();
        Ok(info)
    }
}

/// The active-set phase from the start itself, with [`NewtonSettings::start_polish`]
/// iterations; its note goes to `notes`. Returns whether it converged (the solve is done).
#[allow(clippy::too_many_arguments)]
fn start_polish(
    w: &mut Work,
    s: &NewtonSettings,
    x0: &Point,
    u0: &[[f64; 3]],
    cand: &mut Candidate,
    r: &mut [[f64; 3]],
    info: &mut SolveInfo,
    notes: &mut Vec<String>,
) -> bool {
    let p = w.p;
    let zeros = vec![[0.0; 3]; p.len()];
    w.record(Phase::Start, cand.best);
    let sp = NewtonSettings {
        polish_iterations: s.start_polish,
        ..s.clone()
    };
    match polish(w, &sp, x0, u0, cand, r, info) {
        Ok(PolishOutcome::Converged(rr)) if infeasible::check(p, &zeros, &rr).is_none() => {
            r.copy_from_slice(&rr);
            info.status = Status::Converged;
            info.solver_residual = cand.best;
            notes.push(format!(
                "start polish: converged in {} factorizations",
                w.factorizations
            ));
            true
        }
        Ok(_) => {
            notes.push(format!(
                "start polish: not converged in {} factorizations (best {:.2e})",
                w.factorizations, cand.best
            ));
            false
        }
        Err(e) => {
            notes.push(format!("start polish: {e}"));
            false
        }
    }
}

/// The interior point's iterate and everything it carries from one iteration to the next.
pub(super) struct Interior {
    x: Point,
    /// Contact velocities of `x`.
    u: Vec<[f64; 3]>,
    /// Mean complementarity `λ·g / n_f` of the start pushed into the interior.
    mu0: f64,
    c: Vec<f64>,
    lin: Vec<f64>,
    rd: Vec<f64>,
    rp: Vec<f64>,
    rhs: Vec<f64>,
    dinv: Vec<f64>,
    dlam_aff: Vec<f64>,
    dg_aff: Vec<f64>,
    dg: Vec<f64>,
    st: Vec<f64>,
    last_polish: f64,
    prev_measure: f64,
    /// Cleared when an exact-shift step is blocked: the inexact (GMRES) direction of a
    /// slip term that is wrong on a few rows can point out of the interior at once.
    exact_allowed: bool,
    recenters: usize,
    /// The phase that produced the current iterate.
    last_phase: Phase,
    /// Active-set phases tried from the interior iterates.
    pub(super) polishes: usize,
}

/// What an interior-point step left to do.
enum Next {
    /// Go on with the next iteration.
    Iterate,
    /// The solve ends (the status is set).
    Stop,
}

impl Interior {
    /// The initial point: the warm start's multipliers and velocities, pushed into the interior
    /// by Mehrotra's shift (with a floor for a cold start). With `polish_start`, also the start
    /// itself (before the push), for the active-set phase from it.
    #[allow(clippy::type_complexity)]
    fn start(
        w: &Work,
        r: &[[f64; 3]],
        polish_start: bool,
    ) -> (Interior, Option<(Point, Vec<[f64; 3]>)>) {
        let p = w.p;
        let (nc, nf, nm) = (p.len(), w.kkt.nf, w.kkt.nm);
        let mut x = Point {
            v: vec![0.0; nm],
            lambda: vec![0.0; nf],
            g: vec![0.0; nf],
        };
        for a in 0..nc {
            let (lo, hi) = (w.kkt.face_ptr[a], w.kkt.face_ptr[a + 1]);
            let rr = crate::cone::project(&p.laws[a], r[a]);
            w.kkt.rays[a].split(rr, 0.0, &mut x.lambda[lo..hi]);
        }
        if w.kkt.is_body() {
            w.kkt.velocities_of(&x.lambda, &mut x.v);
        }
        let mut u = w.velocities(&x);
        let start_point = polish_start.then(|| (x.clone(), u.clone()));
        let mut c = vec![0.0; nf];
        w.constants(&u, &mut c);
        let mut lin = vec![0.0; nf];
        w.kkt.slack_linear(&x.v, &x.lambda, &mut lin);
        // Mehrotra's shift into the interior (with a floor for a cold start).
        for f in 0..nf {
            x.g[f] = lin[f] + c[f];
        }
        let gmin = x.g.iter().cloned().fold(f64::INFINITY, f64::min);
        let lmin = x.lambda.iter().cloned().fold(f64::INFINITY, f64::min);
        let mut dg0 = (-1.5 * gmin).max(0.0);
        let mut dl0 = (-1.5 * lmin).max(0.0);
        let gscale =
            x.g.iter()
                .map(|v| v.abs())
                .fold(0.0f64, f64::max)
                .max(f64::MIN_POSITIVE);
        let lscale = x.lambda.iter().map(|v| v.abs()).fold(0.0f64, f64::max);
        let lscale = if lscale > 0.0 {
            lscale
        } else {
            // Cold start: the impulse that stops the free motion sets the scale.
            (0..nf)
                .map(|f| w.rho[f] * x.g[f].abs())
                .fold(f64::MIN_POSITIVE, f64::max)
        };
        dg0 = dg0.max(1e-8 * gscale);
        dl0 = dl0.max(1e-8 * lscale);
        let dot: f64 = (0..nf).map(|f| (x.g[f] + dg0) * (x.lambda[f] + dl0)).sum();
        let sg: f64 = x.g.iter().map(|g| g + dg0).sum();
        let sl: f64 = x.lambda.iter().map(|l| l + dl0).sum();
        let (dg1, dl1) = (dg0 + 0.5 * dot / sl, dl0 + 0.5 * dot / sg);
        for f in 0..nf {
            x.lambda[f] += dl1;
            x.g[f] += dg1;
        }
        if w.kkt.is_body() {
            w.kkt.velocities_of(&x.lambda, &mut x.v);
            u = w.velocities(&x);
        }
        let mu0 = x.lambda.iter().zip(&x.g).map(|(l, g)| l * g).sum::<f64>() / nf as f64;
        let ipm = Interior {
            x,
            u,
            mu0,
            c,
            lin,
            rd: vec![0.0; nm],
            rp: vec![0.0; nf],
            rhs: vec![0.0; w.kkt.size()],
            dinv: vec![0.0; nf],
            dlam_aff: vec![0.0; nf],
            dg_aff: vec![0.0; nf],
            dg: vec![0.0; nf],
            st: vec![0.0; nf],
            last_polish: f64::INFINITY,
            prev_measure: f64::INFINITY,
            exact_allowed: true,
            recenters: 0,
            last_phase: Phase::Start,
            polishes: 0,
        };
        (ipm, start_point)
    }

    /// Iterate until a status is reached (set in `info`; the best candidate is in `r`).
    fn run(
        &mut self,
        w: &mut Work,
        s: &NewtonSettings,
        cand: &mut Candidate,
        r: &mut [[f64; 3]],
        info: &mut SolveInfo,
    ) {
        let mut flat = FlatRun::new(if s.fallback { s.flat_window } else { 0 });
        while let Some(mu) = self.judge(w, s, cand, &mut flat, r, info) {
            info.iterations += 1;
            match self.step(w, s, mu, info) {
                Next::Iterate => {}
                Next::Stop => break,
            }
        }
    }

    /// Judge the current iterate: offer it as a candidate, then, in this order, the certificate
    /// of infeasibility, convergence, the active-set phase from it, a flat exact-shift phase
    /// and the budget. `None` when the solve ends here (status set), else `Some(μ)`.
    fn judge(
        &mut self,
        w: &mut Work,
        s: &NewtonSettings,
        cand: &mut Candidate,
        flat: &mut FlatRun,
        r: &mut [[f64; 3]],
        info: &mut SolveInfo,
    ) -> Option<f64> {
        let p = w.p;
        let nf = w.kkt.nf;
        let zeros = vec![[0.0; 3]; p.len()];
        // Shared residual of the interior iterate.
        let rk = w.impulses(&self.x.lambda);
        let res = residuals(p, &rk);
        let measure = res.exact.max(res.exact_max);
        w.record(self.last_phase, measure);
        // An iterate beyond the bound is no candidate, however small its residual (which is
        // relative to the impulses): measured on the hard case mass_ratio, an iterate with
        // impulses 1e9 times the warm start's passed tol 1e-10 and threw the bed apart.
        let sane = cand.offer(&rk, measure, r, info);
        // The certificate first: on a problem without solution the iterate diverges along
        // it, and the shared residual, relative to the impulses, can fall below tol while
        // the contacts still penetrate (measured on a straight strut: residual 1e-11 at
        // impulses 1e8 with u_n = -1.8e-3 between walls approaching at 2e-2).
        if let Some(cert) = infeasible::check(p, &zeros, &rk) {
            info.status = Status::Infeasible;
            info.detail = cert.describe();
            // The diverged iterate is no answer to hand to a time stepper: `r` holds the
            // best bounded candidate (or the start).
            return None;
        }
        if sane && measure <= s.tol {
            info.status = Status::Converged;
            return None;
        }
        let mu = self
            .x
            .lambda
            .iter()
            .zip(&self.x.g)
            .map(|(l, g)| l * g)
            .sum::<f64>()
            / nf as f64;
        if self.try_polish(w, s, measure, mu, cand, r, info) {
            return None;
        }
        if let Some(detail) = flat.push(self.last_phase, measure) {
            info.status = Status::Stalled;
            info.detail = detail;
            return None;
        }
        if w.factorizations >= s.max_iter {
            info.status = Status::MaxIterations;
            return None;
        }
        Some(mu)
    }

    /// Phase 2 attempt: once the interior point is accurate and has either reached a small
    /// complementarity or stopped improving (the lagged shift limits it). Returns whether the
    /// solve ends (converged, infeasible, or a failed factorisation; status set).
    #[allow(clippy::too_many_arguments)]
    fn try_polish(
        &mut self,
        w: &mut Work,
        s: &NewtonSettings,
        measure: f64,
        mu: f64,
        cand: &mut Candidate,
        r: &mut [[f64; 3]],
        info: &mut SolveInfo,
    ) -> bool {
        let slow = measure > 0.5 * self.prev_measure;
        self.prev_measure = measure;
        if !(measure <= s.polish_after
            && measure <= 0.1 * self.last_polish
            && (mu <= 1e-9 * self.mu0 || slow))
        {
            return false;
        }
        self.last_polish = measure;
        self.polishes += 1;
        let p = w.p;
        let zeros = vec![[0.0; 3]; p.len()];
        // The best candidate so far, should the polish's answer be refuted.
        let before = (cand.best, r.to_vec());
        match polish(w, s, &self.x, &self.u, cand, r, info) {
            Ok(PolishOutcome::Converged(rr)) => {
                r.copy_from_slice(&rr);
                info.status = Status::Converged;
                if let Some(cert) = infeasible::check(p, &zeros, r) {
                    info.status = Status::Infeasible;
                    info.detail = cert.describe();
                    r.copy_from_slice(&before.1);
                    info.solver_residual = before.0;
                }
                true
            }
            Ok(PolishOutcome::Failed) => false,
            Err(e) => {
                info.status = Status::NumericalFailure;
                info.detail = e.to_string();
                true
            }
        }
    }

    /// Phase 1: one predictor–corrector step. Far from the solution the shift is lagged (it
    /// enters the right-hand side only and the symmetric system is solved directly); once μ is
    /// small the shift and its derivative (the slip term S) are exact and the unsymmetric
    /// system is solved by GMRES preconditioned with the symmetric one.
    fn step(&mut self, w: &mut Work, s: &NewtonSettings, mu: f64, info: &mut SolveInfo) -> Next {
        let exact = self.exact_allowed && mu <= s.exact_from * self.mu0;
        // Slip coefficients μ_k sign(u_k) of the rows that move.
        let slipc = slip_coefficients(w.p, &self.u, exact, s.slip_tol);
        let any_slip = exact && slipc.iter().any(|c| c[0] != 0.0 || c[1] != 0.0);
        let solved = self
            .linearise(w, exact, &slipc)
            .and_then(|()| self.directions(w, &slipc, any_slip, s.gmres_iterations, mu));
        if let Err(e) = solved {
            info.status = Status::NumericalFailure;
            info.detail = e.to_string();
            return Next::Stop;
        }
        self.advance(w, exact, mu, info)
    }

    /// The residuals `r_p`, `r_d` and barrier diagonal `G/Λ` at the current iterate with the
    /// shift of its velocities, and the factorisation of the step's matrix (with the slip
    /// couplings added to `A` in an exact-shift step).
    fn linearise(
        &mut self,
        w: &mut Work,
        exact: bool,
        slipc: &[[f64; 2]],
    ) -> Result<(), kkt::LinearError> {
        let nf = w.kkt.nf;
        let x = &self.x;
        let ipm_shift = w.shifts(&self.u);
        w.constants_of(&ipm_shift, &mut self.c);
        w.kkt.slack_linear(&x.v, &x.lambda, &mut self.lin);
        for f in 0..nf {
            self.rp[f] = self.lin[f] + self.c[f] - x.g[f];
            self.dinv[f] = x.g[f] / x.lambda[f];
        }
        w.kkt.dual_residual(&x.v, &x.lambda, &mut self.rd);
        // The preconditioner: the symmetric matrix with the slip couplings added to A
        // (measured: better than the lagged matrix alone, notes/newton.md).
        if exact {
            let t = Instant::now();
            let o = w.kkt.factor_shifted(&self.dinv, None, Some(slipc));
            w.t_factor += t.elapsed().as_secs_f64();
            w.factorizations += 1;
            o
        } else {
            w.factor(&self.dinv, None)
        }
    }

    /// Mehrotra's predictor (σ = 0) and corrector: the step `(dv, dλ)` into `rhs`, the
    /// slacks' change into `dg`.
    fn directions(
        &mut self,
        w: &mut Work,
        slipc: &[[f64; 2]],
        any_slip: bool,
        gmres_iterations: usize,
        mu: f64,
    ) -> Result<(), kkt::LinearError> {
        let (nm, nf) = (w.kkt.nm, w.kkt.nf);
        let x = &self.x;
        let (rhs, rd, rp) = (&mut self.rhs, &self.rd, &self.rp);
        let (dlam_aff, dg_aff, dg, st) = (
            &mut self.dlam_aff,
            &mut self.dg_aff,
            &mut self.dg,
            &mut self.st,
        );
        // Predictor (σ = 0): r_c = λ g.
        for d in 0..nm {
            rhs[d] = -rd[d];
        }
        for f in 0..nf {
            rhs[nm + f] = rp[f] + x.g[f];
        }
        newton_solve(w, slipc, any_slip, &self.dinv, gmres_iterations, rhs)?;
        let dv_aff: Vec<f64> = rhs[..nm].to_vec();
        dlam_aff.copy_from_slice(&rhs[nm..]);
        w.kkt.slack_linear(&dv_aff, dlam_aff, dg_aff);
        st.fill(0.0);
        if any_slip {
            slip_term(w, slipc, &dv_aff, dlam_aff, st);
        }
        for f in 0..nf {
            dg_aff[f] += rp[f] + st[f];
        }
        let a_aff =
            step_to_boundary(&x.lambda, dlam_aff, 1.0).min(step_to_boundary(&x.g, dg_aff, 1.0));
        let mu_aff = x
            .lambda
            .iter()
            .zip(&x.g)
            .zip(dlam_aff.iter().zip(dg_aff.iter()))
            .map(|((l, g), (dl, dg))| (l + a_aff * dl) * (g + a_aff * dg))
            .sum::<f64>()
            / nf as f64;
        let sigma = (mu_aff / mu).clamp(0.0, 1.0).powi(3);
        let target = sigma * mu;
        // Corrector: r_c = λ g + dλ_aff dg_aff − σ μ.
        for d in 0..nm {
            rhs[d] = -rd[d];
        }
        for f in 0..nf {
            let rc = x.lambda[f] * x.g[f] + dlam_aff[f] * dg_aff[f] - target;
            rhs[nm + f] = rp[f] + rc / x.lambda[f];
        }
        newton_solve(w, slipc, any_slip, &self.dinv, gmres_iterations, rhs)?;
        let (dv, dlam) = rhs.split_at(nm);
        w.kkt.slack_linear(dv, dlam, dg);
        if any_slip {
            slip_term(w, slipc, dv, dlam, st);
        } else {
            st.fill(0.0);
        }
        for f in 0..nf {
            dg[f] += rp[f] + st[f];
        }
        Ok(())
    }

    /// Take the step of [`Interior::directions`] (99 % of the way to the boundary), or, when it
    /// is blocked, leave the exact shift, re-centre (at most [`MAX_RECENTERS`] times) or stop
    /// as stalled.
    fn advance(&mut self, w: &mut Work, exact: bool, mu: f64, info: &mut SolveInfo) -> Next {
        let (nm, nf) = (w.kkt.nm, w.kkt.nf);
        let x = &mut self.x;
        let (dv, dlam) = self.rhs.split_at(nm);
        let dg = &self.dg;
        let alpha = step_to_boundary(&x.lambda, dlam, 0.99).min(step_to_boundary(&x.g, dg, 0.99));
        if !(alpha > 1e-12) && exact {
            self.exact_allowed = false;
            return Next::Iterate;
        }
        if !(alpha > 1e-12) && self.recenters < MAX_RECENTERS {
            // A blocked lagged step: the shift moved the constants so that the Newton
            // direction leaves the interior at once. Move every pair away from the
            // boundary (to a hundredfold complementarity) and go on.
            self.recenters += 1;
            let gm = x.g.iter().sum::<f64>() / nf as f64;
            let lm = x.lambda.iter().sum::<f64>() / nf as f64;
            let t = (100.0 * mu).sqrt();
            let (dgc, dlc) = (t * (gm / lm).sqrt(), t * (lm / gm).sqrt());
            for f in 0..nf {
                x.g[f] += dgc;
                x.lambda[f] += dlc;
            }
            if w.kkt.is_body() {
                w.kkt.velocities_of(&x.lambda, &mut x.v);
            }
            self.u = w.velocities(x);
            return Next::Iterate;
        }
        if !(alpha > 1e-12) {
            info.status = Status::Stalled;
            info.detail = "interior point: no step to the boundary".into();
            return Next::Stop;
        }
        for d in 0..nm {
            x.v[d] += alpha * dv[d];
        }
        for f in 0..nf {
            x.lambda[f] += alpha * dlam[f];
            x.g[f] += alpha * dg[f];
        }
        self.u = w.velocities(x);
        self.last_phase = if exact {
            Phase::ExactShift
        } else {
            Phase::Interior
        };
        Next::Iterate
    }
}
