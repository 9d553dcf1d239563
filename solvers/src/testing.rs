//! Random CCPs that look like a dense packing of discs, for tests and benches.
//!
//! [`random_ccp`] builds a jittered triangular lattice of `nx × ny` slightly polydisperse discs
//! (radius ≈ 1, unit density: `m = π R²`, `I = ½ m R²`) inside four kinematic walls, and one
//! contact per neighbouring pair (disc–disc and disc–wall) whose gap is within
//! [`RandomCcpOptions::range`]. Its Jacobian rows follow the crate's conventions (normal n from
//! body i to body j, `t = (−n_y, n_x)`):
//!
//! ```text
//!   u_n = n·(v_j − v_i),   u_t = t·(v_j − v_i) − (R_i ω_i + R_j ω_j),   u_r = ω_j − ω_i,
//! ```
//!
//! (a wall is body i with `R_i = 0`), the gap term is `b_n = g/h`, and the free velocities are
//! random plus an inward drift (so that many contacts close). Cohesion `c` on contacts with a gap
//! below [`RandomCcpOptions::cohesion_range`] is folded into the free velocities as
//! `v_free −= c M⁻¹ H_nᵀ`, exactly as the engine does. The generator is a SplitMix64 stream, so
//! a seed gives the same problem bits on every platform and crate version.

use crate::problem::{Ccp, ContactLaw, DOF, JacobianOp, Operator};
use crate::rng::SplitMix64;

/// Options of [`random_ccp`].
#[derive(Clone, Debug, PartialEq)]
pub struct RandomCcpOptions {
    /// Discs per lattice row.
    pub nx: usize,
    /// Lattice rows (`nx·ny` discs give ≈ `3·nx·ny` disc–disc contacts).
    pub ny: usize,
    /// Disc–disc friction coefficient μ.
    pub mu: f64,
    /// Disc–disc rolling coefficient μ_R (a length).
    pub mu_r: f64,
    /// Disc–wall friction coefficient.
    pub wall_mu: f64,
    /// Disc–wall rolling coefficient.
    pub wall_mu_r: f64,
    /// Give each contact a random subset of the rows (N, NT, NR, NTR) instead of all its
    /// material needs: exercises mixed row counts in one problem.
    pub mixed_rows: bool,
    /// Cohesion impulse shift `c = F_c h` on contacts in cohesive range (0: none).
    pub cohesion: f64,
    /// Cohesive range: contacts with gap ≤ this carry the shift.
    pub cohesion_range: f64,
    /// Detection range: a pair with gap ≤ this is a contact.
    pub range: f64,
    /// Time step for the gap term `b_n = g/h`.
    pub h: f64,
    /// Amplitude of the random free velocities.
    pub speed: f64,
    /// Rate of the inward drift `v = −compression·(x − centre)` and of the top wall.
    pub compression: f64,
    /// Fraction of the bottom-row discs made kinematic (inverse mass 0, at rest: a rough floor).
    pub fixed_fraction: f64,
}

impl Default for RandomCcpOptions {
    fn default() -> Self {
        RandomCcpOptions {
            nx: 12,
            ny: 12,
            mu: 0.3,
            mu_r: 0.2,
            wall_mu: 0.0,
            wall_mu_r: 0.0,
            mixed_rows: false,
            cohesion: 0.0,
            cohesion_range: 1e-3,
            range: 2e-2,
            h: 1e-1,
            speed: 0.3,
            compression: 0.3,
            fixed_fraction: 0.0,
        }
    }
}

impl RandomCcpOptions {
    /// A packing of `nx × ny` discs with the default materials.
    pub fn packing(nx: usize, ny: usize) -> Self {
        RandomCcpOptions {
            nx,
            ny,
            ..Default::default()
        }
    }
}

/// Jacobian rows of a contact with normal `n` between bodies of radii `ri`, `rj`.
fn jacobian(n: [f64; 2], ri: f64, rj: f64) -> [[f64; 6]; 3] {
    let t = [-n[1], n[0]];
    [
        [-n[0], -n[1], 0.0, n[0], n[1], 0.0],
        [-t[0], -t[1], -ri, t[0], t[1], -rj],
        [0.0, 0.0, -1.0, 0.0, 0.0, 1.0],
    ]
}

/// A random Jacobian-form CCP looking like a disc packing (see the module docs).
pub fn random_ccp(seed: u64, opts: RandomCcpOptions) -> Ccp {
    let mut rng = SplitMix64(seed ^ 0x05EE_DCC9_0000);
    let (nx, ny) = (opts.nx, opts.ny);
    let nd = nx * ny;
    let nb = nd + 4;
    let a = 2.0; // lattice spacing
    let dy = a * 3f64.sqrt() / 2.0;
    let mut pos = Vec::with_capacity(nd);
    let mut rad = Vec::with_capacity(nd);
    for j in 0..ny {
        for i in 0..nx {
            let x = (i as f64 + 0.5 * (j % 2) as f64) * a + 0.01 * (rng.unit() - 0.5);
            let y = j as f64 * dy + 0.01 * (rng.unit() - 0.5);
            pos.push([x, y]);
            rad.push(1.0 - 0.01 * rng.unit());
        }
    }
    let centre = [0.5 * (nx as f64 - 0.5) * a, 0.5 * (ny as f64 - 1.0) * dy];
    let mut inv_mass = vec![0.0; nb * DOF];
    let mut v_free = vec![0.0; nb * DOF];
    for k in 0..nd {
        let m = std::f64::consts::PI * rad[k] * rad[k];
        let inertia = 0.5 * m * rad[k] * rad[k];
        // Only bottom-row discs can be fixed (a rough floor): a fixed disc inside the packing
        // and the descending top wall could squeeze a frictionally locked chain infeasibly.
        let fixed = rng.unit() < opts.fixed_fraction && k < nx;
        if !fixed {
            inv_mass[k * DOF..k * DOF + DOF].copy_from_slice(&[1.0 / m, 1.0 / m, 1.0 / inertia]);
        }
        for d in 0..DOF {
            v_free[k * DOF + d] = opts.speed * (2.0 * rng.unit() - 1.0);
        }
        for d in 0..2 {
            v_free[k * DOF + d] -= opts.compression * (pos[k][d] - centre[d]) / centre[d].max(1.0);
        }
        if fixed {
            v_free[k * DOF..k * DOF + DOF].fill(0.0);
        }
    }
    // Walls: left, right, bottom, top (bodies nd..nd+4); inward normals; the top one descends.
    let (xmax, ymax) = ((nx as f64 - 0.5) * a, (ny as f64 - 1.0) * dy);
    let walls: [([f64; 2], [f64; 2]); 4] = [
        ([1.0, 0.0], [-1.0, 0.0]),
        ([-1.0, 0.0], [xmax + 1.0, 0.0]),
        ([0.0, 1.0], [0.0, -1.0]),
        ([0.0, -1.0], [0.0, ymax + 1.0]),
    ];
    v_free[(nd + 3) * DOF + 1] = -opts.compression;

    let mut laws = Vec::new();
    let mut bodies = Vec::new();
    let mut jac = Vec::new();
    let mut b = Vec::new();
    let mut add = |rng: &mut SplitMix64,
                   bi: usize,
                   bj: usize,
                   n: [f64; 2],
                   ri: f64,
                   rj: f64,
                   gap: f64,
                   wall: bool| {
        if gap > opts.range {
            return;
        }
        let (mut mu, mut mu_r) = if wall {
            (opts.wall_mu, opts.wall_mu_r)
        } else {
            (opts.mu, opts.mu_r)
        };
        if opts.mixed_rows {
            let pick = rng.below(4);
            if pick & 1 == 0 {
                mu = 0.0;
            }
            if pick & 2 == 0 {
                mu_r = 0.0;
            }
        }
        let c = if gap <= opts.cohesion_range {
            opts.cohesion
        } else {
            0.0
        };
        laws.push(ContactLaw::new(mu, mu_r, c));
        bodies.push([bi as u32, bj as u32]);
        jac.push(jacobian(n, ri, rj));
        b.push([gap / opts.h, 0.0, 0.0]);
    };
    for j in 0..ny {
        for i in 0..nx {
            let k = j * nx + i;
            let mut nbrs = [None; 3];
            if i + 1 < nx {
                nbrs[0] = Some(k + 1);
            }
            if j + 1 < ny {
                let (lo, hi) = if j % 2 == 0 {
                    (i.checked_sub(1), Some(i))
                } else {
                    (Some(i), Some(i + 1))
                };
                nbrs[1] = lo.map(|c| (j + 1) * nx + c);
                nbrs[2] = hi.filter(|&c| c < nx).map(|c| (j + 1) * nx + c);
            }
            for l in nbrs.into_iter().flatten() {
                let d = [pos[l][0] - pos[k][0], pos[l][1] - pos[k][1]];
                let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
                let n = [d[0] / dist, d[1] / dist];
                let both_fixed = inv_mass[k * DOF] == 0.0 && inv_mass[l * DOF] == 0.0;
                if !both_fixed {
                    add(
                        &mut rng,
                        k,
                        l,
                        n,
                        rad[k],
                        rad[l],
                        dist - rad[k] - rad[l],
                        false,
                    );
                }
            }
            for (w, &(n, p0)) in walls.iter().enumerate() {
                if inv_mass[k * DOF] == 0.0 {
                    continue;
                }
                // Distance of the disc centre from the wall line through p0.
                let dist = n[0] * (pos[k][0] - p0[0]) + n[1] * (pos[k][1] - p0[1]);
                let gap = dist - rad[k] - 1e-3 * rng.unit();
                add(&mut rng, nd + w, k, n, 0.0, rad[k], gap, true);
            }
        }
    }
    // Fold cohesion into the free velocities: v_free −= c M⁻¹ H_nᵀ.
    for (a, law) in laws.iter().enumerate() {
        if law.cohesion > 0.0 {
            for (s, &body) in bodies[a].iter().enumerate() {
                for d in 0..DOF {
                    let dof = body as usize * DOF + d;
                    v_free[dof] -= law.cohesion * inv_mass[dof] * jac[a][0][s * DOF + d];
                }
            }
        }
    }
    Ccp {
        laws,
        op: Operator::Jacobian(JacobianOp {
            inv_mass,
            v_free,
            bodies,
            jac,
            b,
        }),
    }
}
