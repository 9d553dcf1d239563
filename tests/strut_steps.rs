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
