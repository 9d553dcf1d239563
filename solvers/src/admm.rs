//! ADMM with an adaptive penalty on the impulses (issue 36, candidate 3: Tasora, Mangoni,
//! Benatti & Garziera 2021; Le Lidec & Carpentier 2024), on the exact law.
//!
//! The splitting `x = z`, `z ∈ K`, of `min ½ xᵀ W x + q̂ᵀ x` (the relaxed energy with the De
//! Saxcé shift `q̂ = q + (μ|u_t| + μ_R|u_r|) e_n` frozen) gives, in the scaled form with a
//! penalty `ρ_α` per contact (a scalar per contact, so that the `z` step is each contact's
//! Euclidean projection, [`crate::cone::project`], caps included):
//!
//! ```text
//!   x  = (W + D_ρ)⁻¹ ( D_ρ (z − w) − q̂(z) ),
//!   x̂  = α x + (1 − α) z                      (over-relaxation, α = 1.6 as in OSQP),
//!   z⁺ = Π_K( x̂ + w ),
//!   w⁺ = w + x̂ − z⁺.
//! ```
//!
//! At a fixed point `x = z` and `z = Π_K(z − û(z)/ρ)`: the natural map vanishes, so the fixed
//! point of the shift is the exact law's solution, the same construction as [`crate::apgd`].
//! `W + D_ρ` is factorised once per penalty by the sparse LDLᵀ of Newton's systems
//! ([`crate::newton::kkt`], with the contact rows as unknowns, [`Rays::coordinates`]): in the
//! Jacobian form the quasi-definite body-space matrix `[M −Hᵀ; −H −D_ρ]`, so `W` is never
//! formed. The penalty is `ρ_α = ρ · tr W_αα / rows_α`, rebalanced every
//! [`REBALANCE_EVERY`] iterations by the residual ratio (Boyd et al. 2011, §3.4.1): when the
//! primal residual `‖x − z⁺‖` and the dual one `‖D_ρ (z⁺ − z)‖` (each relative to its scale)
//! differ by more than [`REBALANCE_RATIO`], `ρ` moves by their square-root ratio and the matrix
//! is refactorised (the symbolic analysis is kept).
//!
//! The warm start is `z = Π_K(r)`, `w = −û(z)/ρ` (the scaled multiplier at the fixed point).
//! One iteration is one solve with the factor and one product `W z⁺` (the shift of the next
//! iteration and the stopping measure): [`SolveInfo::inner_iterations`] counts solves,
//! `detail` the factorisations. **Stopping criterion**: the NSGS measure on `z⁺`, confirmed by
//! [`crate::residuals`], so `Converged` means `residuals(p, r).exact_max ≤ tol`.

use std::time::Instant;

use crate::cone::{modified_velocity, project_fast};
use crate::error::SettingsError;
use crate::newton::faces::Rays;
use crate::newton::kkt::{Kkt, SymbolicCache};
use crate::residual::exact_max_with;
use crate::settings::{
    SolverSettings, has_suffix, settings_basics, suffix_number, unknown_modifier,
};
use crate::status::Status;
use crate::{Ccp, SolveError, SolveInfo, Solver};

/// Iterations between penalty updates.
pub const REBALANCE_EVERY: usize = 10;

/// Residual ratio above which the penalty moves.
pub const REBALANCE_RATIO: f64 = 5.0;

/// Bounds of the relative penalty. Below 1 the explicit De Saxcé shift (a non-symmetric
/// coupling of the size of `μ W`) is not damped by the penalty, and the iteration oscillates
/// (measured on planted sliding problems and kneading steps).
pub const RHO_MIN: f64 = 1.0;
/// Upper bound of the relative penalty.
pub const RHO_MAX: f64 = 1e4;

/// Over-relaxation α.
const OVER_RELAXATION: f64 = 1.6;

/// ADMM settings.
#[derive(Clone, Debug, PartialEq)]
pub struct AdmmSettings {
    /// Stopping tolerance on the max-norm exact-law residual (dimensionless).
    pub tol: f64,
    /// Maximum number of iterations.
    pub max_iter: usize,
    /// Start from the impulses passed in (true) or from zero (false). Modifier `cold`.
    pub warm_start: bool,
    /// The initial penalty `ρ`, relative to each contact's mean diagonal. Modifier `rX`.
    pub rho: f64,
    /// Rebalance the penalty by the residual ratio. Modifier `fixed` turns it off.
    pub adaptive: bool,
}

impl Default for AdmmSettings {
    fn default() -> Self {
        AdmmSettings {
            tol: 1e-10,
            max_iter: 5_000,
            warm_start: true,
            rho: 10.0,
            adaptive: true,
        }
    }
}

impl AdmmSettings {
    /// Check the settings: `tol` finite and > 0, `max_iter ≥ 1`, `rho` finite and > 0.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(self.tol.is_finite() && self.tol > 0.0) {
            return Err(SettingsError::OutOfRange {
                name: "tol",
                value: self.tol.to_string(),
                why: "must be finite and > 0",
            });
        }
        if self.max_iter < 1 {
            return Err(SettingsError::OutOfRange {
                name: "max_iter",
                value: self.max_iter.to_string(),
                why: "must be at least 1",
            });
        }
        if !(self.rho.is_finite() && self.rho > 0.0) {
            return Err(SettingsError::OutOfRange {
                name: "rho",
                value: self.rho.to_string(),
                why: "must be finite and > 0",
            });
        }
        Ok(())
    }
}

impl SolverSettings for AdmmSettings {
    settings_basics!(Admm);
    fn name(&self) -> &'static str {
        "admm"
    }
    fn set_max_iter(&mut self, max_iter: usize) {
        self.max_iter = max_iter;
    }
    fn apply_modifier(&mut self, m: &str) -> Result<(), String> {
        match m {
            "cold" => self.warm_start = false,
            "fixed" => self.adaptive = false,
            x if has_suffix(x, "r") => self.rho = suffix_number(x, "r", "penalty", "rNUMBER")?,
            _ => return Err(unknown_modifier(m, "admm", "cold, fixed, rNUMBER")),
        }
        Ok(())
    }
    fn modifiers(&self) -> Vec<String> {
        let d = AdmmSettings::default();
        let mut v = Vec::new();
        if !self.warm_start {
            v.push("cold".to_string());
        }
        if !self.adaptive {
            v.push("fixed".to_string());
        }
        if self.rho != d.rho {
            v.push(format!("r{}", self.rho));
        }
        v
    }
}

/// The ADMM solver. Keeps the symbolic analyses of its last patterns across solves.
#[derive(Clone, Debug, Default)]
pub struct Admm {
    /// Settings.
    pub settings: AdmmSettings,
    cache: SymbolicCache,
}

impl Admm {
    /// A solver with these settings.
    pub fn new(settings: AdmmSettings) -> Self {
        Admm {
            settings,
            cache: SymbolicCache::default(),
        }
    }
}

impl Solver for Admm {
    fn name(&self) -> String {
        "admm".into()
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
        let rays: Vec<Rays> = p.laws.iter().map(Rays::coordinates).collect();
        // Row of each unknown (face) of each contact.
        let rows: Vec<Vec<usize>> = p
            .laws
            .iter()
            .map(|l| (0..3).filter(|&k| l.rows.has(k)).collect())
            .collect();
        let mut kkt = match Kkt::with_rays(p, rays, &mut self.cache) {
            Ok(k) => k,
            Err(e) => {
                info.status = Status::NumericalFailure;
                info.detail = format!("admm: {e}");
                info.time_s = start.elapsed().as_secs_f64();
                return Ok(info);
            }
        };
        let q = p.q();
        // Per-contact scale of the penalty: the mean diagonal of W_αα.
        let scale = p.diagonal_scales();
        let mut rho = s.rho;
        let mut dinv = vec![0.0; kkt.nf];
        let face_ptr = kkt.face_ptr.clone();
        let fill = |rho: f64, dinv: &mut [f64]| {
            for a in 0..nc {
                for f in face_ptr[a]..face_ptr[a + 1] {
                    dinv[f] = rho * scale[a];
                }
            }
        };
        fill(rho, &mut dinv);
        let mut factorisations = 0usize;
        let mut failure: Option<String> = None;
        if let Err(e) = kkt.factor(&dinv, None) {
            failure = Some(format!("factorisation: {e}"));
        }
        factorisations += 1;

        let mut z: Vec<[f64; 3]> = (0..nc).map(|a| project_fast(&p.laws[a], r[a])).collect();
        let (mut u, mut wz) = (vec![[0.0; 3]; nc], vec![[0.0; 3]; nc]);
        let mut v = Vec::new();
        p.product(&z, &mut v, &mut wz);
        for a in 0..nc {
            for k in 0..3 {
                u[a][k] = wz[a][k] + q[a][k];
            }
        }
        let mut w: Vec<[f64; 3]> = (0..nc)
            .map(|a| {
                let uh = modified_velocity(&p.laws[a], u[a]);
                let c = 1.0 / (rho * scale[a]);
                [-uh[0] * c, -uh[1] * c, -uh[2] * c]
            })
            .collect();
        let mut best_measure = exact_max_with(p, &z, &u, &q);
        let mut best = z.clone();
        let mut converged =
            best_measure <= s.tol && crate::residual::residuals(p, &z).exact_max <= s.tol;
        let mut x = vec![[0.0; 3]; nc];
        let mut rhs = vec![0.0; kkt.size()];
        let (mut prim, mut dual) = (0.0f64, 0.0f64);
        while failure.is_none() && !converged && info.iterations < s.max_iter {
            // x = (W + D_ρ)⁻¹ (D_ρ (z − w) − q̂(z)), through [M −Hᵀ; −H −D_ρ] [v; x] = [0; −b].
            rhs.fill(0.0);
            for a in 0..nc {
                let uh = modified_velocity(&p.laws[a], u[a]);
                let ra = rho * scale[a];
                for (i, &k) in rows[a].iter().enumerate() {
                    // q̂ = û − W z: the shift taken at z, the linear part left to the solve.
                    let qh = uh[k] - wz[a][k];
                    rhs[kkt.nm + kkt.face_ptr[a] + i] = -(ra * (z[a][k] - w[a][k]) - qh);
                }
            }
            if let Err(e) = kkt.solve(&mut rhs) {
                failure = Some(format!("solve: {e}"));
                break;
            }
            info.inner_iterations += 1;
            for a in 0..nc {
                x[a] = [0.0; 3];
                for (i, &k) in rows[a].iter().enumerate() {
                    x[a][k] = rhs[kkt.nm + kkt.face_ptr[a] + i];
                }
            }
            // z⁺ = Π_K(x̂ + w), w⁺ = w + x̂ − z⁺.
            let (mut dprim, mut ddual, mut sx, mut sz, mut sw) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for a in 0..nc {
                let ra = rho * scale[a];
                let mut xh = [0.0; 3];
                for k in 0..3 {
                    xh[k] = OVER_RELAXATION * x[a][k] + (1.0 - OVER_RELAXATION) * z[a][k];
                }
                let zn = project_fast(
                    &p.laws[a],
                    [xh[0] + w[a][0], xh[1] + w[a][1], xh[2] + w[a][2]],
                );
                for k in 0..3 {
                    w[a][k] += xh[k] - zn[k];
                    dprim += (x[a][k] - zn[k]).powi(2);
                    ddual += (ra * (zn[k] - z[a][k])).powi(2);
                    sx += x[a][k] * x[a][k];
                    sz += zn[k] * zn[k];
                    sw += (ra * w[a][k]).powi(2);
                }
                z[a] = zn;
            }
            prim = dprim.sqrt() / sx.max(sz).sqrt().max(f64::MIN_POSITIVE);
            dual = ddual.sqrt() / sw.sqrt().max(f64::MIN_POSITIVE);
            info.iterations += 1;
            p.product(&z, &mut v, &mut wz);
            for a in 0..nc {
                for k in 0..3 {
                    u[a][k] = wz[a][k] + q[a][k];
                }
            }
            if !z.iter().flatten().all(|x| x.is_finite()) {
                failure = Some(format!(
                    "non-finite iterate in iteration {}",
                    info.iterations
                ));
                break;
            }
            let m = exact_max_with(p, &z, &u, &q);
            if m < best_measure {
                best_measure = m;
                best.clone_from(&z);
            }
            if m <= s.tol {
                let verified = crate::residual::residuals(p, &z).exact_max;
                if verified <= s.tol {
                    best.clone_from(&z);
                    best_measure = verified;
                    converged = true;
                    break;
                }
            }
            if s.adaptive && info.iterations.is_multiple_of(REBALANCE_EVERY) {
                let ratio = prim / dual.max(f64::MIN_POSITIVE);
                if !(1.0 / REBALANCE_RATIO..=REBALANCE_RATIO).contains(&ratio)
                    && (rho * ratio.sqrt()).clamp(RHO_MIN, RHO_MAX) != rho
                {
                    let new = (rho * ratio.sqrt()).clamp(RHO_MIN, RHO_MAX);
                    let factor = new / rho;
                    rho = new;
                    // The scaled multiplier is y / ρ.
                    for wa in w.iter_mut() {
                        for x in wa.iter_mut() {
                            *x /= factor;
                        }
                    }
                    fill(rho, &mut dinv);
                    if let Err(e) = kkt.factor(&dinv, None) {
                        failure = Some(format!("factorisation: {e}"));
                        break;
                    }
                    factorisations += 1;
                }
            }
        }
        r.copy_from_slice(&best);
        info.solver_residual = best_measure;
        info.status = if converged {
            Status::Converged
        } else if let Some(why) = failure {
            info.detail = why;
            Status::NumericalFailure
        } else {
            Status::MaxIterations
        };
        info.detail = format!(
            "{}{}admm: {factorisations} factorisations, final rho {rho:.3e}, residuals primal {prim:.2e} dual {dual:.2e}",
            info.detail,
            if info.detail.is_empty() { "" } else { "; " },
        );
        info.time_s = start.elapsed().as_secs_f64();
        Ok(info)
    }
}
