//! The cohesion barrier at finite time steps (issue 14, `src/engine/cohesion.rs`,
//! `notes/decisions/0002-cohesion-barrier.md`).
//!
//! A cohesive pair separating with kinetic energy 2 F_c d (one disc fixed, the other moving
//! away at v): the energy paid when the gap passes d must be F_c d at every time step,
//! v h/d from 0.01 to 100. A pull of 0.9 F_c holds and 1.1 F_c breaks at every step size.

use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::{Solver, SolverSpec, Status};
use kneader::engine::cohesion::{CohesionRule, DEFAULT_TOL};
use kneader::engine::material::Material;
use kneader::engine::particles::DiscSpec;
use kneader::engine::walls::Wall;
use kneader::engine::world::World;
use std::f64::consts::PI;

const FC: f64 = 1.0;
const D: f64 = 1e-4;

fn nsgs() -> Nsgs {
    Nsgs::new(NsgsSettings {
        tol: 1e-12,
        max_iter: 10_000,
        ..NsgsSettings::default()
    })
}

/// Two touching discs of radius 1, disc 0 fixed, disc 1 leaving along +x at `v`.
fn separating_pair(h: f64, v: f64, rule: CohesionRule, tol: f64) -> World {
    let mut w = World::new(h);
    w.material = Material {
        mu: 0.3,
        mu_roll: 0.0,
        cohesion: FC,
        cohesion_range: D,
    };
    w.cohesion.rule = rule;
    w.cohesion.tol = tol;
    w.add_disc(DiscSpec {
        fixed: true,
        ..DiscSpec::at(0.0, 0.0, 1.0)
    });
    w.add_disc(DiscSpec {
        vx: v,
        ..DiscSpec::at(2.0, 0.0, 1.0)
    });
    w
}

/// What happened to the pair.
struct Leaving {
    /// Energy paid (kinetic energy lost) when the gap first exceeds d, in units of F_c d;
    /// `None` if the pair turned back before.
    paid: Option<f64>,
    /// Steps until then.
    steps: usize,
    /// Cohesion fixed-point updates (extra solves), summed.
    updates: usize,
    /// Solver iterations, summed.
    iterations: usize,
    /// Steps whose (last) solve did not report `Converged` or whose cohesion fixed point did
    /// not converge.
    unconverged: usize,
}

fn paid_when_leaving(h: f64, rule: CohesionRule, tol: f64, solver: &mut dyn Solver) -> Leaving {
    let m = PI;
    let v = (4.0 * FC * D / m).sqrt(); // ½ m v² = 2 F_c d
    let mut w = separating_pair(h, v, rule, tol);
    let ke0 = w.kinetic_energy();
    let (mut updates, mut iterations, mut unconverged) = (0, 0, 0);
    for k in 1..=100_000 {
        let rep = w.step(solver).unwrap();
        if rule == CohesionRule::Energy {
            assert!(rep.cohesion.converged, "step {k}: {:?}", rep.cohesion);
        }
        if !(rep.info.status == Status::Converged && rep.cohesion.converged) {
            unconverged += 1;
        }
        updates += rep.cohesion.updates;
        iterations += rep.info.iterations;
        let gap = w.discs.x[1] - 2.0;
        let paid = (gap > D).then(|| (ke0 - w.kinetic_energy()) / (FC * D));
        if paid.is_some() || w.discs.vx[1] <= 0.0 {
            return Leaving {
                paid,
                steps: k,
                updates,
                iterations,
                unconverged,
            };
        }
    }
    panic!("the pair neither left nor turned back in 100000 steps");
}

#[test]
fn energy_paid_on_separation_is_f_c_d_at_every_time_step() {
    let v = (4.0 * FC * D / PI).sqrt();
    let mut s = nsgs();
    let mut clarabel = SolverSpec::named("clarabel")
        .unwrap()
        .with_tol(1e-8)
        .build()
        .unwrap();
    for ratio in [0.01, 0.1, 1.0, 10.0, 100.0] {
        let h = ratio * D / v;
        for solver in [&mut s as &mut dyn Solver, clarabel.as_mut()] {
            // The rule itself (fixed point to 1e-9), and at the default fixed-point tolerance
            // (the cohesive work of a step within 1 % of its exact value).
            let exact = paid_when_leaving(h, CohesionRule::Energy, 1e-9, solver);
            let paid = exact.paid.expect("the pair separates");
            assert!(
                (paid - 1.0).abs() < 1e-6,
                "v h/d = {ratio}: exact rule paid {paid}"
            );
            let l = paid_when_leaving(h, CohesionRule::Energy, DEFAULT_TOL, solver);
            let paid = l.paid.expect("the pair separates");
            // Clarabel's exact-law fixed point ends `stalled` at ≈ 2× its tolerance on some of
            // these one-contact steps (an interior point is only approximately complementary
            // on an open contact; notes/hardcases.md); that is reported, and NSGS must converge.
            if solver.name() == "nsgs" {
                assert_eq!(l.unconverged, 0, "v h/d = {ratio}");
            }
            println!(
                "{}: v h/d = {ratio}: paid/(F_c d) = {paid:.8} after {} steps, {} shift updates, {} solver iterations, {} solves not converged",
                solver.name(),
                l.steps,
                l.updates,
                l.iterations,
                l.unconverged
            );
            assert!((paid - 1.0).abs() < 0.01, "v h/d = {ratio}: paid {paid}");
        }
    }
}

/// The rules side by side (printed with `--nocapture`; the figures of
/// `notes/decisions/0002-cohesion-barrier.md`). The first version of the law fails the
/// criterion at v h/d ≥ 1 and the geometric one at v h/d ≥ 10: the test above can fail.
#[test]
fn the_other_rules_miss_the_barrier_at_large_steps() {
    let v = (4.0 * FC * D / PI).sqrt();
    let mut s = nsgs();
    for rule in CohesionRule::ALL {
        let mut line = format!("{:>14}:", rule.as_str());
        let mut worst = 0.0f64;
        for ratio in [0.01, 0.1, 1.0, 10.0, 100.0] {
            let l = paid_when_leaving(ratio * D / v, rule, DEFAULT_TOL, &mut s);
            match l.paid {
                Some(p) => {
                    line += &format!(
                        " {ratio}: {p:.4} ({} steps, {} unconverged);",
                        l.steps, l.unconverged
                    );
                    worst = worst.max((p - 1.0).abs());
                }
                None => {
                    line += &format!(" {ratio}: never separates;");
                    worst = f64::INFINITY;
                }
            }
        }
        println!("{line}");
        match rule {
            CohesionRule::Energy => assert!(worst < 0.01, "{line}"),
            _ => assert!(worst > 0.3, "{line}"),
        }
    }
}

/// A disc touching a cohesive floor (F_c = 1, d = 1e-4), pulled up by a constant force f.
/// Returns the trajectory (y − R, v_y) at the end of each step.
fn pull(f: f64, h: f64, steps: usize) -> Vec<(f64, f64)> {
    let mut w = World::new(h);
    w.wall_material = Material {
        mu: 0.0,
        mu_roll: 0.0,
        cohesion: FC,
        cohesion_range: D,
    };
    w.add_wall(Wall::new([0.0, 0.0], [0.0, 1.0]));
    w.add_disc(DiscSpec {
        fy: f,
        ..DiscSpec::at(0.0, 1.0, 1.0)
    });
    let mut s = nsgs();
    (0..steps)
        .map(|k| {
            let rep = w.step(&mut s).unwrap();
            assert_eq!(rep.info.status, Status::Converged, "step {k}");
            assert!(
                rep.cohesion.converged,
                "h {h} f {f} step {k}: {:?} {}",
                rep.cohesion, rep.info.detail
            );
            (w.discs.y[0] - 1.0, w.discs.vy[0])
        })
        .collect()
}

/// The force barrier is F_c at every step size: 0.9 F_c holds (the disc does not move), 1.1 F_c
/// breaks (the disc leaves the range for good). On breaking, the energy paid is F_c d up to the
/// in-range steps' cap `c ≤ F_c h` (they pay `F_c h v̄`, at most `F_c h v_exit/2` less than
/// F_c times their distance): the work of the pull is counted as the scheme does it,
/// `Σ f h (v_k + v_{k+1})/2`.
#[test]
fn pull_of_0_9_f_c_holds_and_1_1_f_c_breaks_at_every_step() {
    let m = PI;
    for h in [1e-4, 1e-3, 1e-2, 1e-1, 1.0] {
        let hold = pull(0.9, h, 50);
        let (y, v) = *hold.last().unwrap();
        assert!(
            y.abs() < 1e-14 && v.abs() < 1e-12,
            "h {h}: 0.9 F_c moved it: {y} {v}"
        );
        // Long enough to leave the range under (f − F_c)/m from rest: t² > 2 d m/(f − F_c).
        let steps = ((2.0 * D * m / 0.1).sqrt() / h).ceil() as usize + 20;
        let brk = pull(1.1, h, steps);
        let exit = brk
            .iter()
            .position(|&(y, _)| y > D)
            .expect("1.1 F_c breaks it");
        assert!(
            brk[exit..].iter().all(|&(y, v)| y > D && v > 0.0),
            "h {h}: it came back"
        );
        let (mut work, mut v_prev) = (0.0, 0.0);
        for &(_, v) in &brk[..=exit] {
            work += 1.1 * h * 0.5 * (v_prev + v);
            v_prev = v;
        }
        let ke = 0.5 * m * v_prev * v_prev;
        let paid = work - ke;
        let v_exit = brk[exit.saturating_sub(1)].1;
        println!(
            "h {h}: left after {} steps, paid/(F_c d) = {:.6}, cap allowance {:.2e}",
            exit + 1,
            paid / (FC * D),
            h * v_exit / (2.0 * D)
        );
        assert!(
            paid <= FC * D * (1.0 + 1e-9) && paid >= FC * D - FC * h * v_exit / 2.0 - 1e-12,
            "h {h}: paid {paid}"
        );
    }
}
