//! Problems shared by the solver tests.

use ccp_solvers::{Ccp, ContactLaw, JacobianOp, Operator};
use std::f64::consts::PI;

/// Disc of radius 1, density 1 (m = π, I = π/2) resting on a kinematic floor (body 0), with
/// free velocity `v_free` = (v_x, v_y, ω) and normal gap term `gap_term`. Contact normal
/// n = (0, 1) from the floor to the disc, t = (−1, 0), so `u_t = −v_x − ω`.
pub fn disc_on_floor(v_free: [f64; 3], law: ContactLaw, gap_term: f64) -> Ccp {
    let (m, i, rad) = (PI, PI / 2.0, 1.0);
    let (n, t) = ([0.0, 1.0], [-1.0, 0.0]);
    // Floor side (i): −n, −t, rolling −1; its radius term is zero (flat wall).
    let jac = [
        [-n[0], -n[1], 0.0, n[0], n[1], 0.0],
        [-t[0], -t[1], 0.0, t[0], t[1], -rad],
        [0.0, 0.0, -1.0, 0.0, 0.0, 1.0],
    ];
    Ccp {
        laws: vec![law],
        op: Operator::Jacobian(JacobianOp {
            inv_mass: vec![0.0, 0.0, 0.0, 1.0 / m, 1.0 / m, 1.0 / i],
            v_free: vec![0.0, 0.0, 0.0, v_free[0], v_free[1], v_free[2]],
            bodies: vec![[0, 1]],
            jac: vec![jac],
            b: vec![[gap_term, 0.0, 0.0]],
        }),
    }
}
