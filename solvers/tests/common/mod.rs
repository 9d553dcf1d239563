//! Problems shared by the solver tests.

// Each test crate compiles this module on its own, and not every one uses every problem.
#![allow(dead_code)]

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

/// A row of `k` frictionless discs (m = π, I = π/2) between two kinematic walls that approach
/// each other at relative speed 0.02; the discs fall slowly (v_y = −0.001).
pub fn straight_strut(k: usize) -> Ccp {
    let bodies = k + 2; // 0: left wall, 1..=k discs, k+1: right wall
    let (m, i) = (PI, PI / 2.0);
    let mut inv_mass = Vec::new();
    let mut v_free = Vec::new();
    for b in 0..bodies {
        if b == 0 || b == bodies - 1 {
            inv_mass.extend([0.0; 3]);
            v_free.extend([if b == 0 { 0.01 } else { -0.01 }, 0.0, 0.0]);
        } else {
            inv_mass.extend([1.0 / m, 1.0 / m, 1.0 / i]);
            v_free.extend([0.0, -0.001, 0.0]);
        }
    }
    // Contact b between body b and b+1, normal (1, 0) from b to b+1.
    let jac = [[-1.0, 0.0, 0.0, 1.0, 0.0, 0.0], [0.0; 6], [0.0; 6]];
    let nc = bodies - 1;
    Ccp {
        laws: vec![ContactLaw::new(0.0, 0.0, 0.0); nc],
        op: Operator::Jacobian(JacobianOp {
            inv_mass,
            v_free,
            bodies: (0..nc as u32).map(|b| [b, b + 1]).collect(),
            jac: vec![jac; nc],
            b: vec![[0.0; 3]; nc],
        }),
    }
}
