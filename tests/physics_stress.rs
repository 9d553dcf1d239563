//! Stress observables: the Love–Weber tensor on a column under gravity (analytic), and the
//! identity that ties it to the wall forces during a dynamic compaction:
//! `A σ_LW = Σ_walls f_c ⊗ x_c + Σ_p F_p ⊗ x_p`, F_p the net contact force on disc p
//! (= m (v⁺ − v)/h − m g), x_c the contact point on the wall. In equilibrium without body forces
//! the second sum vanishes and σ_LW is the wall (boundary) stress.

#![allow(clippy::needless_range_loop)] // index loops over parallel SoA vectors read better here

use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use kneader::engine::contacts::Partner;
use kneader::engine::material::Material;
use kneader::engine::observables::{box_stress, love_weber_stress};
use kneader::engine::particles::DiscSpec;
use kneader::engine::walls::{BoxSpeeds, Wall};
use kneader::engine::world::World;
use std::f64::consts::PI;

#[test]
fn love_weber_of_a_column_is_400_m_g() {
    // 20 discs R = 1 stacked on a floor: contact k carries (20 − k) m g over a branch of 2,
    // the floor 20 m g over R = 1: Σ f_y ℓ_y = 2 m g · 190 + 20 m g = 400 m g.
    let mut w = World::new(1e-3);
    w.gravity = [0.0, -1.0];
    w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]));
    for k in 0..20 {
        w.add_disc(DiscSpec::at(0.0, 1.0 + 2.0 * k as f64, 1.0));
    }
    let mut s = Nsgs::new(NsgsSettings {
        tol: 1e-12,
        max_iter: 100_000,
        ..NsgsSettings::default()
    });
    for _ in 0..3 {
        w.step(&mut s).unwrap();
    }
    let sig = love_weber_stress(&w, 1.0);
    let mg = PI;
    assert!(
        (sig[1][1] - 400.0 * mg).abs() < 1e-9 * 400.0 * mg,
        "σ_yy A = {}",
        sig[1][1]
    );
    assert!(
        sig[0][0].abs() < 1e-12 && sig[0][1].abs() < 1e-12 && sig[1][0].abs() < 1e-12,
        "{sig:?}"
    );
}

#[test]
fn love_weber_equals_wall_term_plus_inertia_during_compaction() {
    let mut w = World::new(2e-3);
    w.material = Material {
        mu: 0.3,
        mu_roll: 0.2,
        cohesion: 1.0,
        cohesion_range: 1e-4,
    };
    w.wall_material = Material {
        mu: 0.0,
        mu_roll: 0.0,
        cohesion: 1.0,
        cohesion_range: 1e-4,
    };
    let (lx, ly) = (12.0, 14.0);
    w.add_box(
        0.0,
        lx,
        0.0,
        ly,
        BoxSpeeds {
            top: 0.5,
            right: 0.5,
            ..Default::default()
        },
    );
    for iy in 0..5 {
        for ix in 0..5 {
            let r = 0.8 + 0.04 * ((ix * 7 + iy * 3) % 5) as f64;
            w.add_disc(DiscSpec {
                vx: 0.1 * (ix as f64 - 2.0),
                ..DiscSpec::at(1.2 + 2.3 * ix as f64, 1.2 + 2.6 * iy as f64, r)
            });
        }
    }
    let mut s = Nsgs::new(NsgsSettings {
        tol: 1e-10,
        max_iter: 100_000,
        ..NsgsSettings::default()
    });
    let mut checked = 0;
    for k in 0..3000 {
        let v0: Vec<[f64; 2]> = (0..w.discs.len())
            .map(|i| [w.discs.vx[i], w.discs.vy[i]])
            .collect();
        let rep = w.step(&mut s).unwrap();
        if w.box_extent().unwrap().3 < 11.0 {
            w.set_box_speeds(BoxSpeeds::default());
        }
        let (x0, x1, y0, y1) = w.box_extent().unwrap();
        let area = (x1 - x0) * (y1 - y0);
        let sig = love_weber_stress(&w, area);
        // Right-hand side of the identity.
        let mut rhs = [[0.0; 2]; 2];
        // Round-off scale: the sum of the magnitudes of all terms (F_p = m Δv/h carries an
        // absolute error ~ ε m |v|/h).
        let mut scale = 0.0;
        let d = &w.discs;
        for i in 0..d.len() {
            let f = [
                d.mass(i) * (d.vx[i] - v0[i][0]) / w.dt,
                d.mass(i) * (d.vy[i] - v0[i][1]) / w.dt,
            ];
            let x = [d.x[i] - w.dt * d.vx[i], d.y[i] - w.dt * d.vy[i]]; // position at the step's start
            scale += d.mass(i) * (d.vx[i].hypot(d.vy[i]) + v0[i][0].hypot(v0[i][1])) / w.dt
                * x[0].hypot(x[1]);
            for a in 0..2 {
                for b in 0..2 {
                    rhs[a][b] += f[a] * x[b];
                }
            }
        }
        for c in &w.contacts {
            if let Partner::Wall(_) = c.partner {
                let p = c.impulse_on_j();
                let i = c.i as usize;
                let xs = [d.x[i] - w.dt * d.vx[i], d.y[i] - w.dt * d.vy[i]];
                let xc = [
                    xs[0] + (c.arm_i + c.gap) * c.normal[0],
                    xs[1] + (c.arm_i + c.gap) * c.normal[1],
                ];
                scale += p[0].hypot(p[1]) / w.dt * xc[0].hypot(xc[1]);
                for a in 0..2 {
                    for b in 0..2 {
                        rhs[a][b] += p[a] / w.dt * xc[b];
                    }
                }
            }
        }
        for a in 0..2 {
            for b in 0..2 {
                assert!(
                    (sig[a][b] * area - rhs[a][b]).abs() <= 1e-12 * scale,
                    "step {k}: σ_LW A [{a}][{b}] = {} vs {} (scale {scale:e})",
                    sig[a][b] * area,
                    rhs[a][b]
                );
            }
        }
        let bs = box_stress(&w).unwrap();
        let pair_loaded = w
            .contacts
            .iter()
            .any(|c| !c.is_wall() && c.physical_impulse()[0] > 0.0);
        if (bs.sigma_x > 0.0 || bs.sigma_y > 0.0) && pair_loaded && rep.contacts > 0 {
            checked += 1;
        }
    }
    assert!(
        checked > 100,
        "the walls must have been loaded ({checked} loaded steps)"
    );
}
