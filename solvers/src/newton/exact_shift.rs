//! The exact-shift steps of the interior point (see the module docs, "Phase 1"): once μ is
//! small, the De Saxcé shift and its derivative, the slip term `S` (coefficients `μ_k sign(u_k)`
//! of the rows that move), enter the Newton system exactly. The system is then unsymmetric and
//! solved by GMRES, preconditioned with the symmetric matrix with the slip couplings added to
//! `A` (factorised by [`super::kkt::Kkt::factor_shifted`]).

use super::gmres;
use super::kkt;
use super::work::{Work, velocity_change};
use crate::problem::{Ccp, R, T};

/// Relative residual at which GMRES stops before its iteration cap.
const GMRES_TOL: f64 = 1e-10;

/// Slip coefficients `μ_k sign(u_k)` (rows t and r) of every contact at velocities `u`: the
/// rows that move faster than `slip_tol` times the largest velocity; all zero unless `exact`.
pub(super) fn slip_coefficients(
    p: &Ccp,
    u: &[[f64; 3]],
    exact: bool,
    slip_tol: f64,
) -> Vec<[f64; 2]> {
    let nc = p.len();
    let vscale = u
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    (0..nc)
        .map(|a| {
            if !exact {
                return [0.0; 2];
            }
            let law = &p.laws[a];
            let co = |has: bool, m: f64, x: f64| {
                if has && x.abs() > slip_tol * vscale {
                    m * x.signum()
                } else {
                    0.0
                }
            };
            [
                co(law.rows.has_t(), law.mu, u[a][T]),
                co(law.rows.has_r(), law.mu_r, u[a][R]),
            ]
        })
        .collect()
}

/// The slip term's product (per face) into `out`: `S dv` in the body form, `S W R dλ` in the
/// face form (the contact velocities' change from that of the multipliers).
pub(super) fn slip_term(w: &Work, slipc: &[[f64; 2]], dv: &[f64], dlam: &[f64], out: &mut [f64]) {
    let ud = velocity_change(&w.kkt, w.p, &w.q, dv, dlam);
    for f in 0..w.kkt.nf {
        let a = w.contact_of[f];
        out[f] = slipc[a][0] * ud[a][T] + slipc[a][1] * ud[a][R];
    }
}

/// Solve the Newton system of an interior-point step in place (`rhs` in, `(dv, dλ)` out): by
/// the factorisation alone without slip term (`any_slip` false), else by GMRES on the exact
/// system `K x − S v` (`dinv` = `G/Λ`, at most `gmres_iterations` iterations) preconditioned
/// with the factorisation.
pub(super) fn newton_solve(
    w: &mut Work,
    slipc: &[[f64; 2]],
    any_slip: bool,
    dinv: &[f64],
    gmres_iterations: usize,
    rhs: &mut [f64],
) -> Result<(), kkt::LinearError> {
    if !any_slip {
        return w.solve(rhs);
    }
    let (nm, nf) = (w.kkt.nm, w.kkt.nf);
    let b = rhs.to_vec();
    let mut x0 = b.clone();
    w.kkt.solve(&mut x0)?;
    let mut lin2 = vec![0.0; nf];
    let mut st = vec![0.0; nf];
    let mut rdd = vec![0.0; nm];
    let mut mv0 = vec![0.0; nm];
    w.kkt
        .dual_residual(&vec![0.0; nm], &vec![0.0; nf], &mut mv0);
    let kk = &w.kkt;
    let apply = |xv: &[f64], out: &mut [f64]| {
        let (v, l) = xv.split_at(nm);
        // K x: [M v − Aᵀλ; −A v − D⁻¹λ] plus the slip term −S v.
        kk.dual_residual(v, l, &mut rdd);
        for d in 0..nm {
            out[d] = rdd[d] - mv0[d];
        }
        kk.slack_linear(v, l, &mut lin2);
        slip_term(w, slipc, v, l, &mut st);
        for f in 0..nf {
            out[nm + f] = -lin2[f] - dinv[f] * l[f] - st[f];
        }
    };
    let precond = |z: &mut [f64]| kk.solve_unrefined(z);
    gmres::gmres(apply, precond, &b, &mut x0, GMRES_TOL, 30, gmres_iterations)?;
    rhs.copy_from_slice(&x0);
    Ok(())
}
