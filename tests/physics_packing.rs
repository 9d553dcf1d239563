//! NSGS on a random dense packing (≈ 590 contacts, 300 discs deposited under gravity): it reaches
//! the requested residual, judged by the solver-independent measure of `ccp_solvers::residuals`,
//! and the step it produces is physical.
//!
//! Two laws: frictionless with cohesion (normal rows only) at a tight tolerance, and the
//! paper's law (μ = 0.3, μ_R = 0.2, F_c = 1 ≈ 0.4 m g, d = 1e-4) at the tolerance NSGS reaches
//! on this statically loaded, hyperstatic packing in a few thousand sweeps. NSGS converges
//! slowly on frictional static packings (measured in `notes/formulation.md`: ~1e-5 after 20000
//! sweeps for some seeds; Siconos's F2D_NSGS gives the same errors on the exported problem), so
//! a tighter tolerance here would test the iteration cap, not convergence.
//!
//! NSGS confirms its stopping measure (max-norm exact residual) on the impulses it returns, so
//! `Converged` must mean `residuals(..).exact_max <= tol` exactly; that is asserted.

use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::{Status, residuals};
use kneader::engine::material::Material;
use kneader::scene::dense_packing;

fn check(material: Material, tol: f64, seeds: &[u64]) {
    for &seed in seeds {
        let mut w = dense_packing(300, seed);
        w.material = material;
        let mut s = Nsgs::new(NsgsSettings {
            tol,
            max_iter: 50_000,
            ..NsgsSettings::default()
        });
        for k in 0..3 {
            let rep = w.step(&mut s).unwrap();
            let tag = format!("{material:?} seed {seed} step {k}");
            assert!(rep.contacts >= 550, "{tag}: only {} contacts", rep.contacts);
            assert_eq!(rep.info.status, Status::Converged, "{tag}: {:?}", rep.info);
            assert!(rep.info.solver_residual <= tol, "{tag}");
            let res = residuals(w.last_problem(), &w.last_impulses());
            assert_eq!(
                res, rep.residuals,
                "{tag}: the report holds the recomputed residuals"
            );
            assert!(
                res.exact_max <= tol,
                "{tag}: exact_max {:e} vs tol {tol:e}",
                res.exact_max
            );
            // Physical errors: the penetration velocity max(−u_n) is bounded by the natural
            // map (|e_n| ≥ −u_n when the contact is open, = −u_n when closed), so by
            // exact_max × the residual's scale; the impulses lie in the cone.
            let p = w.last_problem();
            let r = w.last_impulses();
            let norm = |x: &[f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            let scale = p
                .velocities(&r)
                .iter()
                .chain(p.q().iter())
                .chain(r.iter())
                .map(norm)
                .fold(0.0, f64::max);
            assert!(
                res.max_penetration_velocity <= tol * scale,
                "{tag}: penetration velocity {:e}",
                res.max_penetration_velocity
            );
            let rmax = r.iter().map(norm).fold(0.0, f64::max);
            assert!(
                res.max_cone_violation <= 1e-12 * rmax,
                "{tag}: cone violation {:e}",
                res.max_cone_violation
            );
        }
    }
}

#[test]
fn nsgs_reaches_1e_10_on_a_frictionless_cohesive_packing() {
    check(
        Material {
            mu: 0.0,
            mu_roll: 0.0,
            cohesion: 1.0,
            cohesion_range: 1e-4,
        },
        1e-10,
        &[11, 12],
    );
}

#[test]
fn nsgs_reaches_1e_4_on_a_packing_with_the_paper_law() {
    check(
        Material {
            mu: 0.3,
            mu_roll: 0.2,
            cohesion: 1.0,
            cohesion_range: 1e-4,
        },
        1e-4,
        &[11, 12, 13],
    );
}

/// Measurement harness for `notes/formulation.md` §8 (run with `--ignored --nocapture`):
/// sweeps NSGS needs on the first two steps of `dense_packing(300, seed)` for three laws and
/// three tolerances, and the μ = 0.3 problem of seed 12 exported for Siconos
/// (`target/pack12_mu03.dat`). Asserts only what holds for every run: frictionless problems
/// converge, and every result's recomputed residual matches its status.
#[test]
#[ignore]
fn measure_nsgs_sweeps_on_packings() {
    use ccp_solvers::io::{siconos::Storage, write_siconos_file};
    let laws = [(0.0, 0.0, 1.0), (0.3, 0.0, 0.0), (0.3, 0.2, 1.0)];
    println!("| μ | μ_R | F_c | tol | seed 11 | seed 12 | seed 13 | seed 14 |");
    println!("|---|---|---|---|---|---|---|---|");
    for (mu, mr, fc) in laws {
        for tol in [1e-4, 1e-5, 1e-6] {
            let mut line = format!("| {mu} | {mr} | {fc} | {tol:e} |");
            for seed in [11u64, 12, 13, 14] {
                let mut w = dense_packing(300, seed);
                w.material = Material {
                    mu,
                    mu_roll: mr,
                    cohesion: fc,
                    cohesion_range: 1e-4,
                };
                let mut s = Nsgs::new(NsgsSettings {
                    tol,
                    max_iter: 50_000,
                    ..NsgsSettings::default()
                });
                let a = w.step(&mut s).unwrap();
                let b = w.step(&mut s).unwrap();
                for rep in [&a, &b] {
                    if mu == 0.0 {
                        assert_eq!(rep.info.status, Status::Converged);
                    }
                }
                let cell = |r: &kneader::engine::world::StepReport| {
                    if r.info.status.is_converged() {
                        r.info.iterations.to_string()
                    } else {
                        format!(">{}", r.info.iterations)
                    }
                };
                line += &format!(" {} / {} |", cell(&a), cell(&b));
            }
            println!("{line}");
        }
    }
    let mut w = dense_packing(300, 12);
    w.material = Material {
        mu: 0.3,
        mu_roll: 0.0,
        cohesion: 0.0,
        cohesion_range: 1e-4,
    };
    let (p, _) = w.next_problem();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/target/pack12_mu03.dat");
    write_siconos_file(path, &p, Storage::for_contacts(p.len())).unwrap();
    for it in [1000usize, 5000, 20000] {
        let mut s = Nsgs::new(NsgsSettings {
            tol: 1e-10,
            max_iter: it,
            warm_start: false,
            ..NsgsSettings::default()
        });
        let mut r = vec![[0.0; 3]; p.len()];
        ccp_solvers::Solver::solve(&mut s, &p, &mut r).unwrap();
        println!(
            "seed 12, mu 0.3: {it} sweeps from zero: siconos error {:e}",
            residuals(&p, &r).siconos
        );
    }
    println!(
        "compare: /usr/bin/python3 /work/shared/siconos/siconos_solve.py {path} F2D_NSGS 1e-10 --max-iter N --header"
    );
}
