//! Physics pinned by analytic answers (issue 2, item 5): a disc resting on a floor, a disc on a
//! floor under tilted gravity in its three regimes (rest / rolling without slipping / sliding,
//! derived in `notes/formulation.md`), cohesive pull-off, a column of 20 discs, momentum
//! conservation of a free cluster, determinism.
//!
//! Moreau–Jean with exact impulses reproduces constant accelerations exactly (each step's
//! impulse is the constant force times h), so the tolerances are set by the solver tolerance
//! (1e-12 here) and round-off, not by the time discretisation, unless stated.

use ccp_solvers::nsgs::{Nsgs, NsgsSettings, Order};
use ccp_solvers::{N, R, Rows, Status, T};
use kneader::engine::cohesion::CohesionRule;
use kneader::engine::contacts::Partner;
use kneader::engine::material::Material;
use kneader::engine::observables::{angular_momentum, momentum};
use kneader::engine::particles::DiscSpec;
use kneader::engine::walls::Wall;
use kneader::engine::world::World;
use std::f64::consts::PI;

fn nsgs(tol: f64) -> Nsgs {
    Nsgs::new(NsgsSettings {
        tol,
        max_iter: 100_000,
        ..NsgsSettings::default()
    })
}

/// A disc of radius `r` resting on a floor y = 0, gravity of magnitude g tilted by `theta`
/// (the floor is fixed, gravity has a component g sin θ along +x).
fn tilted(theta: f64, mu: f64, mu_r: f64, r: f64) -> World {
    let mut w = World::new(1e-3);
    w.gravity = [theta.sin(), -theta.cos()];
    w.wall_material = Material {
        mu,
        mu_roll: mu_r,
        cohesion: 0.0,
        cohesion_range: 0.0,
    };
    w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]));
    w.add_disc(DiscSpec::at(0.0, r, r));
    w
}

#[test]
fn disc_resting_on_a_floor_carries_m_g_h_and_does_not_drift() {
    let mut w = World::new(1e-3);
    w.gravity = [0.0, -1.0];
    w.wall_material = Material {
        mu: 0.3,
        mu_roll: 0.2,
        cohesion: 0.0,
        cohesion_range: 0.0,
    };
    w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]));
    w.add_disc(DiscSpec::at(2.0, 1.0, 1.0));
    let mut s = nsgs(1e-12);
    let mgh = PI * 1.0 * 1e-3;
    for k in 0..1000 {
        let rep = w.step(&mut s).unwrap();
        assert_eq!(rep.info.status, Status::Converged, "step {k}");
        assert_eq!(w.contacts.len(), 1);
        let r = w.contacts[0].physical_impulse();
        assert!(
            (r[N] - mgh).abs() <= 1e-12 * mgh,
            "step {k}: r_n = {} vs m g h = {mgh}",
            r[N]
        );
        assert!(r[T].abs() < 1e-15 && r[R].abs() < 1e-15, "step {k}: {r:?}");
    }
    assert!((w.discs.y[0] - 1.0).abs() < 1e-13, "y = {}", w.discs.y[0]);
    assert!((w.discs.x[0] - 2.0).abs() < 1e-13, "x = {}", w.discs.x[0]);
    assert!(w.discs.vy[0].abs() < 1e-13 && w.discs.vx[0].abs() < 1e-13);
    // The floor carries m g (force on the wall points down).
    let f = w.wall_forces()[0];
    assert!((f[1] + PI).abs() < 1e-12 * PI, "{f:?}");
}

/// Run `steps` steps and return (x, vx, ω, last impulses).
fn run_tilted(w: &mut World, steps: usize) -> (f64, f64, f64, [f64; 3]) {
    let mut s = nsgs(1e-12);
    for k in 0..steps {
        let rep = w.step(&mut s).unwrap();
        assert_eq!(rep.info.status, Status::Converged, "step {k}");
        assert!(
            (w.discs.y[0] - w.discs.r[0]).abs() < 1e-12,
            "step {k}: lifted off, y = {}",
            w.discs.y[0]
        );
    }
    (
        w.discs.x[0],
        w.discs.vx[0],
        w.discs.omega[0],
        w.contacts[0].physical_impulse(),
    )
}

#[test]
fn tilted_floor_rest_regime() {
    // tan θ = 0.04 ≤ μ_R/R = 0.05 (and ≤ μ): the disc stays at rest, held by the rolling torque.
    let (mu, mu_r, r) = (0.3, 0.1, 2.0);
    let theta = 0.04f64.atan();
    let mut w = tilted(theta, mu, mu_r, r);
    let (x, vx, om, imp) = run_tilted(&mut w, 500);
    assert!(
        x.abs() < 1e-12 && vx.abs() < 1e-12 && om.abs() < 1e-12,
        "x {x} vx {vx} ω {om}"
    );
    let (m, h) = (PI * r * r, 1e-3);
    // Friction balances m g sin θ, rolling torque m g R sin θ (the floor tangent t = (1, 0) is
    // seen from the disc side: r_t is the impulse on the wall along t, i.e. +m g sin θ h).
    assert!((imp[N] - m * theta.cos() * h).abs() < 1e-12 * m * h);
    assert!(
        (imp[T].abs() - m * theta.sin() * h).abs() < 1e-12 * m * h,
        "{imp:?}"
    );
    assert!(
        (imp[R].abs() - m * r * theta.sin() * h).abs() < 1e-12 * m * h,
        "{imp:?}"
    );
}

#[test]
fn tilted_floor_rest_threshold_is_mu_r_over_r() {
    // Just below μ_R/R = 0.05 the disc rests, just above it rolls with a = (2/3) g (sin θ − 0.05 cos θ).
    let (mu, mu_r, r) = (0.3, 0.1, 2.0);
    let below = 0.049f64.atan();
    let (_, vx, _, _) = run_tilted(&mut tilted(below, mu, mu_r, r), 300);
    assert!(vx.abs() < 1e-12, "below threshold: vx = {vx}");
    let above = 0.051f64.atan();
    let (_, vx, _, _) = run_tilted(&mut tilted(above, mu, mu_r, r), 300);
    let a = 2.0 / 3.0 * (above.sin() - 0.05 * above.cos());
    assert!(
        (vx - a * 0.3).abs() < 1e-9 * a * 0.3,
        "above threshold: vx = {vx}, expected {}",
        a * 0.3
    );
}

#[test]
fn tilted_floor_rolling_regime() {
    // μ_R/R = 0.05 < tan θ = 0.5 ≤ 3μ − 2μ_R/R = 0.8: rolls without slipping.
    for (mu_r, tan) in [(0.1, 0.5), (0.0, 0.5), (0.1, 0.79)] {
        let (mu, r) = (0.3, 2.0);
        let theta = f64::atan(tan);
        let mut w = tilted(theta, mu, mu_r, r);
        let steps = 400;
        let (x, vx, om, imp) = run_tilted(&mut w, steps);
        let t = steps as f64 * 1e-3;
        let a = 2.0 / 3.0 * (theta.sin() - mu_r / r * theta.cos());
        assert!(
            (vx - a * t).abs() < 1e-9 * a * t,
            "μ_R {mu_r} tan {tan}: vx {vx} vs {}",
            a * t
        );
        assert!(
            (vx + r * om).abs() < 1e-9 * vx,
            "slip: vx {vx} Rω {}",
            r * om
        );
        // Symplectic Euler: x_k = a h² k(k+1)/2.
        let xk = a * 1e-6 * (steps * (steps + 1)) as f64 / 2.0;
        assert!((x - xk).abs() < 1e-9 * xk, "x {x} vs {xk}");
        let m = PI * r * r;
        assert!(
            (imp[R].abs() - mu_r * m * theta.cos() * 1e-3).abs() < 1e-12 * m,
            "rolling torque {imp:?}"
        );
        if mu_r == 0.0 {
            assert_eq!(w.contacts[0].law.rows, Rows::NT, "μ_R = 0: no rolling row");
        }
    }
}

#[test]
fn tilted_floor_sliding_regime() {
    // tan θ = 1 > 3μ − 2μ_R/R = 0.8: slides, a = g (sin θ − μ cos θ), spins up with
    // ω̇ = −2 g cos θ (μ − μ_R/R)/R.
    for mu_r in [0.1, 0.0] {
        let (mu, r) = (0.3, 2.0);
        let theta = f64::atan(1.0);
        let steps = 400;
        let (_, vx, om, imp) = run_tilted(&mut tilted(theta, mu, mu_r, r), steps);
        let t = steps as f64 * 1e-3;
        let a = theta.sin() - mu * theta.cos();
        let alpha = -2.0 * theta.cos() * (mu - mu_r / r) / r;
        assert!(
            (vx - a * t).abs() < 1e-9 * a * t,
            "μ_R {mu_r}: vx {vx} vs {}",
            a * t
        );
        assert!(
            (om - alpha * t).abs() < 1e-9 * (alpha * t).abs(),
            "μ_R {mu_r}: ω {om} vs {}",
            alpha * t
        );
        let m = PI * r * r;
        assert!(
            (imp[T].abs() - mu * imp[N]).abs() < 1e-12 * m,
            "on the Coulomb cone: {imp:?}"
        );
    }
    // μ < tan θ ≤ μ_R/R: slides without turning (the rolling torque holds the spin).
    let (mu, mu_r, r) = (0.1, 1.0, 2.0);
    let theta = f64::atan(0.3);
    let (_, vx, om, _) = run_tilted(&mut tilted(theta, mu, mu_r, r), 300);
    let a = theta.sin() - mu * theta.cos();
    assert!(
        (vx - a * 0.3).abs() < 1e-9 * a * 0.3,
        "vx {vx} vs {}",
        a * 0.3
    );
    assert!(om.abs() < 1e-12, "ω {om}");
}

/// Disc touching a cohesive floor, pulled up by a constant force f under the cohesion `rule`;
/// returns the final world. The reference trajectory below is that of the first version
/// (`c = F_c h` in every step that starts in range); the default law is checked here on the
/// force and energy barriers, and at every step size in `tests/cohesion_barrier.rs`.
fn pull_off(f: f64, steps: usize, h: f64, rule: CohesionRule) -> World {
    let mut w = World::new(h);
    w.cohesion.rule = rule;
    w.wall_material = Material {
        mu: 0.0,
        mu_roll: 0.0,
        cohesion: 1.0,
        cohesion_range: 1e-3,
    };
    w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]));
    w.add_disc(DiscSpec {
        fy: f,
        ..DiscSpec::at(0.0, 1.0, 1.0)
    });
    let mut s = nsgs(1e-12);
    for k in 0..steps {
        let rep = w.step(&mut s).unwrap();
        assert_eq!(rep.info.status, Status::Converged, "step {k}");
    }
    w
}

#[test]
fn cohesive_contact_holds_a_pull_below_f_c() {
    let h = 1e-3;
    for rule in [CohesionRule::StartOfStep, CohesionRule::default()] {
        let w = pull_off(0.9, 1000, h, rule);
        assert!(
            (w.discs.y[0] - 1.0).abs() < 1e-13,
            "{rule}: y = {}",
            w.discs.y[0]
        );
        // The contact is in tension: physical r_n = −f h.
        let r = w.contacts[0].physical_impulse();
        assert!((r[N] + 0.9 * h).abs() < 1e-13, "{rule}: r_n = {}", r[N]);
    }
}

#[test]
fn cohesive_contact_breaks_under_a_pull_above_f_c_paying_f_c_d() {
    let (h, steps, f, fc, d) = (1e-4, 10_000, 1.1, 1.0, 1e-3);
    let w = pull_off(f, steps, h, CohesionRule::StartOfStep);
    let m = PI;
    // Reference: the same 1D motion, cohesion F_c acting in steps that start with gap ≤ d.
    let (mut y, mut v) = (0.0f64, 0.0f64);
    for _ in 0..steps {
        let pull = if y <= d { fc } else { 0.0 };
        v += h * (f - pull) / m;
        y += h * v;
    }
    let gap = w.discs.y[0] - 1.0;
    assert!(gap > 10.0 * d, "the disc left: gap {gap}");
    assert!(
        (gap - y).abs() < 1e-12 && (w.discs.vy[0] - v).abs() < 1e-12,
        "gap {gap} vs {y}, v {} vs {v}",
        w.discs.vy[0]
    );
    // Energy barrier: ½ m v² = f·Δy − F_c·d up to the time discretisation
    // (≈ f² T h / 2m ≈ 2e-5 here), far below the barrier F_c d = 1e-3 itself.
    let ke = 0.5 * m * w.discs.vy[0].powi(2);
    let expected = f * gap - fc * d;
    assert!(
        (ke - expected).abs() < 0.1 * fc * d,
        "KE {ke} vs f Δy − F_c d = {expected}"
    );
    // The default law pays the same barrier (its trajectory differs from the reference only in
    // the steps that leave the range).
    let w = pull_off(f, steps, h, CohesionRule::default());
    let gap = w.discs.y[0] - 1.0;
    assert!(gap > 10.0 * d, "default law: the disc left: gap {gap}");
    let ke = 0.5 * m * w.discs.vy[0].powi(2);
    let expected = f * gap - fc * d;
    assert!(
        (ke - expected).abs() < 0.1 * fc * d,
        "default law: KE {ke} vs f Δy − F_c d = {expected}"
    );
}

#[test]
fn column_of_twenty_discs_floor_carries_twenty_m_g() {
    let mut w = World::new(1e-3);
    w.gravity = [0.0, -1.0];
    w.material = Material {
        mu: 0.3,
        mu_roll: 0.1,
        cohesion: 0.0,
        cohesion_range: 0.0,
    };
    w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]));
    for k in 0..20 {
        w.add_disc(DiscSpec::at(0.0, 1.0 + 2.0 * k as f64, 1.0));
    }
    let mut s = nsgs(1e-12);
    let mg = PI;
    for k in 0..200 {
        let rep = w.step(&mut s).unwrap();
        assert_eq!(rep.info.status, Status::Converged, "step {k}");
        assert_eq!(rep.contacts, 20, "19 disc–disc + 1 floor");
        let f = w.wall_forces()[0];
        assert!(
            (f[1] + 20.0 * mg).abs() < 1e-9 * 20.0 * mg,
            "step {k}: floor force {f:?}"
        );
        // Contact between discs k and k+1 carries the 19 − k discs above.
        for c in &w.contacts {
            if let Partner::Disc(j) = c.partner {
                let above = 20 - j as usize;
                let rn = c.physical_impulse()[N];
                assert!(
                    (rn - above as f64 * mg * 1e-3).abs() < 1e-9 * 20.0 * mg * 1e-3,
                    "step {k}: contact {}-{j}: {rn}",
                    c.i
                );
            }
        }
    }
    for k in 0..20 {
        assert!(
            (w.discs.y[k] - (1.0 + 2.0 * k as f64)).abs() < 1e-10,
            "disc {k} drifted to {}",
            w.discs.y[k]
        );
    }
}

/// A cloud of discs moving towards its centre, no walls, no gravity.
fn cluster(material: Material) -> World {
    let mut w = World::new(1e-3);
    w.material = material;
    let mut k = 0u64;
    for iy in 0..6 {
        for ix in 0..6 {
            k = k
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let jitter = (k >> 11) as f64 / (1u64 << 53) as f64;
            let (x, y) = (
                2.3 * ix as f64 + 0.1 * jitter,
                2.3 * iy as f64 - 0.1 * jitter,
            );
            let (cx, cy) = (x - 5.75, y - 5.75);
            w.add_disc(DiscSpec {
                vx: -0.6 * cx + 0.3 * jitter,
                vy: -0.6 * cy,
                omega: 2.0 * (jitter - 0.5),
                ..DiscSpec::at(x, y, 0.8 + 0.2 * jitter)
            });
        }
    }
    w
}

#[test]
fn free_cluster_conserves_linear_momentum() {
    let mat = Material {
        mu: 0.4,
        mu_roll: 0.1,
        cohesion: 0.5,
        cohesion_range: 0.01,
    };
    let mut w = cluster(mat);
    let p0 = momentum(&w);
    let scale: f64 = (0..w.discs.len())
        .map(|i| w.discs.mass(i) * w.discs.vx[i].hypot(w.discs.vy[i]))
        .sum();
    let mut s = nsgs(1e-10);
    let mut loaded = 0;
    for k in 0..1500 {
        w.step(&mut s).unwrap();
        loaded += w.contacts.iter().filter(|c| c.impulse[N] > 0.0).count();
        let p = momentum(&w);
        assert!(
            (p[0] - p0[0]).abs() < 1e-12 * scale && (p[1] - p0[1]).abs() < 1e-12 * scale,
            "step {k}: {p:?} vs {p0:?}"
        );
    }
    assert!(
        loaded > 1000,
        "the discs must actually collide ({loaded} loaded contact-steps)"
    );
}

#[test]
fn free_frictionless_cluster_conserves_angular_momentum() {
    // Central (normal) impulses and x += h v⁺ conserve Σ x × m v + I ω exactly.
    let mat = Material {
        mu: 0.0,
        mu_roll: 0.0,
        cohesion: 0.5,
        cohesion_range: 0.01,
    };
    let mut w = cluster(mat);
    let l0 = angular_momentum(&w);
    let scale: f64 = (0..w.discs.len())
        .map(|i| {
            w.discs.mass(i)
                * (w.discs.x[i].hypot(w.discs.y[i]) + 1.0)
                * w.discs.vx[i].hypot(w.discs.vy[i])
        })
        .sum();
    let mut s = nsgs(1e-10);
    let mut loaded = 0;
    for k in 0..1500 {
        w.step(&mut s).unwrap();
        loaded += w.contacts.iter().filter(|c| c.impulse[N] > 0.0).count();
        let l = angular_momentum(&w);
        assert!((l - l0).abs() < 1e-12 * scale, "step {k}: L {l} vs {l0}");
    }
    assert!(
        loaded > 1000,
        "the discs must actually collide ({loaded} loaded contact-steps)"
    );
}

fn run_for_determinism() -> (World, Vec<(u64, usize, usize, u64)>) {
    let mut w = kneader::scene::dense_packing(150, 5);
    w.walls[1].velocity = [0.2, 0.0]; // the left wall pushes in
    let mut s = Nsgs::new(NsgsSettings {
        tol: 1e-8,
        max_iter: 2000,
        order: Order::Random { seed: 9 },
        ..NsgsSettings::default()
    });
    let mut log = Vec::new();
    for _ in 0..100 {
        let rep = w.step(&mut s).unwrap();
        log.push((
            rep.step,
            rep.contacts,
            rep.info.iterations,
            rep.residuals.exact.to_bits(),
        ));
    }
    (w, log)
}

#[test]
fn two_runs_give_identical_bits() {
    let (a, la) = run_for_determinism();
    let (b, lb) = run_for_determinism();
    assert_eq!(la, lb);
    let bits = |w: &World| -> Vec<u64> {
        let d = &w.discs;
        [&d.x, &d.y, &d.theta, &d.vx, &d.vy, &d.omega]
            .iter()
            .flat_map(|v| v.iter().map(|x| x.to_bits()))
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    let imp = |w: &World| -> Vec<u64> {
        w.contacts
            .iter()
            .flat_map(|c| c.impulse.map(f64::to_bits))
            .collect()
    };
    assert_eq!(imp(&a), imp(&b));
    // The scene is not trivial: discs moved and contacts carried impulses.
    assert!(a.contacts.iter().filter(|c| c.impulse[N] > 0.0).count() > 100);
}
