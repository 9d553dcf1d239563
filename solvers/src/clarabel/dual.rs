//! Dual (impulse) form of the relaxed CCP.
//!
//! Unknowns are the impulses `x` of the present rows (contact by contact, rows in the order
//! N, T, R). With the Delassus matrix `W` restricted to those rows and `q` the free velocity:
//!
//! ```text
//!   min ½ xᵀ W x + (q + s)ᵀ x     s.t. x_α ∈ K_α,
//!   K_α:  x_n ≥ 0                       (Rows::N),
//!         μ x_n − σ x_t ≥ 0, σ = ±1     (friction faces),
//!         μ_R x_n − σ x_r ≥ 0, σ = ±1   (rolling faces),
//! ```
//!
//! and `x_n ≤ cap` for a contact with a bounded normal impulse ([`crate::ContactLaw::cap`],
//! one more row `cap − x_n ≥ 0`; its multiplier lets `u_n` be negative at the bound),
//! with `s = Σ_α s_α e_n,α` the fixed-point shift (0 for the relaxed problem). Its KKT
//! conditions are `K ∋ x ⊥ W x + q + s ∈ K*`, the CCP itself. The faces are written as
//! `NonnegativeConeT` rows `A x + s = 0` (`A = −faces`): in 2D `K_α` is polyhedral, the
//! face description is exact, and a nonnegative cone has the cheapest (diagonal) Nesterov–Todd
//! scaling; a `SecondOrderConeT(2)` per friction pair would describe the same set with the
//! same number of rows (2 per pair) and no gain.
//!
//! `W` is assembled sparse: from a Jacobian operator as `W = G Gᵀ`, `G = H M^{-1/2}`, by
//! faer's sparse–sparse product; from a Delassus operator by reading its blocks, after
//! checking that the matrix is symmetric (the QP needs a symmetric `P`).

use std::collections::BTreeMap;

use ::clarabel::algebra::CscMatrix;
use ::clarabel::solver::SupportedConeT;
use faer::sparse::{SparseColMat, Triplet};

use super::{BuildError, Qp};
use crate::problem::{Ccp, DOF, DelassusOp, JacobianOp, N, Operator, R, T};

/// How the QP's unknowns map back to contacts.
#[derive(Clone, Debug)]
pub(super) struct DualMap {
    /// Unknown index of each contact's rows (`usize::MAX` for an absent row).
    index: Vec<[usize; 3]>,
    /// Linear term without the shift.
    q0: Vec<f64>,
}

/// Assemble the relaxed dual QP of `p`.
pub(super) fn build(p: &Ccp) -> Result<(Qp, DualMap), BuildError> {
    let mut index = Vec::with_capacity(p.len());
    let mut n = 0;
    for law in &p.laws {
        let mut idx = [usize::MAX; 3];
        for (row, slot) in idx.iter_mut().enumerate() {
            // A tangential or rolling row with coefficient 0 (Siconos files, padding rows) has
            // impulse 0 (its cone is x_t = 0): it is left out like an absent row, rather than
            // stated by two opposite faces, which leave the QP without interior and x_n unbounded.
            let coefficient = match row {
                T => law.mu,
                R => law.mu_r,
                _ => 1.0,
            };
            if law.rows.has(row) && coefficient > 0.0 {
                *slot = n;
                n += 1;
            }
        }
        index.push(idx);
    }
    let qfull = p.q();
    let mut q0 = vec![0.0; n];
    for (idx, qa) in index.iter().zip(&qfull) {
        for (&i, &qr) in idx.iter().zip(qa) {
            if i != usize::MAX {
                q0[i] = qr;
            }
        }
    }
    let pmat = match &p.op {
        Operator::Jacobian(j) => delassus_from_jacobian(j, &index, n)?,
        Operator::Delassus(d) => {
            // The same check (and tolerance) as the problem-file readers, so that every file
            // they accept is accepted here.
            crate::io::check_symmetric(&p.laws, d).map_err(BuildError::Problem)?;
            delassus_from_blocks(d, &index, n)
        }
    };

    // Cone faces, A x + s = 0, s ≥ 0.
    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut m = 0;
    let mut face = |entries: &[(usize, f64)]| {
        for &(col, v) in entries {
            ai.push(m);
            aj.push(col);
            av.push(-v);
        }
        m += 1;
    };
    for (law, idx) in p.laws.iter().zip(&index) {
        let (has_t, has_r) = (idx[T] != usize::MAX, idx[R] != usize::MAX);
        if !has_t && !has_r {
            face(&[(idx[N], 1.0)]);
        }
        for sigma in [1.0, -1.0] {
            if has_t {
                face(&[(idx[N], law.mu), (idx[T], -sigma)]);
            }
            if has_r {
                face(&[(idx[N], law.mu_r), (idx[R], -sigma)]);
            }
        }
    }
    let mut b = vec![0.0; m];
    // Bounded normal impulses: cap − x_n ≥ 0, one more row per capped contact.
    for (law, idx) in p.laws.iter().zip(&index) {
        if law.is_capped() {
            ai.push(b.len());
            aj.push(idx[N]);
            av.push(1.0);
            b.push(law.cap);
        }
    }
    let m = b.len();
    let amat = CscMatrix::new_from_triplets(m, n, ai, aj, av);
    let qp = Qp {
        p: pmat,
        q: q0.clone(),
        a: amat,
        b,
        cones: vec![SupportedConeT::NonnegativeConeT(m)],
    };
    Ok((qp, DualMap { index, q0 }))
}

/// `W = G Gᵀ` with `G = H M^{-1/2}` over the movable dofs, upper triangle in Clarabel's CSC.
fn delassus_from_jacobian(
    j: &JacobianOp,
    index: &[[usize; 3]],
    n: usize,
) -> Result<CscMatrix<f64>, BuildError> {
    let mut col_of = vec![usize::MAX; j.inv_mass.len()];
    let mut nd = 0;
    for (d, &im) in j.inv_mass.iter().enumerate() {
        if im > 0.0 {
            col_of[d] = nd;
            nd += 1;
        }
    }
    let mut g = Vec::new();
    let mut gt = Vec::new();
    for (a, idx) in index.iter().enumerate() {
        let [bi, bj] = j.bodies[a];
        for (&i, hrow) in idx.iter().zip(&j.jac[a]) {
            if i == usize::MAX {
                continue;
            }
            for (k, &h) in hrow.iter().enumerate() {
                let d = if k < DOF {
                    bi as usize * DOF + k
                } else {
                    bj as usize * DOF + k - DOF
                };
                if col_of[d] == usize::MAX || h == 0.0 {
                    continue;
                }
                let v = h * j.inv_mass[d].sqrt();
                g.push(Triplet::new(i, col_of[d], v));
                gt.push(Triplet::new(col_of[d], i, v));
            }
        }
    }
    let fail =
        |e: String| BuildError::Numerical(format!("assembling W = H M^-1 H^T with faer: {e}"));
    let gm = SparseColMat::<usize, f64>::try_new_from_triplets(n, nd, &g)
        .map_err(|e| fail(format!("{e:?}")))?;
    let gtm = SparseColMat::<usize, f64>::try_new_from_triplets(nd, n, &gt)
        .map_err(|e| fail(format!("{e:?}")))?;
    let w = faer::sparse::linalg::matmul::sparse_sparse_matmul(
        gm.as_ref(),
        gtm.as_ref(),
        1.0,
        faer::Par::Seq,
    )
    .map_err(|e| fail(format!("{e:?}")))?;
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    let (colptr, rowidx, val) = (w.symbolic().col_ptr(), w.symbolic().row_idx(), w.val());
    for c in 0..n {
        for k in colptr[c]..colptr[c + 1] {
            if rowidx[k] <= c {
                pi.push(rowidx[k]);
                pj.push(c);
                pv.push(val[k]);
            }
        }
    }
    Ok(CscMatrix::new_from_triplets(n, n, pi, pj, pv))
}

/// Upper triangle of an explicit block-sparse `W` (symmetric up to round-off, checked by the
/// caller), off-diagonal entries averaged with their transposes.
fn delassus_from_blocks(d: &DelassusOp, index: &[[usize; 3]], n: usize) -> CscMatrix<f64> {
    // (row, col) → value; BTreeMap for a deterministic order.
    let mut entries: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    for (a, ia) in index.iter().enumerate() {
        for k in d.row_ptr[a]..d.row_ptr[a + 1] {
            let b = d.cols[k] as usize;
            let ib = &index[b];
            for (&i, brow) in ia.iter().zip(&d.blocks[k]) {
                for (&j, &v) in ib.iter().zip(brow) {
                    if i == usize::MAX || j == usize::MAX {
                        continue;
                    }
                    entries.insert((i, j), v);
                }
            }
        }
    }
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for (&(i, j), &v) in &entries {
        if i > j {
            continue;
        }
        let vt = entries.get(&(j, i)).copied().unwrap_or(0.0);
        pi.push(i);
        pj.push(j);
        pv.push(if i == j { v } else { 0.5 * (v + vt) });
    }
    CscMatrix::new_from_triplets(n, n, pi, pj, pv)
}

impl DualMap {
    /// Linear term with the normal shifts `s_α` added to each contact's normal row.
    pub(super) fn shifted_q(&self, shift: &[f64]) -> Vec<f64> {
        let mut q = self.q0.clone();
        for (idx, s) in self.index.iter().zip(shift) {
            q[idx[N]] += s;
        }
        q
    }

    /// Impulses from the QP's unknowns.
    pub(super) fn impulses(&self, x: &[f64], r: &mut [[f64; 3]]) {
        for (ra, idx) in r.iter_mut().zip(&self.index) {
            *ra = std::array::from_fn(|row| {
                if idx[row] == usize::MAX {
                    0.0
                } else {
                    x[idx[row]]
                }
            });
        }
    }
}
