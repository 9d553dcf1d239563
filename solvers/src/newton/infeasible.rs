//! Certificates that a step problem has no solution.
//!
//! If some `y` with only normal components `y_n ≥ 0` satisfies `W y = 0` and `qᵀ y < 0`, the
//! exact law has no solution: any solution has `u_n ≥ 0` on every contact (`û ∈ K*`), so
//! `yᵀ u = Σ y_n u_n ≥ 0`, while `yᵀ u = yᵀ W r̃ + qᵀ y = (W y)ᵀ r̃ + qᵀ y = qᵀ y < 0`
//! (`W` is symmetric). `W y = 0` means `Hᵀ y` vanishes on every movable degree of freedom: `y`
//! is a self-stress of the contact network that the free motion compresses — the straight strut
//! of discs between two walls that approach each other is the classic case, and only the
//! normal rows can carry such a certificate for the non-associated (exact) law.
//!
//! The regularised Newton step on such a problem diverges along the certificate: the proximal
//! term is all that bounds the step, so `‖r_N‖ ~ ‖violation‖/ε`. [`check`] is called with every
//! Newton iterate; once the iterate has grown by [`GROWTH`] over the scale of the problem it takes
//! `y = max(r_N,n, 0)` and tests the two conditions relative to the problem's own scales.

use crate::problem::{Ccp, N};

/// Growth of the iterate over the problem's impulse scale that triggers a certificate test.
pub const GROWTH: f64 = 1e7;
/// `|(W y)_k| ≤ NULL_TOL · √W_kk · max_β √W_ββ y_β` on every row counts as `W y = 0`.
pub const NULL_TOL: f64 = 1e-6;
/// `qᵀy ≤ −WORK_TOL · ‖q‖∞ · ‖y‖₁` counts as negative work.
pub const WORK_TOL: f64 = 1e-9;
/// ... and only when it exceeds `DOMINANCE` times the null ratio.
pub const DOMINANCE: f64 = 1e3;

/// A certificate of infeasibility.
#[derive(Clone, Debug, PartialEq)]
pub struct Certificate {
    /// Contacts carrying the self-stress (`y_α > 10⁻³ max y`), ascending.
    pub contacts: Vec<usize>,
    /// `max_k |(W y)_k| / (√W_kk max_β √W_ββ y_β)`.
    pub null_ratio: f64,
    /// `qᵀ y / (‖q‖∞ ‖y‖₁)` (negative).
    pub work_ratio: f64,
}

impl Certificate {
    /// One line for [`crate::SolveInfo::detail`].
    pub fn describe(&self) -> String {
        let shown: Vec<String> = self
            .contacts
            .iter()
            .take(20)
            .map(|c| c.to_string())
            .collect();
        format!(
            "infeasible: normal self-stress on {} contacts [{}{}] compressed by the free motion \
             (|W y| ratio {:.1e}, work ratio {:.1e})",
            self.contacts.len(),
            shown.join(" "),
            if self.contacts.len() > 20 { " ..." } else { "" },
            self.null_ratio,
            self.work_ratio
        )
    }
}

/// The impulse scale of a problem: the largest normal impulse that stops a free normal motion
/// on the most mobile contact, `max |q_n| / max W_nn`.
pub fn impulse_scale(p: &Ccp) -> f64 {
    let wmax = (0..p.len())
        .map(|a| p.diagonal_block(a)[N][N])
        .fold(0.0f64, f64::max);
    let qn = p.q().iter().map(|x| x[N].abs()).fold(0.0f64, f64::max);
    (qn / wmax).max(f64::MIN_POSITIVE)
}

/// Largest absolute component of impulses (or velocities) `v`.
pub fn max_abs(v: &[[f64; 3]]) -> f64 {
    v.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Test the Newton iterate `rn` (from `r`) for divergence along a certificate.
pub fn check(p: &Ccp, r: &[[f64; 3]], rn: &[[f64; 3]]) -> Option<Certificate> {
    let q = p.q();
    let inf = max_abs;
    let wmax = (0..p.len())
        .map(|a| p.diagonal_block(a)[N][N])
        .fold(0.0f64, f64::max);
    // Impulse scale: the current impulses and the impulses that stop the free motion.
    let qscale = q.iter().map(|x| x[N].abs()).fold(0.0f64, f64::max) / wmax;
    let scale = inf(r).max(qscale).max(f64::MIN_POSITIVE);
    if !(inf(rn) > GROWTH * scale) {
        return None;
    }
    test(p, &q, rn.iter().map(|x| x[N].max(0.0)).collect())
}

/// Test whether the normal impulses `y` (≥ 0) form a certificate. `W y = 0` is tested row by
/// row in the diagonally scaled metric, `|(W y)_k| ≤ NULL_TOL · √W_kk · max_β √W_ββ y_β`
/// (`W_kk` the row's own diagonal, normal rows' `W_ββ` for `y`), so that a problem whose
/// entries span many decades cannot pass the test on its small rows alone (measured:
/// the unscaled test certified 23 of 80 planted-solution problems of the torture class
/// `scaled-1e-8..1e8`).
pub fn test(p: &Ccp, q: &[[f64; 3]], y: Vec<f64>) -> Option<Certificate> {
    let diag: Vec<[f64; 3]> = (0..p.len())
        .map(|a| {
            let d = p.diagonal_block(a);
            [
                d[0][0].max(0.0).sqrt(),
                d[1][1].max(0.0).sqrt(),
                d[2][2].max(0.0).sqrt(),
            ]
        })
        .collect();
    let ymax = y
        .iter()
        .zip(&diag)
        .map(|(v, d)| v * d[N])
        .fold(0.0f64, f64::max);
    if !(ymax > 0.0) {
        return None;
    }
    let yv: Vec<[f64; 3]> = y.iter().map(|&v| [v / ymax, 0.0, 0.0]).collect();
    let wy = p.velocities(&yv);
    let mut ratio = 0.0f64;
    for ((w, q), d) in wy.iter().zip(q).zip(&diag) {
        for k in 0..3 {
            let e = (w[k] - q[k]).abs();
            if e > 0.0 {
                ratio = ratio.max(if d[k] > 0.0 { e / d[k] } else { f64::INFINITY });
            }
        }
    }
    let null_ratio = ratio;
    let y1: f64 = yv.iter().map(|x| x[N]).sum();
    let qinf = max_abs(q);
    let work: f64 = yv.iter().zip(q).map(|(y, q)| y[N] * q[N]).sum();
    let work_ratio = work / (qinf * y1).max(f64::MIN_POSITIVE);
    // The work must dominate what the rest `W y` could explain: a near-self-stress whose
    // negative work is of the order of its null residual is a stiff, solvable step (measured:
    // the small `mass_ratio` hard case, null 1.5e-7 and work -8e-7, which Clarabel solves to
    // 1e-12).
    if null_ratio <= NULL_TOL && work_ratio <= -WORK_TOL.max(DOMINANCE * null_ratio) {
        let contacts = yv
            .iter()
            .enumerate()
            .filter(|(a, y)| y[N] * diag[*a][N] > 1e-3)
            .map(|(a, _)| a)
            .collect();
        Some(Certificate {
            contacts,
            null_ratio,
            work_ratio,
        })
    } else {
        None
    }
}
