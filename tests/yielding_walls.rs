//! Yielding walls bound the strut (issue 14, part 2; `notes/decisions/0004-yielding-walls.md`).
//!
//! The strut of `tests/strut_steps.rs`: ten touching discs of radius 1 in a row between two
//! walls that approach at V = 0.5 each, h = 1e-3. With membrane walls (k_w) that yield at F_y
//! the answer is defined and bounded: the row does not move, each wall contact is indented
//! elastically by `V h n` while `k_w V h n ≤ F_y`, then carries exactly F_y while the wall
//! gives way plastically by `V h` per step (the dent). The same for NSGS and Clarabel at two
//! tolerances, and for Newton. When the walls turn back, the wall unloads elastically within a step and does
//! not push the discs out: the dent is plastic.

mod common;
use common::{kneader_err, kneader_ok, scratch};

use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::{Solver, SolverSpec, Status};
use kneader::engine::contacts::Partner;
use kneader::engine::material::Material;
use kneader::engine::particles::DiscSpec;
use kneader::engine::walls::Wall;
use kneader::engine::world::World;

const N_DISCS: usize = 10;
const V: f64 = 0.5;
const H: f64 = 1e-3;
const FC: f64 = 1.0;
/// Membrane stiffness: one step of the walls' approach, V h = 5e-4, is 500 F_c.
const K_W: f64 = 1e6;
/// Yield force: reached within the fourth step (three elastic steps of 500 F_c). Not a
/// multiple of 500: a step that ends exactly at the yield force is degenerate (at the cap with
/// zero penetration), where Clarabel's fixed point stalls at 1.4e-6 (measured with 2000).
const F_Y: f64 = 1750.0;

/// The strut; `wall_mu` the walls' friction (Newton takes caps on frictionless contacts only,
/// the kneading walls' law).
fn strut_with(wall_stiffness: f64, wall_yield: f64, wall_mu: f64) -> World {
    let mut w = World::new(H);
    w.material = Material {
        mu: 0.3,
        mu_roll: 0.2,
        cohesion: FC,
        cohesion_range: 1e-4,
    };
    w.wall_material = Material {
        mu: wall_mu,
        mu_roll: 0.0,
        cohesion: FC,
        cohesion_range: 1e-4,
    };
    w.wall_stiffness = wall_stiffness;
    w.wall_yield = wall_yield;
    let len = 2.0 * N_DISCS as f64;
    w.add_wall(Wall::new([0.0, 0.0], [1.0, 0.0]).with_velocity([V, 0.0]));
    w.add_wall(Wall::new([len, 0.0], [-1.0, 0.0]).with_velocity([-V, 0.0]));
    for k in 0..N_DISCS {
        w.add_disc(DiscSpec::at(1.0 + 2.0 * k as f64, 5.0, 1.0));
    }
    w.validate().unwrap();
    w
}

/// The strut with frictional walls (μ = 0.3).
fn strut(wall_stiffness: f64, wall_yield: f64) -> World {
    strut_with(wall_stiffness, wall_yield, 0.3)
}

fn nsgs(tol: f64) -> Box<dyn Solver> {
    Box::new(Nsgs::new(NsgsSettings {
        tol,
        max_iter: 20_000,
        ..NsgsSettings::default()
    }))
}

fn newton(tol: f64) -> Box<dyn Solver> {
    SolverSpec::named("newton")
        .unwrap()
        .with_tol(tol)
        .build()
        .unwrap()
}

fn clarabel(tol: f64) -> Box<dyn Solver> {
    SolverSpec::named("clarabel")
        .unwrap()
        .with_tol(tol)
        .build()
        .unwrap()
}

/// The 8th step of the strut with frictionless walls (in the plastic range), as a problem with
/// its contacts.
fn plastic_step() -> (ccp_solvers::Ccp, Vec<kneader::engine::contacts::Contact>) {
    let mut w = strut_with(K_W, F_Y, 0.0);
    let mut solver = nsgs(1e-8);
    for _ in 0..7 {
        w.step(solver.as_mut()).unwrap();
    }
    w.next_problem()
}

/// Dent of the contact of disc `i` with wall `wall` (0 without one).
fn dent(w: &World, i: u32, wall: u32) -> f64 {
    w.contacts
        .iter()
        .find(|c| c.i == i && c.partner == Partner::Wall(wall))
        .map_or(0.0, |c| c.dent)
}

/// Largest disc–disc overlap of the current positions.
fn disc_overlap(w: &World) -> f64 {
    let d = &w.discs;
    let mut worst = 0.0f64;
    for i in 0..d.len() {
        for j in i + 1..d.len() {
            let g = (d.x[j] - d.x[i]).hypot(d.y[j] - d.y[i]) - d.r[i] - d.r[j];
            worst = worst.max(-g);
        }
    }
    worst
}

#[test]
fn yielding_walls_bound_the_strut_for_every_solver_and_tolerance() {
    let steps = 12;
    let solvers: Vec<(&str, Box<dyn Solver>)> = vec![
        ("nsgs tol 1e-6", nsgs(1e-6)),
        ("nsgs tol 1e-7", nsgs(1e-7)),
        ("clarabel tol 1e-8", clarabel(1e-8)),
        ("newton tol 1e-10", newton(1e-10)),
    ];
    for (name, mut solver) in solvers {
        let mut w = if name.starts_with("newton") {
            strut_with(K_W, F_Y, 0.0)
        } else {
            strut(K_W, F_Y)
        };
        for n in 1..=steps {
            let rep = w.step(solver.as_mut()).expect("the step is taken");
            assert_eq!(rep.info.status, Status::Converged, "{name} step {n}");
            let force = -w.wall_forces()[0][0];
            let elastic = K_W * V * H * n as f64;
            let expect = elastic.min(F_Y);
            let expect_dent = (V * H * n as f64 - F_Y / K_W).max(0.0);
            let d = dent(&w, 0, 0);
            println!(
                "{name}: step {n}: wall force {force:.9e} (min(k_w V h n, F_y) = {expect:.3e}), \
                 dent {d:.6e} (expected {expect_dent:.6e})"
            );
            assert!(
                (force - expect).abs() < 1e-3 * expect,
                "{name} step {n}: force {force} vs {expect}"
            );
            assert!(
                (d - expect_dent).abs() < 1e-3 * V * H,
                "{name} step {n}: dent {d} vs {expect_dent}"
            );
            assert!(
                (dent(&w, (N_DISCS - 1) as u32, 1) - d).abs() < 1e-3 * V * H,
                "{name} step {n}: the two walls yield alike"
            );
        }
        // The row has not moved, and no disc passes into another.
        for k in 0..N_DISCS {
            assert!(
                (w.discs.x[k] - (1.0 + 2.0 * k as f64)).abs() < 1e-6,
                "{name}"
            );
        }
        assert!(
            disc_overlap(&w) < 1e-9,
            "{name}: overlap {}",
            disc_overlap(&w)
        );
    }
}

#[test]
fn rigid_yielding_walls_carry_the_yield_force_from_the_first_step() {
    // Without a membrane the walls are rigid below F_y: the strut step, which has no answer
    // with rigid walls (tests/strut_steps.rs), carries F_y and the wall gives way by V h.
    // Newton meets an infeasible inner problem first (no contact at its cap yet), and its
    // outer active set puts the pushed-in wall contacts at their caps.
    for (name, mut solver) in [("nsgs", nsgs(1e-8)), ("newton", newton(1e-10))] {
        let mut w = strut_with(0.0, F_Y, 0.0);
        for n in 1..=5 {
            let rep = w.step(solver.as_mut()).unwrap();
            assert_eq!(
                rep.info.status,
                Status::Converged,
                "{name}: {}",
                rep.info.detail
            );
            let force = -w.wall_forces()[0][0];
            assert!((force - F_Y).abs() < 1e-6 * F_Y, "{name} step {n}: {force}");
            let d = dent(&w, 0, 0);
            assert!(
                (d - V * H * n as f64).abs() < 1e-9,
                "{name} step {n}: dent {d}"
            );
        }
    }
}

#[test]
fn the_dent_is_plastic_a_retreating_wall_unloads_and_does_not_push() {
    // Compress into the plastic range, then reverse the walls: the force falls from F_y by
    // k_w V h per step (the elastic indentation F_y/k_w is given back at the walls' speed),
    // then the contact opens, pulling at most F_c (cohesion). The wall never pushes the discs
    // out (no disc moves faster than the walls), as an elastic wall storing the whole
    // indentation would.
    // Newton's outer active set releases the contacts at the cap when they unload.
    for (name, mut solver, wall_mu) in [("nsgs", nsgs(1e-8), 0.3), ("newton", newton(1e-10), 0.0)] {
        let mut w = strut_with(K_W, F_Y, wall_mu);
        for _ in 0..10 {
            w.step(solver.as_mut()).unwrap();
        }
        let dent_before = dent(&w, 0, 0);
        assert!(dent_before > 1e-3, "dent {dent_before}");
        w.walls[0].velocity = [-V, 0.0];
        w.walls[1].velocity = [V, 0.0];
        let mut forces = Vec::new();
        for _ in 0..20 {
            w.step(solver.as_mut()).unwrap();
            forces.push(-w.wall_forces()[0][0]);
            let vmax = (0..N_DISCS)
                .map(|k| w.discs.vx[k].abs())
                .fold(0.0, f64::max);
            assert!(
                vmax <= V * (1.0 + 1e-6),
                "{name}: discs pushed out: v = {vmax}"
            );
        }
        println!("{name}: forces after reversal: {forces:?}");
        // Elastic unloading: F_y − k_w V h per step, then open (at most the cohesive pull F_c).
        for (n, f) in forces.iter().enumerate() {
            let expect = F_Y - K_W * V * H * (n + 1) as f64;
            if expect > FC {
                assert!(
                    (f - expect).abs() < 1e-3 * F_Y,
                    "{name} step {n}: {f} vs {expect}"
                );
            } else {
                assert!(*f <= FC * (1.0 + 1e-9), "{name} step {n}: pushes with {f}");
            }
        }
    }
}

#[test]
fn a_yielding_step_is_the_same_in_every_form_file_and_solver() {
    // The 8th strut step (in the plastic range) as a problem: NSGS, Clarabel's primal and dual
    // forms, Newton (body and face form), the Delassus form, and the problem read back from a
    // native file all give the wall impulses at the cap; Siconos files cannot hold a cap and
    // refuse it by name. Frictionless walls, as in kneading (Newton's caps need them).
    let (p, contacts) = plastic_step();
    let walls: Vec<usize> = (0..contacts.len())
        .filter(|&a| contacts[a].is_wall())
        .collect();
    assert_eq!(walls.len(), 2);
    assert!(walls.iter().all(|&a| p.laws[a].is_capped()));
    let mut file = Vec::new();
    ccp_solvers::io::write_native(&mut file, &p, &Default::default()).unwrap();
    let (back, _) = ccp_solvers::io::read_native(&file[..]).unwrap();
    assert_eq!(back, p, "native round trip");
    let e = ccp_solvers::io::write_siconos(Vec::new(), &p, ccp_solvers::io::Storage::SparseBlock)
        .unwrap_err()
        .to_string();
    assert!(e.contains("normal-impulse cap"), "{e}");
    let d = p.to_delassus();
    for (name, problem, spec) in [
        ("nsgs", &p, "nsgs"),
        ("clarabel primal", &p, "clarabel"),
        ("clarabel dual", &p, "clarabel-dual"),
        ("newton", &p, "newton"),
        ("newton-face", &p, "newton-face"),
        ("nsgs, Delassus form", &d, "nsgs"),
        ("clarabel, Delassus form", &d, "clarabel"),
    ] {
        let spec: SolverSpec = spec.parse().unwrap();
        let mut s = spec.with_tol(1e-9).build().unwrap();
        let mut r = vec![[0.0; 3]; problem.len()];
        let info = s.solve(problem, &mut r).unwrap();
        assert_eq!(info.status, Status::Converged, "{name}: {}", info.detail);
        // The walls yield in this step (u_n < 0 at the cap): that penetration is allowed by
        // the law, so the shared residual's penetration velocity (what the overlap guard
        // reads) leaves it out for every solver, interior-point ones included.
        let res = ccp_solvers::residuals(problem, &r);
        assert!(
            res.max_penetration_velocity < 1e-6,
            "{name}: penetration velocity {}",
            res.max_penetration_velocity
        );
        for &a in &walls {
            let f = (r[a][0] - p.laws[a].cohesion) / H;
            println!("{name}: wall contact {a}: force {f:.9e}");
            assert!((f - F_Y).abs() < 1e-6 * F_Y, "{name}: {f}");
        }
    }
}

#[test]
fn newton_refuses_the_caps_it_does_not_take_by_name() {
    // Caps in the Delassus form, and on a contact with friction rows.
    let (p, _) = plastic_step();
    let mut newton = newton(1e-10);
    let mut r = vec![[0.0; 3]; p.len()];
    let e = newton
        .solve(&p.to_delassus(), &mut r)
        .unwrap_err()
        .to_string();
    assert!(e.contains("Delassus form") && !e.contains('\n'), "{e}");
    let mut q = p.clone();
    let a = (0..q.len()).find(|&a| q.laws[a].is_capped()).unwrap();
    q.laws[a] = ccp_solvers::ContactLaw {
        cap: q.laws[a].cap,
        ..ccp_solvers::ContactLaw::new(0.3, 0.0, q.laws[a].cohesion)
    };
    let e = newton.solve(&q, &mut r).unwrap_err().to_string();
    assert!(e.contains("friction or rolling rows"), "{e}");
}

#[test]
fn the_cli_records_reports_forwards_and_refuses_yielding_walls() {
    let d = scratch("wall-yield-cli");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    // A negative force is refused before anything runs.
    let err = kneader_err(&[
        "experiment",
        "--preset",
        "tiny",
        "--wall-yield=-1",
        "--out",
        o,
    ]);
    assert!(err.contains("wall yield force = -1"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists(), "nothing written for refused input");
    // Recorded only when given, reported in summary.md, part of the settings on resume.
    kneader_ok(&[
        "experiment",
        "--preset",
        "tiny",
        "--wall-yield",
        "50",
        "--threads",
        "1",
        "--quiet",
        "--out",
        o,
    ]);
    let toml = std::fs::read_to_string(out.join("experiment.toml")).unwrap();
    assert!(toml.contains("wall_yield = 50"), "{toml}");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.contains("- yielding walls: a wall contact carries at most 50 F_c"),
        "{summary}"
    );
    let err = kneader_err(&["experiment", "--preset", "tiny", "--out", o]);
    assert!(err.contains("wall_yield: 50"), "{err}");
    // `record --init` records the caps of the wall contacts.
    let run = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .min()
        .unwrap();
    let rec = d.join("rec");
    kneader_ok(&[
        "record",
        "--init",
        run.join("compacted").to_str().unwrap(),
        "--steps",
        "2",
        "--every",
        "1",
        "--wall-yield",
        "50",
        "--out",
        rec.to_str().unwrap(),
    ]);
    let index = std::fs::read_to_string(rec.join("index.csv")).unwrap();
    assert!(index.contains("wall_yield=50"), "{index}");
    let first = index.lines().nth(1).unwrap().split(',').next().unwrap();
    let ccp = std::fs::read_to_string(rec.join(first)).unwrap();
    let capped = ccp
        .lines()
        .filter(|l| l.starts_with("law ") && l.split_whitespace().count() == 7)
        .count();
    assert!(capped > 0, "no capped wall contact in {first}");
    // Slurm jobs receive it.
    let jobs = d.join("jobs");
    kneader_ok(&[
        "experiment",
        "--preset",
        "tiny",
        "--wall-yield",
        "50",
        "--slurm",
        jobs.to_str().unwrap(),
        "--out",
        d.join("slurm_out").to_str().unwrap(),
    ]);
    let job = std::fs::read_to_string(jobs.join("job.sh")).unwrap();
    assert!(job.contains("--wall-yield 50"), "{job}");
}
