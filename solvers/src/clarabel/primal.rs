//! Primal (velocity) form of the relaxed CCP.
//!
//! Unknowns are the end-of-step velocities `v` of the movable dofs (`inv_mass > 0`); kinematic
//! dofs stay at their prescribed `v_free` and go into the constants. With `M` the (diagonal)
//! mass matrix of the movable dofs and `u_α = H_α v + c_α` (`c_α = b_α + H_α,kin v_kin`):
//!
//! ```text
//!   min ½ vᵀ M v − (M v_free)ᵀ v
//!   s.t. φ_fᵀ u_α + s_α ≥ 0   for every face f of contact α,
//!        φ_f = (1, −σ_t μ, −σ_r μ_R),  σ_t, σ_r ∈ {±1} (only for present rows),
//! ```
//!
//! i.e. `u_α + s_α e_n ∈ K_α*` (1 face for `Rows::N`, 2 for `NT`/`NR`, 4 for `NTR`). The
//! shift `s_α` is 0 for the relaxed problem and `μ|u_t| + μ_R|u_r|` in the fixed point. In
//! Clarabel's form `A v + s = b, s ≥ 0`: row `A_f = −φ_fᵀ H_α`, `b_f = φ_fᵀ c_α + s_α`.
//! Stationarity `M v − M v_free + Aᵀ z = 0` gives `v = v_free + M⁻¹ Hᵀ r̃` with
//! `r̃_α = Σ_f z_f φ_f`, a non-negative combination of the extreme rays of `K_α` (so `r̃ ∈ K`),
//! and complementarity `z_f (φ_fᵀ u_α + s_α) = 0` gives `r̃_α · (u_α + s_α e_n) = 0`.
//!
//! A contact with a bounded normal impulse (`r̃_n ≤ cap`, [`crate::ContactLaw::cap`]) gets one
//! more unknown, a penetration allowance `w_α ≥ 0` added to `u_n` in each of its faces and
//! priced `cap · w_α` in the objective. Stationarity in `w_α` is `cap = Σ_f z_f + κ_α`
//! (`κ_α ≥ 0` the multiplier of `w_α ≥ 0`), i.e. `r̃_n = Σ_f z_f ≤ cap`, and `w_α > 0` (the
//! contact penetrates) only where `κ_α = 0`, at the cap: the truncated law.

use ::clarabel::algebra::CscMatrix;
use ::clarabel::solver::SupportedConeT;

use super::Qp;
use crate::problem::{Ccp, DOF, JacobianOp, N, R, T};

/// How the QP's rows map back to contacts.
#[derive(Clone, Debug)]
pub(super) struct PrimalMap {
    /// Contact of each face row.
    contact: Vec<u32>,
    /// Face normal `φ_f` in impulse space (absent rows 0).
    phi: Vec<[f64; 3]>,
    /// `b_f` without the shift.
    b0: Vec<f64>,
    /// Rows `w_α ≥ 0` of the capped contacts' allowances, after the face rows (`b` = 0).
    allowances: usize,
}

/// The sign patterns of a contact's faces: (σ_t, σ_r), 0 for an absent row.
fn face_signs(has_t: bool, has_r: bool) -> &'static [(f64, f64)] {
    match (has_t, has_r) {
        (false, false) => &[(0.0, 0.0)],
        (true, false) => &[(1.0, 0.0), (-1.0, 0.0)],
        (false, true) => &[(0.0, 1.0), (0.0, -1.0)],
        (true, true) => &[(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)],
    }
}

/// Assemble the relaxed primal QP of `p` (Jacobian operator `j`).
pub(super) fn build(p: &Ccp, j: &JacobianOp) -> (Qp, PrimalMap) {
    // Movable dofs become the QP's columns, in dof order.
    let mut col_of = vec![usize::MAX; j.inv_mass.len()];
    let mut mass = Vec::new();
    let mut q = Vec::new();
    for (d, &im) in j.inv_mass.iter().enumerate() {
        if im > 0.0 {
            col_of[d] = mass.len();
            mass.push(1.0 / im);
            q.push(-j.v_free[d] / im);
        }
    }
    let nv = mass.len();
    // Penetration allowances of capped contacts: columns after the velocities, linear cost cap.
    let mut allowance = vec![usize::MAX; p.len()];
    for (a, law) in p.laws.iter().enumerate() {
        if law.is_capped() {
            allowance[a] = q.len();
            q.push(law.cap);
        }
    }
    let n = q.len();
    let mut colptr: Vec<usize> = (0..=nv).collect();
    colptr.resize(n + 1, nv);
    let pmat = CscMatrix::new(n, n, colptr, (0..nv).collect(), mass);

    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut map = PrimalMap {
        contact: Vec::new(),
        phi: Vec::new(),
        b0: Vec::new(),
        allowances: 0,
    };
    for (a, law) in p.laws.iter().enumerate() {
        let mask = law.rows.mask();
        let [bi, bj] = j.bodies[a];
        let dofs: [usize; 6] = std::array::from_fn(|k| {
            if k < DOF {
                bi as usize * DOF + k
            } else {
                bj as usize * DOF + k - DOF
            }
        });
        // Constant part of the contact velocity: gap term + kinematic dofs.
        let mut c = [0.0; 3];
        for row in 0..3 {
            if mask[row] == 0.0 {
                continue;
            }
            c[row] = j.b[a][row];
            for (k, &d) in dofs.iter().enumerate() {
                if col_of[d] == usize::MAX {
                    c[row] += j.jac[a][row][k] * j.v_free[d];
                }
            }
        }
        for &(st, sr) in face_signs(law.rows.has_t(), law.rows.has_r()) {
            let phi = [1.0, -st * law.mu, -sr * law.mu_r];
            let f = map.contact.len();
            for (k, &d) in dofs.iter().enumerate() {
                if col_of[d] == usize::MAX {
                    continue;
                }
                let g: f64 = (0..3)
                    .map(|row| phi[row] * mask[row] * j.jac[a][row][k])
                    .sum();
                if g != 0.0 {
                    ai.push(f);
                    aj.push(col_of[d]);
                    av.push(-g);
                }
            }
            if allowance[a] != usize::MAX {
                ai.push(f);
                aj.push(allowance[a]);
                av.push(-1.0);
            }
            map.contact.push(a as u32);
            map.phi.push(phi);
            map.b0.push(phi[N] * c[N] + phi[T] * c[T] + phi[R] * c[R]);
        }
    }
    let mut m = map.contact.len();
    let mut b = map.b0.clone();
    for &col in allowance.iter().filter(|&&c| c != usize::MAX) {
        ai.push(m);
        aj.push(col);
        av.push(-1.0);
        b.push(0.0);
        m += 1;
        map.allowances += 1;
    }
    let amat = CscMatrix::new_from_triplets(m, n, ai, aj, av);
    let qp = Qp {
        p: pmat,
        q,
        a: amat,
        b,
        cones: vec![SupportedConeT::NonnegativeConeT(m)],
    };
    (qp, map)
}

impl PrimalMap {
    /// Right-hand side `b` with the normal shifts `s_α` added to every face of contact α.
    pub(super) fn shifted_b(&self, shift: &[f64]) -> Vec<f64> {
        self.b0
            .iter()
            .zip(&self.contact)
            .map(|(b, &a)| b + shift[a as usize])
            .chain(std::iter::repeat_n(0.0, self.allowances))
            .collect()
    }

    /// Impulses `r̃_α = Σ_f z_f φ_f` from the face multipliers `z`.
    pub(super) fn impulses(&self, z: &[f64], r: &mut [[f64; 3]]) {
        r.iter_mut().for_each(|x| *x = [0.0; 3]);
        for ((&a, phi), &zf) in self.contact.iter().zip(&self.phi).zip(z) {
            let x = &mut r[a as usize];
            for row in 0..3 {
                x[row] += zf * phi[row];
            }
        }
    }
}
