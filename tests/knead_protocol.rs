//! Kneading protocol: constant volume to rounding, exact wall kinematics, stress signs,
//! Love–Weber = wall stress in a quasi-static state, determinism.

use ccp_solvers::SolverSpec;
use kneader::engine::world::World;
use kneader::knead::observe::series_csv;
use kneader::knead::{
    Compaction, CompactionSettings, GuardSettings, KneadPhysics, KneadSettings, KneadSignal, State,
    StrainMeasure, compact_sample, knead, steps_per_period,
};
use kneader::prepare::dla::{DlaParams, grow};
use kneader::prepare::{Radii, Sample};

/// A small DLA cluster (polydisperse radii in [0.9, 1.1]) compacted biaxially to ν = 0.42.
fn compacted_dla(n: usize, seed: u64, physics: &KneadPhysics, dt: f64) -> World {
    let sample: Sample = grow(
        &DlaParams {
            radii: Radii::Uniform { min: 0.9, max: 1.1 },
            ..DlaParams::new(n)
        },
        seed,
    )
    .unwrap();
    let settings = CompactionSettings {
        mode: Compaction::Biaxial,
        nu: 0.42,
        dt,
        every: 5,
        solver: SolverSpec::named("nsgs").unwrap().with_tol(1e-4),
        physics: *physics,
        period: 1.44,
    };
    compact_sample(&sample, &settings, |_| {}).unwrap().world
}

fn settings(physics: KneadPhysics, dt: f64, periods: usize, tol: f64) -> KneadSettings {
    let signal = KneadSignal::new(0.36, StrainMeasure::Natural).unwrap();
    KneadSettings {
        signal,
        periods,
        steps_per_period: steps_per_period(signal.period(), dt, 5).unwrap(),
        every: 5,
        solver: SolverSpec::named("nsgs").unwrap().with_tol(tol),
        physics,
        snapshot_periods: vec![1],
        guard: Some(GuardSettings::default()),
    }
}

#[test]
fn constant_volume_holds_to_rounding_and_walls_follow_the_signal() {
    let physics = KneadPhysics::default();
    let mut w = compacted_dla(40, 3, &physics, 2e-3);
    let (x0, x1, y0, y1) = w.box_extent().unwrap();
    let area0 = (x1 - x0) * (y1 - y0);
    let s = settings(physics, 2e-3, 1, 1e-3);
    let out = knead(&mut w, &s, |_| {}).unwrap();
    // The square DLA box starts a quarter period early.
    assert!(
        (out.t_start + 0.36).abs() < 1e-12,
        "t_start {}",
        out.t_start
    );
    for r in &out.rows {
        assert!(
            r.area_rel_err <= 4.0 * f64::EPSILON,
            "area error {} at t = {}",
            r.area_rel_err,
            r.t
        );
    }
    let (a, b, c, d) = w.box_extent().unwrap();
    assert!((((b - a) * (d - c)) - area0).abs() / area0 <= 4.0 * f64::EPSILON);
    // After one full period the box is back at its t = 0 shape, L_x/L_y = e^{2A}.
    let (lx, ly) = s.signal.lengths(out.l0, 1.44);
    assert!(
        ((b - a) - lx).abs() <= 4.0 * f64::EPSILON * lx
            && ((d - c) - ly).abs() <= 4.0 * f64::EPSILON * ly
    );
    assert!(((b - a) / (d - c)).ln() / 2.0 - 0.36 < 1e-12);
    // The centre did not move.
    assert!(
        (0.5 * (a + b) - 0.5 * (x0 + x1)).abs() < 1e-12
            && (0.5 * (c + d) - 0.5 * (y0 + y1)).abs() < 1e-12
    );
}

#[test]
fn stresses_are_positive_in_compression() {
    // During the first quarter after t = 0, x is compressed: σ_x must be compressive (> 0) on
    // average and exceed σ_y, the stress along the expanding direction.
    let physics = KneadPhysics::default();
    let mut w = compacted_dla(60, 5, &physics, 2e-3);
    let s = settings(physics, 2e-3, 1, 1e-3);
    let out = knead(&mut w, &s, |_| {}).unwrap();
    let q: Vec<_> = out
        .rows
        .iter()
        .filter(|r| r.t > 0.05 && r.t < 0.36)
        .collect();
    let mx = q.iter().map(|r| r.sigma_x).sum::<f64>() / q.len() as f64;
    let my = q.iter().map(|r| r.sigma_y).sum::<f64>() / q.len() as f64;
    assert!(
        mx > 0.0 && mx > 3.0 * my.abs(),
        "sigma_x {mx} sigma_y {my} while x is compressed"
    );
    // And in the quarter before t = 0 y was compressed (x expanding from the square).
    let q: Vec<_> = out
        .rows
        .iter()
        .filter(|r| r.t > -0.3 && r.t < 0.0)
        .collect();
    let my = q.iter().map(|r| r.sigma_y).sum::<f64>() / q.len() as f64;
    assert!(my > 0.0, "sigma_y {my} while y is compressed");
}

#[test]
fn love_weber_equals_wall_stress_in_a_quasi_static_state() {
    // At a small rate number the inertial term of the stress balance is negligible: the
    // Love–Weber average of the contact forces must equal the wall stress (both are the same
    // boundary integral in equilibrium) within 1 %, block by block where the stress is
    // significant, and on average.
    let physics = KneadPhysics {
        ic: 1e-4,
        ..Default::default()
    };
    let mut w = compacted_dla(40, 7, &physics, 2e-3);
    let mut s = settings(physics, 2e-3, 1, 1e-4);
    s.periods = 1;
    let out = knead(&mut w, &s, |_| {}).unwrap();
    let scale = out
        .rows
        .iter()
        .map(|r| r.sigma_x.abs().max(r.sigma_y.abs()))
        .fold(0.0, f64::max);
    assert!(scale > 0.0);
    let (mut sw, mut sl) = (0.0, 0.0);
    let mut checked = 0;
    for r in &out.rows {
        sw += r.sigma_x + r.sigma_y;
        sl += r.lw_xx + r.lw_yy;
        for (wall, lw) in [(r.sigma_x, r.lw_xx), (r.sigma_y, r.lw_yy)] {
            if wall.abs() > 0.2 * scale {
                checked += 1;
                assert!(
                    (lw - wall).abs() <= 0.01 * wall.abs(),
                    "t = {}: Love-Weber {lw} vs wall {wall}",
                    r.t
                );
            }
        }
        // Frictionless walls carry no shear; the Love–Weber tensor is symmetric up to inertia.
        assert!(
            (r.lw_xy - r.lw_yx).abs() <= 0.01 * scale,
            "asymmetric Love-Weber tensor at t = {}",
            r.t
        );
    }
    assert!(
        checked >= 5,
        "only {checked} blocks with significant stress"
    );
    assert!(
        (sl - sw).abs() <= 0.01 * sw.abs(),
        "mean trace: Love-Weber {sl} vs wall {sw}"
    );
}

#[test]
fn a_short_kneading_run_is_deterministic() {
    let physics = KneadPhysics::default();
    let run = || {
        let mut w = compacted_dla(30, 11, &physics, 2e-3);
        let out = knead(&mut w, &settings(physics, 2e-3, 1, 1e-3), |_| {}).unwrap();
        (
            series_csv(&out.rows),
            State::of_world(&w).unwrap().state_csv(),
        )
    };
    let (a, sa) = run();
    let (b, sb) = run();
    assert!(a == b, "series differ between identical runs");
    assert!(sa == sb, "final states differ between identical runs");
}

#[test]
fn a_box_outside_the_kneading_range_is_refused() {
    let physics = KneadPhysics::default();
    let mut w = World::new(1e-3);
    w.material = physics.disc_material();
    w.add_disc(kneader::engine::particles::DiscSpec::at(5.0, 2.0, 1.0));
    w.add_disc(kneader::engine::particles::DiscSpec::at(8.0, 2.0, 1.0));
    // L_x/L_y = 20/4: ε_0 = ln(5)/2 ≈ 0.80 > A = 0.36.
    w.add_box(0.0, 20.0, 0.0, 4.0, Default::default());
    let e = knead(&mut w, &settings(physics, 2e-3, 1, 1e-3), |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("outside the kneading range"), "{e}");
}
