//! Right-preconditioned restarted GMRES (Saad and Schultz 1986) for the unsymmetric Newton
//! systems of the active-set phase.
//!
//! The exact Newton matrix of a piece is the symmetric quasi-definite matrix `K` of
//! [`super::kkt`] minus its proximal term plus the derivative of the De Saxcé shift of the
//! slipping contacts (one row per slipping contact: a low-rank, unsymmetric correction).
//! `K`'s LDLᵀ factorisation is the preconditioner, so GMRES needs about as many iterations as
//! the correction has significant directions, each one a triangular solve and a product.
//! Modified Gram–Schmidt, Givens rotations, restart after `restart` vectors.

/// Outcome of a GMRES solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GmresInfo {
    /// Krylov iterations (products with the operator).
    pub iterations: usize,
    /// Final residual norm ‖b − J x‖ relative to ‖b − J x₀‖.
    pub relative_residual: f64,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solve `J x = b` from `x` (updated in place): `apply(v, out)` computes `out = J v`,
/// `precond(v)` replaces `v` by `M⁻¹ v`. Stops when the residual has fallen by `rtol`, after
/// `max_iter` products, or when the preconditioner fails (`Err`).
pub fn gmres<E>(
    mut apply: impl FnMut(&[f64], &mut [f64]),
    mut precond: impl FnMut(&mut [f64]) -> Result<(), E>,
    b: &[f64],
    x: &mut [f64],
    rtol: f64,
    restart: usize,
    max_iter: usize,
) -> Result<GmresInfo, E> {
    let n = b.len();
    let mut r = vec![0.0; n];
    let mut w = vec![0.0; n];
    let mut z = vec![0.0; n];
    let mut total = 0;
    let mut r0norm = None;
    loop {
        apply(x, &mut w);
        for i in 0..n {
            r[i] = b[i] - w[i];
        }
        let beta = dot(&r, &r).sqrt();
        let r0 = *r0norm.get_or_insert(beta);
        if !(beta > rtol * r0) || total >= max_iter || !beta.is_finite() {
            return Ok(GmresInfo {
                iterations: total,
                relative_residual: if r0 > 0.0 { beta / r0 } else { 0.0 },
            });
        }
        let m = restart.min(max_iter - total).max(1);
        let mut v: Vec<Vec<f64>> = vec![r.iter().map(|x| x / beta).collect()];
        let mut zs: Vec<Vec<f64>> = Vec::with_capacity(m);
        let mut h = vec![vec![0.0; m]; m + 1];
        let (mut cs, mut sn) = (vec![0.0; m], vec![0.0; m]);
        let mut g = vec![0.0; m + 1];
        g[0] = beta;
        let mut k_used = 0;
        for k in 0..m {
            z.copy_from_slice(&v[k]);
            precond(&mut z)?;
            apply(&z, &mut w);
            zs.push(z.clone());
            total += 1;
            // Modified Gram–Schmidt, twice (the preconditioned operator can be badly
            // conditioned: a hyperstatic packing's self-stresses are amplified by the proximal
            // term of the preconditioner).
            for i in 0..=k {
                h[i][k] = dot(&w, &v[i]);
                for j in 0..n {
                    w[j] -= h[i][k] * v[i][j];
                }
            }
            for i in 0..=k {
                let c = dot(&w, &v[i]);
                h[i][k] += c;
                for j in 0..n {
                    w[j] -= c * v[i][j];
                }
            }
            h[k + 1][k] = dot(&w, &w).sqrt();
            for i in 0..k {
                let t = cs[i] * h[i][k] + sn[i] * h[i + 1][k];
                h[i + 1][k] = -sn[i] * h[i][k] + cs[i] * h[i + 1][k];
                h[i][k] = t;
            }
            let d = (h[k][k] * h[k][k] + h[k + 1][k] * h[k + 1][k]).sqrt();
            if d == 0.0 {
                k_used = k;
                break;
            }
            cs[k] = h[k][k] / d;
            sn[k] = h[k + 1][k] / d;
            h[k][k] = d;
            h[k + 1][k] = 0.0;
            g[k + 1] = -sn[k] * g[k];
            g[k] *= cs[k];
            k_used = k + 1;
            let done = g[k + 1].abs() <= rtol * r0 || total >= max_iter;
            if done {
                break;
            }
            // Next basis vector (the norm was stored before the rotation).
            let nrm = dot(&w, &w).sqrt();
            if nrm == 0.0 {
                break;
            }
            v.push(w.iter().map(|x| x / nrm).collect());
        }
        // Back-substitution for the coefficients, then x += Z y.
        let mut y = vec![0.0; k_used];
        for i in (0..k_used).rev() {
            let mut s = g[i];
            for j in i + 1..k_used {
                s -= h[i][j] * y[j];
            }
            y[i] = s / h[i][i];
        }
        for (j, zj) in zs.iter().enumerate().take(k_used) {
            for i in 0..n {
                x[i] += y[j] * zj[i];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_an_unsymmetric_system_with_a_symmetric_preconditioner() {
        // J = D + u vᵀ (tridiagonal D, rank-one unsymmetric part), preconditioned by D⁻¹.
        let n = 50;
        let dmat = |x: &[f64], out: &mut [f64]| {
            for i in 0..n {
                let mut s = 4.0 * x[i];
                if i > 0 {
                    s -= x[i - 1];
                }
                if i + 1 < n {
                    s -= x[i + 1];
                }
                out[i] = s;
            }
        };
        let u: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        let v: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).cos()).collect();
        let apply = |x: &[f64], out: &mut [f64]| {
            dmat(x, out);
            let vx = dot(&v, x);
            for i in 0..n {
                out[i] += u[i] * vx;
            }
        };
        // Preconditioner: a few Jacobi sweeps on D (any fixed linear map works).
        let precond = |x: &mut [f64]| -> Result<(), ()> {
            for xi in x.iter_mut() {
                *xi /= 4.0;
            }
            Ok(())
        };
        let xs: Vec<f64> = (0..n).map(|i| 1.0 + i as f64 / n as f64).collect();
        let mut b = vec![0.0; n];
        apply(&xs, &mut b);
        let mut x = vec![0.0; n];
        let info = gmres(apply, precond, &b, &mut x, 1e-13, 30, 200).unwrap();
        let err = x
            .iter()
            .zip(&xs)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-10, "{info:?} err {err:e}");
    }
}
