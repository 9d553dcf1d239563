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
//! **Compliant walls** (`wall_stiffness = k_w > 0`, `notes/decisions/0003-strut-steps.md`): each
//! disc–wall contact gets its own CCP body, a *membrane element* between the disc and the rigid
//! wall, with inverse mass `ε = 1/(k_w h²)` in x and y, no rotation, and the wall's velocity as
//! its free velocity. Its velocity after the step is `v_wall + ε n r_n` (r_n the physical normal
//! impulse, since the cohesion shift acts on it too), so the contact's normal row reads
//! `g + h n·(v_wall − v_disc) + h ε r_n ≥ 0`: the disc may indent the rigid wall by
//! `δ = r_n/(h k_w) = F_n/k_w`, a linear spring of stiffness k_w, implicit in the step. Every
//! solver sees an ordinary Jacobian-form CCP (one more body per wall contact); the element is
//! not integrated (it starts every step at the wall). Without it (`k_w = 0`) walls are rigid.
//!
//! **Yielding walls** (`wall_yield = F_y > 0`, `notes/decisions/0004-yielding-walls.md`): the
//! normal impulse of every disc–wall contact is bounded, `r_n ≤ F_y h` (the law's
//! [`ContactLaw::cap`] on the shifted impulse is `F_y h + c_α`). At the bound the row may be
//! violated, `g + h u_n < 0`: the wall gives way, and the stepper keeps that penetration as the
//! contact's plastic dent ([`Contact::dent`]), from which later gaps are measured. With a
//! membrane the wall is elastic–perfectly plastic: elastic indentation `F_n/k_w` up to F_y,
//! plastic flow beyond.
//!
//! Free velocity (Moreau–Jean, θ = 1): `v_free = v + h M⁻¹ f_ext − M⁻¹ Σ_α c_α H_{n,α}ᵀ` with
//! `f_ext` gravity plus the constant loads and `c_α = F_c h` on cohesive contacts; walls and
//! fixed discs keep their prescribed velocity. The gap term is `b_α = (g_α/h, 0, 0)` so that
//! `u_n ≥ 0` of the CCP reads `g + h u_n ≥ 0` (no overlap predicted at the end of the step).

use crate::engine::contacts::{Contact, Partner};
use crate::engine::particles::Discs;
use crate::engine::walls::Wall;
use ccp_solvers::{Ccp, ContactLaw, DOF, JacobianOp, N, Operator, R, T};

/// Free velocities without cohesion, per dof (discs then walls): `v + h M⁻¹ f_ext`.
pub fn free_velocities(
    discs: &Discs,
    walls: &[Wall],
    gravity: [f64; 2],
    h: f64,
    out: &mut Vec<f64>,
) {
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
/// velocities without cohesion ([`free_velocities`]), `contacts` the detected contacts,
/// `wall_stiffness` the membrane stiffness k_w of compliant walls (0: rigid walls), `wall_yield`
/// the yield force F_y of the walls (0: none; module docs).
#[allow(clippy::too_many_arguments)]
pub fn assemble(
    discs: &Discs,
    walls: &[Wall],
    contacts: &[Contact],
    v_free0: &[f64],
    h: f64,
    wall_stiffness: f64,
    wall_yield: f64,
    ccp: &mut Ccp,
) {
    let nd = discs.len();
    let nb = nd + walls.len();
    if !matches!(ccp.op, Operator::Jacobian(_)) {
        ccp.op = Operator::Jacobian(JacobianOp::default());
    }
    let Operator::Jacobian(op) = &mut ccp.op else {
        unreachable!()
    };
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
    debug_assert_eq!(op.inv_mass.len(), nb * DOF);
    let eps = if wall_stiffness > 0.0 {
        1.0 / (wall_stiffness * h * h)
    } else {
        0.0
    };
    for c in contacts {
        let (bi, mut bj) = (c.i as usize, body_j(c, nd));
        if eps > 0.0 && c.is_wall() {
            // A membrane element of its own (module docs), moving with the wall.
            let vw = [op.v_free[bj * DOF], op.v_free[bj * DOF + 1]];
            bj = op.inv_mass.len() / DOF;
            op.inv_mass.extend([eps, eps, 0.0]);
            op.v_free.extend([vw[0], vw[1], 0.0]);
        }
        let jac = jacobian_rows(c);
        let mut law: ContactLaw = c.law;
        if wall_yield > 0.0 && c.is_wall() {
            law.cap = wall_yield * h + law.cohesion;
        }
        // Cohesion shift: v_free −= M⁻¹ H_nᵀ c (once, so the solvers see an unshifted cone).
        if law.cohesion > 0.0 {
            for k in 0..DOF {
                op.v_free[bi * DOF + k] -= op.inv_mass[bi * DOF + k] * jac[N][k] * law.cohesion;
                op.v_free[bj * DOF + k] -=
                    op.inv_mass[bj * DOF + k] * jac[N][DOF + k] * law.cohesion;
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
    let Operator::Jacobian(op) = &ccp.op else {
        panic!("apply_impulses needs the Jacobian form")
    };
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

#[cfg(test)]
mod tests {
    //! The Jacobian rows against finite differences of the geometry: `u_n` is the rate of the
    //! gap, `u_t` the slip rate of the two material contact points along t, `u_r` the relative
    //! spin. This pins the sign conventions of `notes/formulation.md`.
    use super::*;
    use crate::engine::contacts::Partner;
    use ccp_solvers::Rows;

    fn rot(a: f64, v: [f64; 2]) -> [f64; 2] {
        [
            a.cos() * v[0] - a.sin() * v[1],
            a.sin() * v[0] + a.cos() * v[1],
        ]
    }

    #[test]
    fn jacobian_rows_match_finite_differences_of_the_geometry() {
        // Two discs (i, j) with arbitrary velocities; side j also as a wall (arm 0, ω = 0).
        let (xi, xj): ([f64; 2], [f64; 2]) = ([0.3, -0.2], [1.9, 0.9]);
        let (ri, rj) = (0.8, 1.1);
        let vi = [0.7, -0.4, 1.3];
        let vj = [-0.2, 0.5, -0.9];
        let d = [xj[0] - xi[0], xj[1] - xi[1]];
        let dist = d[0].hypot(d[1]);
        let n = [d[0] / dist, d[1] / dist];
        let c = Contact {
            i: 0,
            partner: Partner::Disc(1),
            normal: n,
            gap: dist - ri - rj,
            arm_i: ri,
            arm_j: rj,
            law: ContactLaw {
                rows: Rows::NTR,
                mu: 0.3,
                mu_r: 0.2,
                cohesion: 0.0,
                cap: f64::INFINITY,
            },
            impulse: [0.0; 3],
            dent: 0.0,
        };
        let jac = jacobian_rows(&c);
        let u = |row: usize| {
            (0..3)
                .map(|k| jac[row][k] * vi[k] + jac[row][3 + k] * vj[k])
                .sum::<f64>()
        };
        let eps = 1e-6;
        let at = |e: f64| {
            let pi = [xi[0] + e * vi[0], xi[1] + e * vi[1]];
            let pj = [xj[0] + e * vj[0], xj[1] + e * vj[1]];
            // Material points that sit at the contact at e = 0, carried by the rotations.
            let ci = rot(e * vi[2], [ri * n[0], ri * n[1]]);
            let cj = rot(e * vj[2], [-rj * n[0], -rj * n[1]]);
            let gap = (pj[0] - pi[0]).hypot(pj[1] - pi[1]) - ri - rj;
            let (mi, mj) = (
                [pi[0] + ci[0], pi[1] + ci[1]],
                [pj[0] + cj[0], pj[1] + cj[1]],
            );
            (gap, mi, mj)
        };
        let (gp, mip, mjp) = at(eps);
        let (gm, mim, mjm) = at(-eps);
        let t = [-n[1], n[0]];
        let slip = (t[0] * ((mjp[0] - mip[0]) - (mjm[0] - mim[0]))
            + t[1] * ((mjp[1] - mip[1]) - (mjm[1] - mim[1])))
            / (2.0 * eps);
        assert!(
            (u(N) - (gp - gm) / (2.0 * eps)).abs() < 1e-8,
            "u_n {} vs fd {}",
            u(N),
            (gp - gm) / (2.0 * eps)
        );
        assert!((u(T) - slip).abs() < 1e-8, "u_t {} vs fd {}", u(T), slip);
        assert_eq!(u(R), vj[2] - vi[2]);
        // A rolling disc on a floor: disc i above the floor (wall j), moving +x with ω = −v/R,
        // has zero slip.
        let floor = Contact {
            normal: [0.0, -1.0],
            arm_i: 1.0,
            arm_j: 0.0,
            partner: Partner::Wall(0),
            ..c
        };
        let jf = jacobian_rows(&floor);
        let v = [0.5, 0.0, -0.5];
        let ut: f64 = (0..3).map(|k| jf[T][k] * v[k]).sum();
        assert_eq!(ut, 0.0);
    }

    #[test]
    fn cohesion_shift_and_gap_term_enter_v_free_and_b() {
        let mut discs = Discs::new();
        discs.push(crate::engine::particles::DiscSpec::at(0.0, 1.0, 1.0));
        let walls = [Wall::new([0.0, 0.0], [0.0, 1.0])];
        let h = 0.01;
        let c = Contact {
            i: 0,
            partner: Partner::Wall(0),
            normal: [0.0, -1.0],
            gap: 1e-3,
            arm_i: 1.0,
            arm_j: 0.0,
            law: ContactLaw::new(0.0, 0.0, 2.0 * h),
            impulse: [0.0; 3],
            dent: 0.0,
        };
        let mut v0 = Vec::new();
        free_velocities(&discs, &walls, [0.0, -1.0], h, &mut v0);
        let mut ccp = Ccp {
            laws: vec![],
            op: Operator::Jacobian(JacobianOp::default()),
        };
        assemble(&discs, &walls, &[c], &v0, h, 0.0, 0.0, &mut ccp);
        ccp.validate().unwrap();
        let m = discs.mass(0);
        let q = ccp.q();
        // q_n = n·(v_wall − v_disc) + g/h with n = (0, −1), so q_n = v_disc,y + g/h, and the
        // cohesion pulls the disc towards the floor: v_disc,y = −h g − c/m.
        let expect = (-h - 2.0 * h / m) + 1e-3 / h;
        assert!((q[0][N] - expect).abs() < 1e-14, "{} vs {expect}", q[0][N]);
        // W_nn = 1/m for a disc on a wall.
        assert!((ccp.diagonal_block(0)[N][N] - 1.0 / m).abs() < 1e-15);
    }
}
