//! The accelerated projected gradient (`apgd`, issue 36): planted solutions of the torture
//! classes it must solve, honest statuses at the iteration cap and on a strut with no
//! solution, a converged start left as it is, and the same bits twice.

mod common;

use ccp_solvers::apgd::{Apgd, ApgdSettings};
use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
use ccp_solvers::torture::{self, Class};
use ccp_solvers::{Ccp, SolveInfo, Solver, SolverSpec, Status, residuals};
use common::straight_strut;

fn solve(p: &Ccp, settings: ApgdSettings, r0: &[[f64; 3]]) -> (Vec<[f64; 3]>, SolveInfo) {
    let mut r = r0.to_vec();
    let info = Apgd::new(settings).solve(p, &mut r).expect("valid problem");
    (r, info)
}

fn at(tol: f64, max_iter: usize) -> ApgdSettings {
    ApgdSettings {
        tol,
        max_iter,
        ..Default::default()
    }
}

/// Every planted problem of the well-scaled classes (12 seeds each, both operator forms) is
/// solved to 1e-8 from zero, and `Converged` is the shared residual's verdict.
#[test]
fn planted_problems_are_solved() {
    for class in [
        Class::Mixed,
        Class::StickOpen,
        Class::Sliding,
        Class::Rolling,
    ] {
        for seed in 0..12 {
            let pl = torture::generate(class, seed);
            for p in [pl.ccp.clone(), pl.ccp.to_delassus()] {
                let zero = vec![[0.0; 3]; p.len()];
                let (r, info) = solve(&p, at(1e-8, 20_000), &zero);
                let res = residuals(&p, &r);
                assert_eq!(info.status, Status::Converged, "{class:?} {seed}: {info:?}");
                assert!(res.exact_max <= 1e-8, "{class:?} {seed}: {res:?}");
                assert!(info.inner_iterations >= info.iterations, "{info:?}");
            }
        }
    }
}

/// The variants (no restart, no diagonal scaling, the two-level coarse correction with and
/// without its momentum restart) solve what the default solves.
#[test]
fn variants_solve_planted_problems() {
    for v in [
        "apgd-norestart",
        "apgd-nodiag",
        "apgd-rows",
        "apgd-cold",
        "apgd-c20",
        "apgd-c5-cr",
        "apgd-c10-p1",
    ] {
        let spec: SolverSpec = v.parse().expect("variant");
        for seed in 0..6 {
            let pl = torture::generate(Class::Mixed, seed);
            let mut s = spec
                .clone()
                .with_tol(1e-8)
                .with_max_iter(50_000)
                .build()
                .unwrap();
            let mut r = vec![[0.0; 3]; pl.ccp.len()];
            let info = s.solve(&pl.ccp, &mut r).unwrap();
            assert_eq!(info.status, Status::Converged, "{v} {seed}: {info:?}");
            assert!(residuals(&pl.ccp, &r).exact_max <= 1e-8, "{v} {seed}");
        }
    }
}

/// At a cap too small for the tolerance the status is `max_iter`, the residual it reports
/// is above the tolerance, and the impulses are finite.
#[test]
fn the_iteration_cap_is_reported() {
    let p = random_ccp(7, RandomCcpOptions::packing(8, 8));
    let zero = vec![[0.0; 3]; p.len()];
    let (r, info) = solve(&p, at(1e-12, 3), &zero);
    assert_eq!(info.status, Status::MaxIterations, "{info:?}");
    assert_eq!(info.iterations, 3);
    assert!(info.solver_residual > 1e-12);
    assert!(residuals(&p, &r).exact_max > 1e-12);
    assert!(r.iter().flatten().all(|x| x.is_finite()));
}

/// A strut of discs between approaching walls has no rigid solution: never `Converged`,
/// finite impulses, in both operator forms.
#[test]
fn a_strut_is_not_claimed_solved() {
    let p = straight_strut(10);
    for p in [p.clone(), p.to_delassus()] {
        let zero = vec![[0.0; 3]; p.len()];
        let (r, info) = solve(&p, at(1e-8, 2_000), &zero);
        assert_ne!(info.status, Status::Converged, "{info:?}");
        assert!(r.iter().flatten().all(|x| x.is_finite()), "{r:?}");
        assert!(residuals(&p, &r).exact_max > 1e-8);
    }
}

/// A warm start at the planted solution is accepted without a step; a cold solve ignores it.
#[test]
fn a_converged_warm_start_takes_no_step() {
    let pl = torture::generate(Class::StickOpen, 3);
    let (r, info) = solve(&pl.ccp, at(1e-8, 100), &pl.r);
    assert_eq!(info.status, Status::Converged, "{info:?}");
    assert_eq!(info.iterations, 0);
    for (x, y) in r.iter().flatten().zip(pl.r.iter().flatten()) {
        assert!((x - y).abs() <= 1e-14 * (1.0 + y.abs()), "{x} {y}");
    }
    let cold = ApgdSettings {
        warm_start: false,
        ..at(1e-8, 20_000)
    };
    let (_, info) = solve(&pl.ccp, cold, &pl.r);
    assert!(info.iterations > 0, "{info:?}");
}

/// Same problem, same settings: the same bits, also from a reused solver.
#[test]
fn solves_are_deterministic() {
    let p = random_ccp(11, RandomCcpOptions::packing(10, 10));
    let zero = vec![[0.0; 3]; p.len()];
    for coarse in [0, 7] {
        let settings = ApgdSettings {
            coarse,
            ..at(1e-8, 20_000)
        };
        let (a, ia) = solve(&p, settings.clone(), &zero);
        let mut s = Apgd::new(settings);
        let mut b = zero.clone();
        // Dirty the workspace with another problem first.
        let other = torture::generate(Class::Mixed, 1).ccp;
        s.solve(&other, &mut vec![[0.0; 3]; other.len()]).unwrap();
        let ib = s.solve(&p, &mut b).unwrap();
        assert_eq!(a, b, "coarse {coarse}");
        assert_eq!(ia.iterations, ib.iterations);
        assert_eq!(ia.status, ib.status);
        if coarse > 0 {
            assert!(ia.detail.contains("corrections taken"), "{}", ia.detail);
        }
    }
}

/// The matrix-free product is `velocities − q`, in both operator forms.
#[test]
fn products_match_the_velocities() {
    let p = random_ccp(3, RandomCcpOptions::default());
    let x: Vec<[f64; 3]> = (0..p.len())
        .map(|a| [1.0 + a as f64 * 0.1, -0.3, 0.02 * a as f64])
        .collect();
    for p in [p.clone(), p.to_delassus()] {
        let (u, q) = (p.velocities(&x), p.q());
        let mut out = vec![[0.0; 3]; p.len()];
        p.product(&x, &mut Vec::new(), &mut out);
        for a in 0..p.len() {
            for k in 0..3 {
                let want = u[a][k] - q[a][k];
                assert!((out[a][k] - want).abs() <= 1e-12 * (1.0 + want.abs()));
            }
        }
    }
}
