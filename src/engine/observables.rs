//! Observables of a world after a step: energy, momentum, wall forces and stresses, the
//! Love–Weber average stress, coordination number.
//!
//! **Which contacts hold.** A contact transmits a force in the last step when its shifted
//! normal impulse is positive *and* it is closed at the end of the step: [`holding`] applies the
//! cohesion rule's solver-independent test ([`crate::engine::cohesion::is_open`]: open when
//! `r̃_n W_nn < u_n`, with `u_n = g⁺/h` the complementary normal velocity). Testing `r̃_n > 0`
//! alone counts every open candidate of an interior-point or Newton solution, which carries a
//! tiny positive impulse (1e-10 … 1e-6 F_c at tol 1e-5) where NSGS has exactly zero; as the
//! candidates are the pairs within the alert distance, which grows with h, that count made the
//! coordination depend on h and on the solver (`notes/kneading.md` §2).
//!
//! Forces are the impulses of the last step divided by h (mean force over the step), using
//! the physical normal impulse `r_n = r̃_n − c` (cohesive pulls count as tension). Stresses are
//! in 2D (force per length), **compressive positive**.
//!
//! - Wall stresses of a box: `σ_x = ½ (F_left + F_right) / L_y`, `σ_y = ½ (F_bottom + F_top) / L_x`,
//!   with `F_w = −n_w · f_w` the outward-normal component of the force the discs exert on wall w
//!   and `L_x, L_y` the current box sides.
//! - Love–Weber: `σ = (1/A) Σ_c f_c ⊗ ℓ_c`, with `f_c` the force on side j of contact c and
//!   `ℓ_c` the branch vector from the centre of disc i to the centre of disc j, or, for a wall
//!   contact, to the contact point on the wall (`ℓ = (R_i + g) n`), both in the configuration
//!   at the start of the last step, where its CCP was assembled (so that the identity
//!   `A σ = Σ_walls f_c ⊗ x_c + Σ_p F_p ⊗ x_p` holds exactly, `tests/physics_stress.rs`). For a compressive contact
//!   `f_c ∥ n ∥ ℓ_c`, so `f_c·ℓ_c > 0`. In static equilibrium without body forces its trace part
//!   equals the wall stresses (both are the same boundary integral); with gravity or inertia
//!   they differ by the body-force and inertial terms.

use crate::engine::cohesion::is_open;
use crate::engine::contacts::Partner;
use crate::engine::world::World;
use ccp_solvers::N;

/// For each contact of the last step (in [`World::contacts`] order): does it transmit a force,
/// i.e. is its shifted normal impulse positive and the contact closed at the end of the step
/// (module docs)? Empty before the first step.
pub fn holding(w: &World) -> Vec<bool> {
    let ccp = w.last_problem();
    if ccp.len() != w.contacts.len() {
        // No step taken yet (or a world edited since): nothing holds.
        return vec![false; w.contacts.len()];
    }
    let r = w.last_impulses();
    let u = ccp.velocities(&r);
    (0..r.len())
        .map(|a| !is_open(r[a][N], ccp.diagonal_block(a)[N][N], u[a][N]))
        .collect()
}

/// Total linear momentum `Σ m v` of the free discs.
pub fn momentum(w: &World) -> [f64; 2] {
    let d = &w.discs;
    let mut p = [0.0; 2];
    for i in (0..d.len()).filter(|&i| !d.fixed[i]) {
        p[0] += d.mass(i) * d.vx[i];
        p[1] += d.mass(i) * d.vy[i];
    }
    p
}

/// Total angular momentum about the origin `Σ (x × m v + I ω)` of the free discs.
pub fn angular_momentum(w: &World) -> f64 {
    let d = &w.discs;
    (0..d.len())
        .filter(|&i| !d.fixed[i])
        .map(|i| d.mass(i) * (d.x[i] * d.vy[i] - d.y[i] * d.vx[i]) + d.inertia(i) * d.omega[i])
        .sum()
}

/// Wall stresses of the world's box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxStress {
    /// σ_x (force/length, compressive positive), from the left and right walls.
    pub sigma_x: f64,
    /// σ_y, from the bottom and top walls.
    pub sigma_y: f64,
    /// Current box width.
    pub lx: f64,
    /// Current box height.
    pub ly: f64,
    /// Outward normal forces on left, right, bottom, top (force, compressive positive).
    pub wall_normal_forces: [f64; 4],
}

/// σ_x, σ_y from the forces on the box walls during the last step (`None` without a box).
pub fn box_stress(w: &World) -> Option<BoxStress> {
    let b = w.box_walls?;
    let (x0, x1, y0, y1) = w.box_extent()?;
    let f = w.wall_forces();
    let out = |k: usize| -(w.walls[k].normal[0] * f[k][0] + w.walls[k].normal[1] * f[k][1]);
    let nf = [out(b.left), out(b.right), out(b.bottom), out(b.top)];
    let (lx, ly) = (x1 - x0, y1 - y0);
    Some(BoxStress {
        sigma_x: 0.5 * (nf[0] + nf[1]) / ly,
        sigma_y: 0.5 * (nf[2] + nf[3]) / lx,
        lx,
        ly,
        wall_normal_forces: nf,
    })
}

/// Love–Weber average stress `(1/area) Σ_c f_c ⊗ ℓ_c` (compressive positive), `s[a][b] = Σ f_a ℓ_b / A`.
pub fn love_weber_stress(w: &World, area: f64) -> [[f64; 2]; 2] {
    let mut s = [[0.0; 2]; 2];
    for c in &w.contacts {
        let p = c.impulse_on_j();
        let f = [p[0] / w.dt, p[1] / w.dt];
        // Branch vector in the configuration the step's CCP was assembled in (start of the
        // step): (R_i + R_j + g) n = x_j − x_i for discs, (R_i + g) n to the wall.
        let len = match c.partner {
            Partner::Disc(_) => c.arm_i + c.arm_j + c.gap,
            Partner::Wall(_) => c.arm_i + c.gap,
        };
        let l = [len * c.normal[0], len * c.normal[1]];
        for a in 0..2 {
            for b in 0..2 {
                s[a][b] += f[a] * l[b];
            }
        }
    }
    for row in &mut s {
        for x in row.iter_mut() {
            *x /= area;
        }
    }
    s
}

/// Contact counts of the last step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coordination {
    /// Disc–disc contacts transmitting an impulse ([`holding`]).
    pub disc_contacts: usize,
    /// Disc–wall contacts transmitting an impulse.
    pub wall_contacts: usize,
    /// Mean coordination number `z = 2 · disc_contacts / N_discs` (0 without discs).
    pub z: f64,
}

/// Coordination number: a contact counts when it holds ([`holding`]: in compression or in
/// cohesive tension).
pub fn coordination(w: &World) -> Coordination {
    coordination_of(w, &holding(w))
}

/// [`coordination`] from the [`holding`] flags already computed for `w` (one per contact).
pub fn coordination_of(w: &World, holds: &[bool]) -> Coordination {
    let (mut dc, mut wc) = (0, 0);
    for (c, &holds) in w.contacts.iter().zip(holds) {
        if holds {
            if c.is_wall() {
                wc += 1;
            } else {
                dc += 1;
            }
        }
    }
    let n = w.discs.len();
    Coordination {
        disc_contacts: dc,
        wall_contacts: wc,
        z: if n > 0 {
            2.0 * dc as f64 / n as f64
        } else {
            0.0
        },
    }
}
