//! Phase 2, the active-set Newton phase (see the module docs, "Phase 2"): from an iterate, the
//! Alart–Curnier piece's equations solved by semismooth Newton steps (GMRES preconditioned with
//! the piece's LDLᵀ) with a line search on the Alart–Curnier merit, and pivots where the piece
//! is inconsistent.

use super::faces;
use super::kkt;
use super::status::Candidate;
use super::work::{Point, Work, ac_merit, velocity_change};
use super::{NewtonSettings, Phase, gmres};
use crate::SolveInfo;
use crate::problem::{N, R, T};
use crate::residual::residuals;

/// Pivots are made only in solves whose tolerance is below this. The stall they remove is at
/// 1e-10 … 1e-8 (rows rolling at 1e-7 of the packing's velocities, invisible to the
/// Alart–Curnier rule); at looser tolerances the phase stops on other wrong pieces, where
/// pivots only walk and spend the budget. Measured (`notes/newton.md`, "Pivots of the
/// active-set phase"): at tol 1e-6 a kneading period (N = 200, DLA) had 40 steps short with
/// pivots against 11 without; at 1e-8 the 100 recorded solves converge 100 against 99.
const PIVOT_TOL: f64 = 1e-7;

/// A pivot replaces the line search's step when that keeps less than this fraction.
const PIVOT_BELOW: f64 = 0.1;

/// GMRES iterations per active-set Newton step.
const POLISH_GMRES: usize = 8;

/// How an active-set phase ended.
pub(super) enum PolishOutcome {
    /// Converged: the impulses.
    Converged(Vec<[f64; 3]>),
    /// Not converged within its iterations or budget.
    Failed,
}

/// The active-set phase's iterate and what it carries from one Newton step to the next.
struct ActiveSet {
    /// The proximal diagonal `ε D` (`D = 1/ρ`).
    dinv: Vec<f64>,
    /// The iterate `(v, λ)`.
    x: Vec<f64>,
    /// Its impulses.
    rr: Vec<[f64; 3]>,
    /// Its contact velocities.
    u: Vec<[f64; 3]>,
    /// The piece's active faces.
    active: Vec<bool>,
    /// Signed slip coefficients `(μ σ_t, μ_R σ_r)` per contact.
    slip: Vec<[f64; 2]>,
    /// The active set of the current factorisation.
    factored_for: Option<Vec<bool>>,
    /// Contact velocities at `v = 0` (body form) or `q` (face form).
    q: Vec<[f64; 3]>,
    /// `M v_free` with its sign: the dual residual at zero.
    mv: Vec<f64>,
    /// The Alart–Curnier merit of the iterate.
    theta: f64,
    /// Rows forced onto an edge by a pivot (`+1`: the impulse on its upper bound, `-1`: lower;
    /// per contact, rows t and r).
    force: Vec<[i8; 2]>,
    /// Pivots made.
    pivots: usize,
}

/// The active-set phase from the iterate `x0` (see the module docs). Keeps the best impulses
/// seen in `r`/`cand`.
pub(super) fn polish(
    w: &mut Work,
    s: &NewtonSettings,
    x0: &Point,
    u0: &[[f64; 3]],
    cand: &mut Candidate,
    r: &mut [[f64; 3]],
    info: &mut SolveInfo,
) -> Result<PolishOutcome, kkt::LinearError> {
    let nm = w.kkt.nm;
    let mut ph = ActiveSet::start(w, s, x0, u0);
    let mut fails = 0;
    for _ in 0..s.polish_iterations {
        ph.classify(w);
        if ph.factored_for.as_ref() != Some(&ph.active) {
            if w.factorizations >= s.max_iter {
                return Ok(PolishOutcome::Failed);
            }
            w.factor(&ph.dinv, Some(&ph.active))?;
            ph.factored_for = Some(ph.active.clone());
        }
        let d = ph.direction(w)?;
        let rd_imp = w.impulses(&d[nm..]);
        let ud = velocity_change(&w.kkt, w.p, &ph.q, &d[..nm], &d[nm..]);
        let (best_t, best_th) = ph.line_search(w, &rd_imp, &ud);
        // A wrong piece of a hyperstatic packing: its equations are inconsistent and the step
        // runs along a self-stress (impulses ~ 1/ε, velocities hardly moving). Follow it only to
        // the first stuck row that it brings to its bound, and put that row on its edge: one
        // pivot of a primal active-set method.
        let mut step = None;
        if best_t < PIVOT_BELOW && ph.pivots < s.pivots && s.tol < PIVOT_TOL {
            let pick = first_row_at_its_edge(w, &ph.active, &ph.force, &ph.rr, &rd_imp, &ph.u);
            if let Some((tstar, a, j, sgn)) = pick {
                ph.pivots += 1;
                ph.force[a][j] = sgn;
                step = Some((tstar, Phase::Pivot));
            }
        }
        let (t, phase) = match step {
            Some(st) => st,
            None if best_t == 0.0 => {
                fails += 1;
                if fails >= 2 {
                    return Ok(PolishOutcome::Failed);
                }
                continue;
            }
            None => (best_t, Phase::ActiveSet),
        };
        ph.advance(w, t, phase, best_th, &d, &rd_imp, &ud);
        let res = residuals(w.p, &ph.rr);
        let measure = res.exact.max(res.exact_max);
        w.record(phase, measure);
        let sane = cand.offer(&ph.rr, measure, r, info);
        if sane && measure <= s.tol {
            return Ok(PolishOutcome::Converged(ph.rr));
        }
    }
    Ok(PolishOutcome::Failed)
}

impl ActiveSet {
    /// The phase's start at the iterate `x0` with velocities `u0`.
    fn start(w: &Work, s: &NewtonSettings, x0: &Point, u0: &[[f64; 3]]) -> ActiveSet {
        let (nf, nm, nc) = (w.kkt.nf, w.kkt.nm, w.p.len());
        let rr = w.impulses(&x0.lambda);
        let u = u0.to_vec();
        let q = if w.kkt.is_body() {
            let mut u = vec![[0.0; 3]; nc];
            w.kkt.contact_velocities(w.p, &vec![0.0; nm], &mut u);
            u
        } else {
            w.p.q()
        };
        let mut mv = vec![0.0; nm];
        w.kkt.dual_residual(&vec![0.0; nm], &vec![0.0; nf], &mut mv);
        let theta = ac_merit(w, &rr, &u);
        ActiveSet {
            dinv: w.rho.iter().map(|r| s.proximal / r).collect(),
            x: x0.v.iter().chain(&x0.lambda).cloned().collect(),
            rr,
            u,
            active: vec![false; nf],
            slip: vec![[0.0f64; 2]; nc],
            factored_for: None,
            q,
            mv,
            theta,
            force: vec![[0i8; 2]; nc],
            pivots: 0,
        }
    }

    /// The piece at the current point: active faces and the signed slip coefficients
    /// (μ σ_t, μ_R σ_r) of the slipping rows of closed contacts (all rows of open ones), then
    /// the rows a pivot forced onto an edge.
    fn classify(&mut self, w: &Work) {
        let nc = w.p.len();
        let (rr, u) = (&self.rr, &self.u);
        w.classify(rr, u, &mut self.active);
        for a in 0..nc {
            let law = &w.p.laws[a];
            let (lo, hi) = (w.kkt.face_ptr[a], w.kkt.face_ptr[a + 1]);
            let mut act = [false; 4];
            let (closed, sl) = faces::active_faces(
                law,
                &w.kkt.rays[a],
                w.wrow[a],
                rr[a],
                u[a],
                &mut act[..hi - lo],
            );
            let sig = |k: usize| if u[a][k] >= 0.0 { 1.0 } else { -1.0 };
            self.slip[a] = [
                if law.rows.has_t() && (!closed || sl[0]) {
                    law.mu * sig(T)
                } else {
                    0.0
                },
                if law.rows.has_r() && (!closed || sl[1]) {
                    law.mu_r * sig(R)
                } else {
                    0.0
                },
            ];
        }
        let active = &mut self.active;
        for a in 0..nc {
            let (lo, hi) = (w.kkt.face_ptr[a], w.kkt.face_ptr[a + 1]);
            if !active[lo..hi].iter().any(|&x| x) {
                continue;
            }
            let law = &w.p.laws[a];
            for (j, k, mu) in [(0, T, law.mu), (1, R, law.mu_r)] {
                let sgn = self.force[a][j];
                if sgn == 0 {
                    continue;
                }
                for f in lo..hi {
                    if w.kkt.rays[a].rays[f - lo][k] * f64::from(sgn) <= 0.0 {
                        active[f] = false;
                    }
                }
                self.slip[a][j] = -mu * f64::from(sgn);
            }
        }
    }

    /// The piece's Newton step `d = x_new − x` (GMRES on the piece's equations, preconditioned
    /// with its factorisation).
    fn direction(&self, w: &mut Work) -> Result<Vec<f64>, kkt::LinearError> {
        let (nf, nm) = (w.kkt.nf, w.kkt.nm);
        let n = w.kkt.size();
        let (x, active, slip, q, mv) = (&self.x, &self.active, &self.slip, &self.q, &self.mv);
        // The piece's Newton equations J x = b (with the proximal term anchored at the current
        // multipliers): dof rows M v − Aᵀλ = M v_free; active faces
        // −(A v + Σ μσ u_lin(v)) − εD(λ − λ_k) = c0 + Σ μσ q; inactive faces −λ = 0.
        let mut b = vec![0.0; n];
        for d in 0..nm {
            b[d] = -mv[d];
        }
        for f in 0..nf {
            if active[f] {
                let a = w.contact_of[f];
                b[nm + f] = w.c0[f] + slip[a][0] * q[a][T] + slip[a][1] * q[a][R]
                    - self.dinv[f] * x[nm + f];
            }
        }
        let body = w.kkt.is_body();
        let (kkt, p, contact_of) = (&w.kkt, w.p, &w.contact_of);
        let mut lin = vec![0.0; nf];
        let mut rd = vec![0.0; nm];
        let dinv = &self.dinv;
        let apply = |xv: &[f64], out: &mut [f64]| {
            let (v, lam) = xv.split_at(nm);
            kkt.slack_linear(v, lam, &mut lin);
            let ulin = velocity_change(kkt, p, q, v, lam);
            if body {
                kkt.dual_residual(v, lam, &mut rd);
                for d in 0..nm {
                    out[d] = rd[d] - mv[d];
                }
            }
            for f in 0..nf {
                out[nm + f] = if active[f] {
                    let a = contact_of[f];
                    -(lin[f] + slip[a][0] * ulin[a][T] + slip[a][1] * ulin[a][R]) - dinv[f] * lam[f]
                } else {
                    -lam[f]
                };
            }
        };
        let precond = |z: &mut [f64]| kkt.solve_unrefined(z);
        let mut xn = x.clone();
        let gi = gmres::gmres(apply, precond, &b, &mut xn, 1e-12, 30, POLISH_GMRES)?;
        w.solves += gi.iterations;
        Ok(xn.iter().zip(x).map(|(a, b)| a - b).collect())
    }

    /// Line search on the Alart–Curnier merit along the step (impulses `rd_imp`, velocities
    /// `ud`): the full step, then geometrically shorter ones (a piece that is wrong on a few
    /// faces of a hyperstatic packing gives a long step whose useful part is its beginning).
    /// Returns the best step length (0: none lowers the merit) and its merit.
    fn line_search(&self, w: &Work, rd_imp: &[[f64; 3]], ud: &[[f64; 3]]) -> (f64, f64) {
        let nc = w.p.len();
        let (rr, u) = (&self.rr, &self.u);
        let mut best_t = 0.0;
        let mut best_th = self.theta;
        let mut rt = rr.clone();
        let mut ut = u.clone();
        let mut tt = 1.0f64;
        for _ in 0..12 {
            for a in 0..nc {
                for k in 0..3 {
                    rt[a][k] = rr[a][k] + tt * rd_imp[a][k];
                    ut[a][k] = u[a][k] + tt * ud[a][k];
                }
            }
            let th = ac_merit(w, &rt, &ut);
            if th < best_th {
                best_th = th;
                best_t = tt;
            } else if best_t > 0.0 {
                break;
            }
            tt *= if tt > 0.2 { 0.5 } else { 0.1 };
        }
        (best_t, best_th)
    }

    /// Move `t` along the step (`d` in `(v, λ)`, `rd_imp` in impulses, `ud` in velocities);
    /// the merit is `best_th` after a line search and recomputed after a pivot.
    #[allow(clippy::too_many_arguments)]
    fn advance(
        &mut self,
        w: &Work,
        t: f64,
        phase: Phase,
        best_th: f64,
        d: &[f64],
        rd_imp: &[[f64; 3]],
        ud: &[[f64; 3]],
    ) {
        for (xi, di) in self.x.iter_mut().zip(d) {
            *xi += t * di;
        }
        for a in 0..w.p.len() {
            for k in 0..3 {
                self.rr[a][k] += t * rd_imp[a][k];
                self.u[a][k] += t * ud[a][k];
            }
        }
        self.theta = if phase == Phase::Pivot {
            ac_merit(w, &self.rr, &self.u)
        } else {
            best_th
        };
    }
}

/// The pivot's ratio test: along the impulse step `dr` from `r`, the first stuck friction row
/// of a closed contact (both edges of the row active, not forced yet) whose impulse reaches the
/// edge `r_k = ±μ_k r_n` that opposes its velocity `u_k`, within the full step. Returns the
/// step length, the contact, the row (0: t, 1: r) and the edge's sign.
fn first_row_at_its_edge(
    w: &Work,
    active: &[bool],
    force: &[[i8; 2]],
    r: &[[f64; 3]],
    dr: &[[f64; 3]],
    u: &[[f64; 3]],
) -> Option<(f64, usize, usize, i8)> {
    let mut tstar = 1.0;
    let mut pick = None;
    for a in 0..w.p.len() {
        let (lo, hi) = (w.kkt.face_ptr[a], w.kkt.face_ptr[a + 1]);
        if !active[lo..hi].iter().any(|&x| x) {
            continue;
        }
        let law = &w.p.laws[a];
        for (j, k, mu) in [(0, T, law.mu), (1, R, law.mu_r)] {
            if !(law.rows.has(k) && mu > 0.0) || force[a][j] != 0 {
                continue;
            }
            let ray = |f: usize| w.kkt.rays[a].rays[f - lo][k];
            let stuck = (lo..hi).any(|f| active[f] && ray(f) > 0.0)
                && (lo..hi).any(|f| active[f] && ray(f) < 0.0);
            if !stuck {
                continue;
            }
            for sgn in [1i8, -1] {
                let sg = f64::from(sgn);
                // The edge must oppose the row's motion.
                if !(u[a][k] * sg < 0.0) {
                    continue;
                }
                let f0 = mu * r[a][N] - sg * r[a][k];
                let f1 = mu * dr[a][N] - sg * dr[a][k];
                if f1 < 0.0 && f0 >= 0.0 && f0 < -f1 * tstar {
                    tstar = f0 / -f1;
                    pick = Some((tstar, a, j, sgn));
                }
            }
        }
    }
    pick
}
