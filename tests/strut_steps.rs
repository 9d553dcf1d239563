//! A straight strut between two walls driven together (issue 14, part 2;
//! `notes/decisions/0003-strut-steps.md`).
//!
//! Ten touching discs of radius 1 in a row between two walls that approach at speed V each.
//! With rigid walls the step has no solution: the row cannot shorten (lifting a disc shortens
//! it only at second order), so the walls' motion is inadmissible. NSGS runs into its cap with
//! impulses that keep growing and Clarabel declares the step infeasible. With compliant walls
//! (membrane stiffness k_w) the answer is defined: the row does not move and each wall is
//! indented by V h per step, so after n steps the wall force is `k_w V h n` for every solver
//! and tolerance.

use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::{Solver, SolverSpec, Status};
use kneader::engine::material::Material;
use kneader::engine::particles::DiscSpec;
use kneader::engine::walls::Wall;
use kneader::engine::world::World;
use kneader::knead::physics::STRUT_INDENT;
use kneader::knead::strut::{self, StrutWindow};

const N_DISCS: usize = 10;
const V: f64 = 0.5;
const H: f64 = 1e-3;
const FC: f64 = 1.0;

fn strut(wall_stiffness: f64) -> World {
    let mut w = World::new(H);
    w.material = Material {
        mu: 0.3,
        mu_roll: 0.2,
        cohesion: FC,
        cohesion_range: 1e-4,
    };
    w.wall_material = Material {
        mu: 0.0,
        mu_roll: 0.0,
        cohesion: FC,
        cohesion_range: 1e-4,
    };
    w.wall_stiffness = wall_stiffness;
    let len = 2.0 * N_DISCS as f64;
    w.add_wall(Wall::new([0.0, 0.0], [1.0, 0.0]).with_velocity([V, 0.0]));
    w.add_wall(Wall::new([len, 0.0], [-1.0, 0.0]).with_velocity([-V, 0.0]));
    for k in 0..N_DISCS {
        w.add_disc(DiscSpec::at(1.0 + 2.0 * k as f64, 5.0, 1.0));
    }
    w.validate().unwrap();
    w
}

fn nsgs(tol: f64) -> Box<dyn Solver> {
    Box::new(Nsgs::new(NsgsSettings {
        tol,
        max_iter: 20_000,
        ..NsgsSettings::default()
    }))
}

/// Force on the left wall (compressive positive) after each of `steps` steps, and the statuses.
fn wall_forces(k_w: f64, solver: &mut dyn Solver, steps: usize) -> Vec<(f64, Status)> {
    let mut w = strut(k_w);
    (0..steps)
        .map(|_| {
            let rep = w.step(solver).expect("the step is taken");
            (-w.wall_forces()[0][0], rep.info.status)
        })
        .collect()
}

#[test]
fn rigid_walls_give_no_answer() {
    let f = wall_forces(0.0, nsgs(1e-8).as_mut(), 1);
    assert_ne!(
        f[0].1,
        Status::Converged,
        "NSGS cannot converge on the strut"
    );
    let mut clarabel = SolverSpec::named("clarabel")
        .unwrap()
        .with_tol(1e-8)
        .build()
        .unwrap();
    let f = wall_forces(0.0, clarabel.as_mut(), 1);
    println!("rigid: clarabel status {}", f[0].1);
    assert_ne!(f[0].1, Status::Converged);
}

#[test]
fn compliant_walls_give_one_answer_for_every_solver_and_tolerance() {
    let k_w = 1e6 * FC; // indentation F_c/k_w = 1e-6 r under a force F_c
    let steps = 3;
    let runs: Vec<(String, Vec<(f64, Status)>)> = vec![
        (
            "nsgs tol 1e-6".into(),
            wall_forces(k_w, nsgs(1e-6).as_mut(), steps),
        ),
        (
            "nsgs tol 1e-7".into(),
            wall_forces(k_w, nsgs(1e-7).as_mut(), steps),
        ),
        (
            "clarabel tol 1e-8".into(),
            wall_forces(
                k_w,
                SolverSpec::named("clarabel")
                    .unwrap()
                    .with_tol(1e-8)
                    .build()
                    .unwrap()
                    .as_mut(),
                steps,
            ),
        ),
    ];
    for (name, f) in &runs {
        for (n, &(force, status)) in f.iter().enumerate() {
            let expect = k_w * V * H * (n + 1) as f64;
            println!(
                "{name}: step {}: wall force {force:.9e} (k_w V h n = {expect:.9e}), {status}",
                n + 1
            );
            assert!(
                (force - expect).abs() < 1e-3 * expect,
                "{name} step {}: {force} vs {expect}",
                n + 1
            );
        }
    }
}

/// Where the rigid step has an answer, the membrane keeps it: a column of five discs resting on
/// a compliant floor under gravity carries 5 m g, the floor indented by 5 m g/k_w, for the
/// default and a ten times stiffer membrane (the rigid limit: the force does not depend on k_w,
/// the indentation goes to 0 as 1/k_w).
#[test]
fn compliant_walls_keep_the_rigid_answer_where_there_is_one() {
    let m = std::f64::consts::PI;
    for k_w in [1e6, 1e7] {
        let mut w = World::new(H);
        w.gravity = [0.0, -1.0];
        w.wall_stiffness = k_w;
        w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]));
        for k in 0..5 {
            w.add_disc(DiscSpec::at(0.0, 1.0 + 2.0 * k as f64, 1.0));
        }
        let mut s = nsgs(1e-12);
        for k in 0..2000 {
            let rep = w.step(s.as_mut()).unwrap();
            assert_eq!(rep.info.status, Status::Converged, "k_w {k_w} step {k}");
        }
        let force = -w.wall_forces()[0][1];
        let indent = 1.0 - w.discs.y[0];
        println!(
            "k_w {k_w:e}: floor force {force:.12} (5 m g = {:.12}), indentation {indent:.6e} (5 m g/k_w = {:.6e})",
            5.0 * m,
            5.0 * m / k_w
        );
        assert!(
            (force - 5.0 * m).abs() < 1e-9 * 5.0 * m,
            "k_w {k_w}: {force}"
        );
        assert!(
            (indent - 5.0 * m / k_w).abs() < 1e-6 * 5.0 * m / k_w,
            "k_w {k_w}: indentation {indent}"
        );
        // The discs above stay in rigid contact with each other.
        for k in 1..5 {
            let gap = w.discs.y[k] - w.discs.y[k - 1] - 2.0;
            assert!(gap.abs() < 1e-12, "k_w {k_w}: gap {gap} under disc {k}");
        }
    }
}

/// Strut steps counted by the rule of `kneader::knead::strut` (the wall force averaged over
/// the window of `STRUT_WINDOW`) and by the first, single-step rule, over `steps` steps of `w`.
fn count_struts(
    mut w: World,
    solver: &mut dyn Solver,
    steps: usize,
    threshold: f64,
) -> (usize, usize, f64) {
    let mut window = StrutWindow::new(threshold, strut::window_steps(w.dt));
    let (mut windowed, mut single, mut max_force) = (0, 0, 0.0f64);
    for _ in 0..steps {
        let rep = w.step(solver).expect("the step is taken");
        assert_eq!(rep.info.status, Status::Converged);
        let f = strut::max_wall_force(&w);
        max_force = max_force.max(f);
        single += (f > threshold) as usize;
        windowed += window.push(f) as usize;
    }
    (windowed, single, max_force)
}

/// An impact is not a strut at any time step, a strut is one at every time step
/// (`notes/decisions/0003-strut-steps.md`, "An h-independent rule"). With the kneading's scales
/// (F_c = π/I_c² at I_c = 1e-3, k_w = 1e6 F_c, d = 1e-4, so the threshold is 10 F_c and the
/// membrane's period 2π√(m/k_w) ≈ 6e-6 is far below h) a touching disc (m = π) hits a
/// non-cohesive wall at v = 1000 and stops (restitution 0): the wall takes the impulse m v
/// within one step, a force m v/h = 2.5 F_c at h = 4e-4 and 25 F_c at h = 4e-5. The single-step
/// rule counts it at the smaller step only; the windowed rule at neither (m v/τ_s = 0.25 F_c).
/// The strut of ten discs counts at every step after the first window, for both time steps.
#[test]
fn the_strut_rule_does_not_depend_on_the_time_step() {
    let fc = std::f64::consts::PI / 1e-6;
    let k_w = 1e6 * fc;
    let threshold = STRUT_INDENT * k_w * 1e-4;
    let m = std::f64::consts::PI;
    let v = 1000.0;
    let duration = 1e-2;
    for h in [4e-4, 4e-5] {
        let mut w = World::new(h);
        w.wall_stiffness = k_w;
        w.add_wall(Wall::new([0.0, 0.0], [1.0, 0.0]));
        let mut d = DiscSpec::at(1.0, 0.0, 1.0);
        d.vx = -v;
        w.add_disc(d);
        w.validate().unwrap();
        let steps = (duration / h).round() as usize;
        let (windowed, single, fmax) = count_struts(w, nsgs(1e-10).as_mut(), steps, threshold);
        println!(
            "impact, h = {h:e}: largest wall force {:.4} F_c (m v/h = {:.4} F_c), single-step rule {single}, windowed {windowed}",
            fmax / fc,
            m * v / h / fc
        );
        assert!(
            (fmax - m * v / h).abs() < 1e-3 * fmax,
            "the impulse m v is taken within one step: {fmax}"
        );
        assert_eq!(
            single,
            usize::from(h < 1e-4),
            "the single-step rule counts the impact at the smaller step only"
        );
        assert_eq!(windowed, 0, "h = {h}: an impact is not a strut");
    }
    // The strut scene's own scales (F_c = 1, k_w = 1e6 F_c: threshold 10, force k_w V h n).
    let k_w = 1e6 * FC;
    let threshold = STRUT_INDENT * k_w * 1e-4;
    for h in [H, H / 10.0] {
        let mut w = strut(k_w);
        w.dt = h;
        let steps = 2 * strut::window_steps(h);
        let (windowed, single, fmax) = count_struts(w, nsgs(1e-6).as_mut(), steps, threshold);
        println!(
            "strut, h = {h:e}: largest wall force {fmax:.4}, single-step rule {single}, windowed {windowed}"
        );
        assert_eq!(
            single, steps,
            "h = {h}: every step of the strut is above the threshold"
        );
        assert!(
            windowed >= steps - strut::window_steps(h),
            "h = {h}: every step after the first window counts"
        );
    }
}
