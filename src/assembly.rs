//! Assembly of one time step's CCP in Jacobian (matrix-free) form.
//!
//! Bodies: disc `k` is CCP body `k`, wall `w` is body `N_discs + w`; 3 dofs each (x, y, θ).
//! Inverse masses are `(1/m, 1/m, 1/I)` for a free disc and 0 for fixed discs and walls.
//!
//! Jacobian rows of a contact between bodies i, j with normal n, tangent t = (−n_y, n_x) and
//! lever arms R_i, R_j (dofs of i, then of j):
//!
//! ```text
//!   u_n = n·(v_j − v_i)                      H_n = [ −n_x, −n_y,    0 |  n_x, n_y,    0 ]
//!   u_t = t·(v_j − v_i) − (R_i ω_i + R_j ω_j) H_t = [ −t_x, −t_y, −R_i |  t_x, t_y, −R_j ]
//!   u_r = ω_j − ω_i                          H_r = [    0,    0,   −1 |    0,   0,    1 ]
//! ```
//!
//! `u_t` is the slip velocity of the contact point of j relative to that of i along t (the
//! contact point of i moves with `v_i + R_i ω_i t`, that of j with `v_j − R_j ω_j t`).
//! The rolling velocity is the unscaled relative spin `ω_j − ω_i` (its work-conjugate `m_r` is
//! a torque and μ_R a length). Rows a contact does not carry are zero.
//!
//! Free velocity (Moreau–Jean, θ = 1): `v_free = v + h M⁻¹ f_ext − M⁻¹ Σ_α c_α H_{n,α}ᵀ` with
//! `f_ext` gravity plus the constant loads and `c_α = F_c h` on cohesive contacts; walls and
//! fixed discs keep their prescribed velocity. The gap term is `b_α = (g_α/h, 0, 0)` so that
//! `u_n ≥ 0` of the CCP reads `g + h u_n ≥ 0` (no overlap predicted at the end of the step).

use crate::contacts::{Contact, Partner};
use crate::particles::Discs;
use crate::walls::Wall;
use ccp_solvers::{Ccp, ContactLaw, JacobianOp, Operator, DOF, N, R, T};

/// Free velocities without cohesion, per dof (discs then walls): `v + h M⁻¹ f_ext`.
pub fn free_velocities(discs: &Discs, walls: &[Wall], gravity: [f64; 2], h: f64, out: &mut Vec<f64>) {
    out.clear();
    for i in 0..discs.len() {
        if discs.fixed[i] {
            out.extend([discs.vx[i], discs.vy[i], discs.omega[i]]);
        } else {
            let im = discs.inv_mass(i);
            let ii = discs.inv_inertia(i);
            out.extend([
                discs.vx[i] + h * (gravity[0] + discs.fx[i] * im),
                discs.vy[i] + h * (gravity[1] + discs.fy[i] * im),
                discs.omega[i] + h * discs.torque[i] * ii,
            ]);
        }
    }
    for w in walls {
        out.extend([w.velocity[0], w.velocity[1], 0.0]);
    }
}

/// CCP body index of side j of a contact.
#[inline]
pub fn body_j(c: &Contact, n_discs: usize) -> usize {
    match c.partner {
        Partner::Disc(j) => j as usize,
        Partner::Wall(w) => n_discs + w as usize,
    }
}

/// Jacobian rows of a contact (absent rows zero), see the module docs.
#[inline]
pub fn jacobian_rows(c: &Contact) -> [[f64; 6]; 3] {
    let n = c.normal;
    let t = c.tangent();
    let mut jac = [[0.0; 6]; 3];
    jac[N] = [-n[0], -n[1], 0.0, n[0], n[1], 0.0];
    if c.law.rows.has_t() {
        jac[T] = [-t[0], -t[1], -c.arm_i, t[0], t[1], -c.arm_j];
    }
    if c.law.rows.has_r() {
        jac[R] = [0.0, 0.0, -1.0, 0.0, 0.0, 1.0];
    }
    jac
}

/// Fill `ccp` (reusing its storage) with the problem of the step: `v_free0` are the free
/// velocities without cohesion ([`free_velocities`]), `contacts` the detected contacts.
pub fn assemble(discs: &Discs, walls: &[Wall], contacts: &[Contact], v_free0: &[f64], h: f64, ccp: &mut Ccp) {
    let nd = discs.len();
    let nb = nd + walls.len();
    if !matches!(ccp.op, Operator::Jacobian(_)) {
        ccp.op = Operator::Jacobian(JacobianOp::default());
    }
    let Operator::Jacobian(op) = &mut ccp.op else { unreachable!() };
    ccp.laws.clear();
    op.inv_mass.clear();
    op.bodies.clear();
    op.jac.clear();
    op.b.clear();
    for i in 0..nd {
        let (im, ii) = (discs.inv_mass(i), discs.inv_inertia(i));
        op.inv_mass.extend([im, im, ii]);
    }
    op.inv_mass.resize(nb * DOF, 0.0);
    op.v_free.clear();
    op.v_free.extend_from_slice(v_free0);
    debug_assert_eq!(op.v_free.len(), nb * DOF);
    for c in contacts {
        let (bi, bj) = (c.i as usize, body_j(c, nd));
        let jac = jacobian_rows(c);
        let law: ContactLaw = c.law;
        // Cohesion shift: v_free −= M⁻¹ H_nᵀ c (once, so the solvers see an unshifted cone).
        if law.cohesion > 0.0 {
            for k in 0..DOF {
                op.v_free[bi * DOF + k] -= op.inv_mass[bi * DOF + k] * jac[N][k] * law.cohesion;
                op.v_free[bj * DOF + k] -= op.inv_mass[bj * DOF + k] * jac[N][DOF + k] * law.cohesion;
            }
        }
        ccp.laws.push(law);
        op.bodies.push([bi as u32, bj as u32]);
        op.jac.push(jac);
        op.b.push([c.gap / h, 0.0, 0.0]);
    }
}

/// Body velocities `v⁺ = v_free + M⁻¹ Hᵀ r̃` written into `v` (per dof), for impulses `r`.
pub fn apply_impulses(ccp: &Ccp, r: &[[f64; 3]], v: &mut Vec<f64>) {
    let Operator::Jacobian(op) = &ccp.op else { panic!("apply_impulses needs the Jacobian form") };
    v.clear();
    v.extend_from_slice(&op.v_free);
    for (a, ra) in r.iter().enumerate() {
        let m = ccp.laws[a].rows.mask();
        let [bi, bj] = op.bodies[a];
        let (bi, bj) = (bi as usize, bj as usize);
        for row in 0..3 {
            let x = ra[row] * m[row];
            if x == 0.0 {
                continue;
            }
            for k in 0..DOF {
                v[bi * DOF + k] += op.inv_mass[bi * DOF + k] * op.jac[a][row][k] * x;
                v[bj * DOF + k] += op.inv_mass[bj * DOF + k] * op.jac[a][row][DOF + k] * x;
            }
        }
    }
}
