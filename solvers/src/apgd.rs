//! Accelerated projected gradient with restart (APGD): the first-order baseline of large
//! granular codes (Chrono's APGD; Mazhar, Heyn, Negrut & Tasora, ACM TOG 34, 2015), here on the
//! exact Coulomb law (issue 36, candidate 3).
//!
//! The CCP `K ∋ r̃ ⊥ û ∈ K*` with `u = W r̃ + q` is the fixed point
//!
//! ```text
//!   r̃ = Π_K( r̃ − t D û(r̃) ),     D = diag(d_α I₃),  d_α = 1 / tr W_αα,  t > 0,
//! ```
//!
//! for any `t`: `D` is a scalar per contact, so the projection in the `D⁻¹` metric is each
//! contact's Euclidean projection ([`crate::cone::project`]), and `x = Π_K(x − c û)` for one
//! `c > 0` means `−û ∈ N_K(x)`, i.e. the natural map vanishes. With the modifier `rows`,
//! `D = diag(1 / W_kk)` per row; the projection in the `D⁻¹` metric is then the Euclidean one
//! in `z = D^(-1/2) x` onto `D^(-1/2) K`, the contact's cone with `μ' = μ √(d_n / d_t)`,
//! `μ_R' = μ_R √(d_n / d_r)` and the normal cap divided by `√d_n`, so that `x = Π^D_K(x − c D û)`
//! still means `−û ∈ N_K(x)`. With the De Saxcé shift frozen,
//! `û` is the gradient of the energy `½ r̃ᵀ W r̃ + (q + s e_n)ᵀ r̃`, and the iteration is
//! Nesterov's accelerated projected gradient (FISTA):
//!
//! ```text
//!   x⁺ = Π_K( y − t D û(y) ),
//!   accept t if (x⁺ − y)ᵀ W (x⁺ − y) ≤ (1/t) ‖x⁺ − y‖²_{D⁻¹}   (else t ← t/2, retry),
//!   θ⁺ = (−θ² + θ √(θ² + 4)) / 2,   β = θ (1 − θ) / (θ² + θ⁺),
//!   y ← x⁺ + β (x⁺ − x),   restart (β = 0, θ⁺ = 1) when û(y)ᵀ (x⁺ − x) > 0,
//!   t ← t / 0.9 after every accepted step (Chrono's step growth),
//! ```
//!
//! where `û(y) = u(y) + (μ|u_t(y)| + μ_R|u_r(y)|) e_n` takes the shift at the extrapolated point,
//! so the shift is a fixed point of the iteration too (as in Clarabel's exact law, but updated
//! every step rather than between whole solves). For the associated law this is a convergent
//! method; for the exact law there is no proof, and the status says what happened. The
//! restart is O'Donoghue & Candès's gradient test, the one Chrono uses.
//!
//! `W` is applied matrix-free (`v = M⁻¹ Hᵀ x`, `u = H v`) or block row by block row. One
//! accepted step costs one product (`W y` follows from `W x⁺` and `W x` by linearity), a
//! rejected step size one more: [`SolveInfo::inner_iterations`] counts products, the unit to
//! compare with NSGS's sweeps (a sweep and a product both touch every Jacobian row once).
//!
//! **Two-level variant** (modifier `cK`, issue 36): APGD's iterations grow with the box side
//! on whole trajectories because a gradient step moves a load one contact layer, as a
//! Gauss–Seidel sweep does. Every `K` accepted steps the iterate gets the truncated coarse
//! correction of NSGS ([`crate::nsgs`]'s `coarse` module): on the smooth subspace of the
//! iterate's cases (read off the projected iterate itself, which lies exactly on a cone face
//! or edge when it slides), one sparse LDLᵀ solve of the linearised closed-contact equations,
//! projected onto the cones and line-searched on the relaxed energy with the shift frozen, so
//! it never raises that energy. A taken correction keeps the momentum: the extrapolated point
//! `y` is shifted by the same correction (modifier `cr` restarts it instead, `y = x`, `θ = 1`,
//! which measured worse: it stalls near 2e-6, `notes/fast-solver.md`). Proximal
//! weight `pX` as NSGS's. Jacobian form only (a Delassus problem runs plain APGD).
//!
//! **Stopping criterion**: the NSGS measure, `max_α |e_α| / max_α max(|r̃_α|, |u_α|, |q_α|)` on
//! the exact-law natural map of `x⁺`, whose velocities the step has just computed; when it
//! passes, [`crate::residuals`] confirms it on the returned impulses, so `Converged` means
//! `residuals(p, r).exact_max ≤ tol`. Otherwise the iterate with the smallest measure is
//! returned (the iteration is not monotone).

use std::time::Instant;

use crate::cone::{modified_velocity, project_fast};
use crate::error::SettingsError;
use crate::residual::exact_max_with;
use crate::settings::{
    SolverSettings, has_suffix, settings_basics, suffix_number, unknown_modifier,
};
use crate::status::Status;
use crate::{Ccp, SolveError, SolveInfo, Solver};

/// Factor of the step size after every accepted step (Chrono's APGD: 0.9 on `L = 1/t`).
const STEP_GROWTH: f64 = 1.0 / 0.9;

/// Largest number of step halvings within one step before the solve gives up as a numerical
/// failure (a step size 2⁻⁶⁰ below the last one means the products are not finite or `W` is
/// not positive semidefinite).
const MAX_HALVINGS: usize = 60;

/// APGD settings.
#[derive(Clone, Debug, PartialEq)]
pub struct ApgdSettings {
    /// Stopping tolerance on the max-norm exact-law residual (dimensionless).
    pub tol: f64,
    /// Maximum number of accepted steps.
    pub max_iter: usize,
    /// Start from the impulses passed in (true) or from zero (false). Modifier `cold`.
    pub warm_start: bool,
    /// O'Donoghue–Candès gradient restart of the momentum. Modifier `norestart` turns it off.
    pub restart: bool,
    /// Per-contact diagonal scaling `d_α = 1 / tr W_αα` (false: `d_α = 1`). Modifier `nodiag`.
    pub diagonal: bool,
    /// Per-row diagonal scaling `d_k = 1 / W_kk` instead, with the projection in that metric
    /// (Euclidean onto the cone scaled by `√d`). Modifier `rows`.
    pub rows: bool,
    /// Truncated coarse correction every this many accepted steps (0 = off; Jacobian form
    /// only). Modifier `cK`.
    pub coarse: usize,
    /// Proximal weight of the coarse correction, relative to each unknown's diagonal of
    /// `J M⁻¹ Jᵀ` (as [`crate::nsgs::NsgsSettings::coarse_prox`]). Modifier `pX`.
    pub coarse_prox: f64,
    /// Restart the momentum after a taken correction (modifier `cr`), instead of shifting
    /// the extrapolated point by the correction.
    pub coarse_restart: bool,
}

impl Default for ApgdSettings {
    fn default() -> Self {
        ApgdSettings {
            tol: 1e-10,
            max_iter: 10_000,
            warm_start: true,
            restart: true,
            diagonal: true,
            rows: false,
            coarse: 0,
            coarse_prox: crate::nsgs::COARSE_PROX,
            coarse_restart: false,
        }
    }
}

impl ApgdSettings {
    /// Check the settings: `tol` finite and > 0, `max_iter ≥ 1`.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(self.tol.is_finite() && self.tol > 0.0) {
            return Err(SettingsError::OutOfRange {
                name: "tol",
                value: self.tol.to_string(),
                why: "must be finite and > 0",
            });
        }
        if !(self.coarse_prox.is_finite() && self.coarse_prox >= 0.0) {
            return Err(SettingsError::OutOfRange {
                name: "coarse_prox",
                value: self.coarse_prox.to_string(),
                why: "must be finite and >= 0",
            });
        }
        if self.max_iter < 1 {
            return Err(SettingsError::OutOfRange {
                name: "max_iter",
                value: self.max_iter.to_string(),
                why: "must be at least 1",
            });
        }
        Ok(())
    }
}

impl SolverSettings for ApgdSettings {
    settings_basics!(Apgd);
    fn name(&self) -> &'static str {
        "apgd"
    }
    fn set_max_iter(&mut self, max_iter: usize) {
        self.max_iter = max_iter;
    }
    fn apply_modifier(&mut self, m: &str) -> Result<(), String> {
        match m {
            "cold" => self.warm_start = false,
            "norestart" => self.restart = false,
            "nodiag" => self.diagonal = false,
            "cr" => self.coarse_restart = true,
            "rows" => self.rows = true,
            c if has_suffix(c, "c") => {
                self.coarse = suffix_number(c, "c", "coarse period", "cSTEPS")?
            }
            x if has_suffix(x, "p") => {
                self.coarse_prox = suffix_number(x, "p", "proximal weight", "pNUMBER")?
            }
            _ => {
                return Err(unknown_modifier(
                    m,
                    "apgd",
                    "cold, norestart, nodiag, rows, cSTEPS, pNUMBER, cr",
                ));
            }
        }
        Ok(())
    }
    fn modifiers(&self) -> Vec<String> {
        let mut v = Vec::new();
        if !self.warm_start {
            v.push("cold".to_string());
        }
        if !self.restart {
            v.push("norestart".to_string());
        }
        if !self.diagonal {
            v.push("nodiag".to_string());
        }
        let d = ApgdSettings::default();
        if self.coarse != d.coarse {
            v.push(format!("c{}", self.coarse));
        }
        if self.coarse_prox != d.coarse_prox {
            v.push(format!("p{}", self.coarse_prox));
        }
        if self.coarse_restart {
            v.push("cr".to_string());
        }
        if self.rows {
            v.push("rows".to_string());
        }
        v
    }
}

/// The APGD solver. Keeps its buffers across solves.
#[derive(Clone, Debug, Default)]
pub struct Apgd {
    /// Settings.
    pub settings: ApgdSettings,
    ws: Workspace,
    /// The coarse correction's Jacobian workspace and system (modifier `cK`).
    jac: crate::nsgs::sweep::Workspace,
    coarse: crate::nsgs::coarse::Coarse,
}

impl Apgd {
    /// A solver with these settings.
    pub fn new(settings: ApgdSettings) -> Self {
        Apgd {
            settings,
            ..Apgd::default()
        }
    }
}

/// Buffers of one solve: iterates and their products with `W`.
#[derive(Clone, Debug, Default)]
struct Workspace {
    /// Current iterate `x` and `W x`.
    x: Vec<[f64; 3]>,
    wx: Vec<[f64; 3]>,
    /// Extrapolated point `y` and `W y`.
    y: Vec<[f64; 3]>,
    wy: Vec<[f64; 3]>,
    /// Candidate `x⁺` and `W x⁺`.
    xn: Vec<[f64; 3]>,
    wxn: Vec<[f64; 3]>,
    /// `û(y)`, the step's direction.
    g: Vec<[f64; 3]>,
    /// Velocities `u = W x⁺ + q` of the candidate.
    u: Vec<[f64; 3]>,
    /// `q` and the scaling `d_α` of each row (all three equal but with `rows`).
    q: Vec<[f64; 3]>,
    d: Vec<[f64; 3]>,
    /// With `rows`: `√d` of each row and each contact's law in the coordinates `x / √d`.
    sqrt_d: Vec<[f64; 3]>,
    scaled: Vec<crate::problem::ContactLaw>,
    /// Body velocities of the matrix-free product.
    v: Vec<f64>,
    /// The iterate with the smallest measure so far.
    best: Vec<[f64; 3]>,
}

/// Which iterate of the [`Workspace`] a test is about.
#[derive(Clone, Copy)]
enum Iterate {
    /// `x` and `W x`.
    Current,
    /// The candidate `x⁺` and `W x⁺`.
    Candidate,
}

impl Workspace {
    /// Set `u = W x + q` of the iterate and take its measure; keep it in `best` if it is the
    /// smallest so far. `true` if it passes `tol` and the shared residual confirms it (it is
    /// then `best`, with the confirmed value in `best_measure`).
    fn assess(&mut self, p: &Ccp, which: Iterate, tol: f64, best_measure: &mut f64) -> bool {
        let Workspace {
            x,
            wx,
            xn,
            wxn,
            u,
            q,
            best,
            ..
        } = self;
        let (x, wx) = match which {
            Iterate::Current => (&*x, &*wx),
            Iterate::Candidate => (&*xn, &*wxn),
        };
        for ((ua, wa), qa) in u.iter_mut().zip(wx).zip(q.iter()) {
            for k in 0..3 {
                ua[k] = wa[k] + qa[k];
            }
        }
        let m = exact_max_with(p, x, u, q);
        if m < *best_measure {
            *best_measure = m;
            best.clone_from(x);
        }
        if m <= tol {
            let verified = crate::residual::residuals(p, x).exact_max;
            if verified <= tol {
                best.clone_from(x);
                *best_measure = verified;
                return true;
            }
        }
        false
    }
}

impl Solver for Apgd {
    fn name(&self) -> String {
        "apgd".into()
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
        let s = self.settings.clone();
        if let Some(done) = p.begin_solve(r, s.warm_start, start)? {
            return Ok(done);
        }
        let nc = p.len();
        let mut info = SolveInfo::new(Status::MaxIterations);
        let (w, jw, coarse) = (&mut self.ws, &mut self.jac, &mut self.coarse);
        let jac_op = match &p.op {
            crate::problem::Operator::Jacobian(j) if s.coarse > 0 => Some(j),
            _ => None,
        };
        let (mut corrections, mut corrections_taken) = (0usize, 0usize);
        for buf in [
            &mut w.x, &mut w.wx, &mut w.y, &mut w.wy, &mut w.xn, &mut w.wxn, &mut w.g, &mut w.u,
        ] {
            buf.clear();
            buf.resize(nc, [0.0; 3]);
        }
        // q = W·0 + q: the velocities at zero impulse.
        w.q = p.q();
        // Per-contact scaling: 1 / tr W_αα (the mean of the others where the block is zero),
        // or with `rows` 1 / W_kk per row.
        w.d.clear();
        w.sqrt_d.clear();
        w.scaled.clear();
        let scales = p.diagonal_scales();
        for (a, (l, &m)) in p.laws.iter().zip(&scales).enumerate() {
            if s.rows {
                let b = p.diagonal_block(a);
                let mask = l.rows.mask();
                let mut d = [1.0; 3];
                for k in 0..3 {
                    if mask[k] != 0.0 {
                        d[k] = 1.0 / if b[k][k] > 1e-12 * m { b[k][k] } else { m };
                    }
                }
                let sq = [d[0].sqrt(), d[1].sqrt(), d[2].sqrt()];
                // K' = D^(-1/2) K: |z_t| <= mu sqrt(d_n / d_t) z_n, and so on.
                let mut law = *l;
                law.mu *= sq[0] / sq[1];
                law.mu_r *= sq[0] / sq[2];
                law.cap /= sq[0];
                w.d.push(d);
                w.sqrt_d.push(sq);
                w.scaled.push(law);
            } else {
                let d = if s.diagonal {
                    1.0 / (m * l.rows.count() as f64)
                } else {
                    1.0
                };
                w.d.push([d; 3]);
            }
        }

        // Start: x = y = projection of the warm start onto the cones.
        for (a, x) in w.x.iter_mut().enumerate() {
            *x = project_fast(&p.laws[a], r[a]);
        }
        p.product(&w.x, &mut w.v, &mut w.wx);
        info.inner_iterations = 1;
        if let Some(j) = jac_op {
            jw.setup_jacobian(&p.laws, j, &w.x);
            coarse.begin();
        }
        w.y.clone_from(&w.x);
        w.wy.clone_from(&w.wx);
        for a in 0..nc {
            for k in 0..3 {
                w.u[a][k] = w.wx[a][k] + w.q[a][k];
            }
        }
        let mut best_measure = exact_max_with(p, &w.x, &w.u, &w.q);
        w.best.clone_from(&w.x);
        info.solver_residual = best_measure;
        // Step size in the D⁻¹ metric: tr-scaling makes each diagonal block's norm ≤ 1, so
        // t = 1 is the diagonal's step; the line search finds the coupling's.
        let (mut t, mut theta) = (1.0f64, 1.0f64);
        let mut restarts = 0usize;
        let mut failure: Option<String> = None;
        let mut converged =
            best_measure <= s.tol && crate::residual::residuals(p, &w.x).exact_max <= s.tol;
        while !converged && info.iterations < s.max_iter {
            // û(y), the direction.
            for a in 0..nc {
                let u = [
                    w.wy[a][0] + w.q[a][0],
                    w.wy[a][1] + w.q[a][1],
                    w.wy[a][2] + w.q[a][2],
                ];
                w.g[a] = modified_velocity(&p.laws[a], u);
            }
            let mut halvings = 0;
            loop {
                for a in 0..nc {
                    let (d, y, g) = (w.d[a], w.y[a], w.g[a]);
                    let z = [
                        y[0] - t * d[0] * g[0],
                        y[1] - t * d[1] * g[1],
                        y[2] - t * d[2] * g[2],
                    ];
                    w.xn[a] = if s.rows {
                        // The projection in the metric D⁻¹: Euclidean in z / √d onto K'.
                        let sq = w.sqrt_d[a];
                        let x =
                            project_fast(&w.scaled[a], [z[0] / sq[0], z[1] / sq[1], z[2] / sq[2]]);
                        [x[0] * sq[0], x[1] * sq[1], x[2] * sq[2]]
                    } else {
                        project_fast(&p.laws[a], z)
                    };
                }
                p.product(&w.xn, &mut w.v, &mut w.wxn);
                info.inner_iterations += 1;
                // (x⁺ − y)ᵀ W (x⁺ − y) ≤ (1/t) ‖x⁺ − y‖²_{D⁻¹}.
                let (mut curv, mut metric) = (0.0, 0.0);
                for a in 0..nc {
                    for k in 0..3 {
                        let dk = w.xn[a][k] - w.y[a][k];
                        curv += dk * (w.wxn[a][k] - w.wy[a][k]);
                        metric += dk * dk / w.d[a][k];
                    }
                }
                if !(curv.is_finite() && metric.is_finite()) {
                    failure = Some(format!("non-finite step in step {}", info.iterations + 1));
                    break;
                }
                // Round-off slack: at convergence both sides are at the level of ε‖·‖².
                if curv * t <= metric * (1.0 + 1e-12) + f64::MIN_POSITIVE {
                    break;
                }
                halvings += 1;
                if halvings > MAX_HALVINGS {
                    failure = Some(format!(
                        "step size underflow in step {} (W not positive semidefinite?)",
                        info.iterations + 1
                    ));
                    break;
                }
                t *= 0.5;
            }
            if failure.is_some() {
                break;
            }
            info.iterations += 1;
            if w.assess(p, Iterate::Candidate, s.tol, &mut best_measure) {
                converged = true;
                break;
            }
            // Momentum, with the gradient restart.
            let theta_n = 0.5 * (-theta * theta + theta * (theta * theta + 4.0).sqrt());
            let mut beta = theta * (1.0 - theta) / (theta * theta + theta_n);
            let mut theta_next = theta_n;
            if s.restart {
                let mut ascent = 0.0;
                for a in 0..nc {
                    for k in 0..3 {
                        ascent += w.g[a][k] * (w.xn[a][k] - w.x[a][k]);
                    }
                }
                if ascent > 0.0 {
                    beta = 0.0;
                    theta_next = 1.0;
                    restarts += 1;
                }
            }
            for a in 0..nc {
                for k in 0..3 {
                    w.y[a][k] = w.xn[a][k] + beta * (w.xn[a][k] - w.x[a][k]);
                    w.wy[a][k] = w.wxn[a][k] + beta * (w.wxn[a][k] - w.wx[a][k]);
                }
            }
            std::mem::swap(&mut w.x, &mut w.xn);
            std::mem::swap(&mut w.wx, &mut w.wxn);
            theta = theta_next;
            t *= STEP_GROWTH;
            if let Some(j) = jac_op
                && info.iterations.is_multiple_of(s.coarse)
            {
                // The cases are those of the projected iterate; the velocities its own.
                jw.init_hints(&w.x);
                jw.resync_jacobian(j, &w.x);
                w.xn.clone_from(&w.x);
                w.wxn.clone_from(&w.wx);
                let out = coarse.correct(jw, j, &p.laws, &mut w.x, s.coarse_prox, 0);
                corrections += 1;
                if out.step > 0.0 {
                    corrections_taken += 1;
                    p.product(&w.x, &mut w.v, &mut w.wx);
                    info.inner_iterations += 1;
                    if s.coarse_restart {
                        w.y.clone_from(&w.x);
                        w.wy.clone_from(&w.wx);
                        theta = 1.0;
                    } else {
                        // Keep the momentum: shift the extrapolated point by the correction.
                        for a in 0..nc {
                            for k in 0..3 {
                                w.y[a][k] += w.x[a][k] - w.xn[a][k];
                                w.wy[a][k] += w.wx[a][k] - w.wxn[a][k];
                            }
                        }
                    }
                    if w.assess(p, Iterate::Current, s.tol, &mut best_measure) {
                        converged = true;
                        break;
                    }
                }
            }
        }
        r.copy_from_slice(&w.best);
        info.solver_residual = best_measure;
        info.status = if converged {
            Status::Converged
        } else if let Some(why) = failure {
            info.detail = why;
            Status::NumericalFailure
        } else {
            Status::MaxIterations
        };
        if !r.iter().flatten().all(|x| x.is_finite()) {
            r.fill([0.0; 3]);
            info.status = Status::NumericalFailure;
            info.detail = "non-finite impulses".into();
        }
        info.detail = format!(
            "{}{}apgd: {} products, {restarts} restarts, last step {t:.3e}",
            info.detail,
            if info.detail.is_empty() { "" } else { "; " },
            info.inner_iterations
        );
        if corrections > 0 {
            info.detail = format!(
                "{}; coarse: {corrections_taken} of {corrections} corrections taken, {} factorisations",
                info.detail, coarse.factorisations
            );
        }
        info.time_s = start.elapsed().as_secs_f64();
        Ok(info)
    }
}
