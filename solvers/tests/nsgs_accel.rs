//! The two accelerations of NSGS (issue 36): Anderson acceleration of the sweep map
//! (`nsgs-aaM`) and the truncated coarse correction (`nsgs-cK`, exact or with inexact CG
//! solves `-iK`). Each must solve what plain
//! NSGS solves (planted solutions and random packings, judged by the shared residual), report
//! `max_iter` honestly, give the same bits twice, and leave the Delassus form untouched.

use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
use ccp_solvers::torture::{self, Class};
use ccp_solvers::{Ccp, SolveInfo, SolverSpec, Status, residuals};

const VARIANTS: [&str; 5] = [
    "nsgs-aa5",
    "nsgs-c5",
    "nsgs-f3-c10",
    "nsgs-aa5-c5",
    "nsgs-c5-i3",
];

fn solve(
    p: &Ccp,
    variant: &str,
    tol: f64,
    max_iter: usize,
    r0: &[[f64; 3]],
) -> (Vec<[f64; 3]>, SolveInfo) {
    let spec: SolverSpec = variant.parse().expect("variant");
    let mut s = spec
        .with_tol(tol)
        .with_max_iter(max_iter)
        .build()
        .expect("settings");
    let mut r = r0.to_vec();
    let info = s.solve(p, &mut r).expect("valid problem");
    (r, info)
}

/// Planted solutions of the well-scaled classes (12 seeds each): no false `Converged` (the
/// shared max-norm residual is below the tolerance whenever a variant says so), and every
/// variant converges on every problem plain NSGS converges on.
#[test]
fn planted_problems_are_solved() {
    for class in [Class::Mixed, Class::StickOpen, Class::Sliding] {
        for seed in 0..12 {
            let pl = torture::generate(class, seed);
            let zero = vec![[0.0; 3]; pl.ccp.len()];
            let (_, plain) = solve(&pl.ccp, "nsgs", 1e-8, 20_000, &zero);
            for v in VARIANTS {
                let (r, info) = solve(&pl.ccp, v, 1e-8, 20_000, &zero);
                let res = residuals(&pl.ccp, &r);
                if info.status == Status::Converged {
                    assert!(res.exact_max <= 1e-8, "{v} {class:?} {seed}: {res:?}");
                } else {
                    assert!(
                        r.iter().flatten().all(|x| x.is_finite()),
                        "{v} {class:?} {seed}"
                    );
                }
                if plain.status == Status::Converged {
                    assert_eq!(
                        info.status,
                        Status::Converged,
                        "{v} {class:?} {seed}: {info:?} (plain: {plain:?})"
                    );
                }
            }
        }
    }
}

/// A 400-contact packing (the NSGS convergence test's): converged to 1e-10 and, for the
/// coarse correction, in fewer sweeps than plain NSGS.
#[test]
fn packing_converges_and_the_coarse_correction_saves_sweeps() {
    let p = random_ccp(3, RandomCcpOptions::default());
    assert!(p.len() >= 200, "{} contacts", p.len());
    let zero = vec![[0.0; 3]; p.len()];
    let (_, plain) = solve(&p, "nsgs", 1e-10, 20_000, &zero);
    assert_eq!(plain.status, Status::Converged, "{plain:?}");
    for v in VARIANTS {
        let (r, info) = solve(&p, v, 1e-10, 20_000, &zero);
        let res = residuals(&p, &r);
        eprintln!(
            "{v}: {} sweeps (plain {}), {}",
            info.iterations, plain.iterations, info.detail
        );
        assert_eq!(info.status, Status::Converged, "{v}: {info:?}");
        assert!(res.exact_max <= 1e-10, "{v}: {res:?}");
        if v.contains("-i") {
            // The inexact mode really ran CG between its factorisations.
            assert!(
                !info.detail.contains(" 0 CG iterations"),
                "{v}: {}",
                info.detail
            );
        }
        if v.contains("-c") {
            assert!(
                2 * info.iterations < plain.iterations,
                "{v}: {} sweeps, plain {}",
                info.iterations,
                plain.iterations
            );
        }
    }
}

/// Too few sweeps: `max_iter`, and the residual really is above the tolerance.
#[test]
fn the_cap_is_reported_honestly() {
    let p = random_ccp(5, RandomCcpOptions::default());
    let zero = vec![[0.0; 3]; p.len()];
    for v in VARIANTS {
        let (r, info) = solve(&p, v, 1e-10, 7, &zero);
        assert_eq!(info.status, Status::MaxIterations, "{v}: {info:?}");
        assert_eq!(info.iterations, 7, "{v}");
        assert!(residuals(&p, &r).exact_max > 1e-10, "{v}");
        assert!(r.iter().flatten().all(|x| x.is_finite()), "{v}");
    }
}

/// Same inputs, same bits: twice with fresh solvers and twice with one reused solver (the
/// coarse correction keeps its symbolic analysis across solves).
#[test]
fn deterministic_fresh_and_reused() {
    let p = random_ccp(9, RandomCcpOptions::default());
    let q = random_ccp(10, RandomCcpOptions::default());
    let zero = vec![[0.0; 3]; p.len()];
    for v in VARIANTS {
        let (a, ia) = solve(&p, v, 1e-9, 20_000, &zero);
        let (b, ib) = solve(&p, v, 1e-9, 20_000, &zero);
        assert_eq!(ia.iterations, ib.iterations, "{v}");
        assert!(
            a.iter()
                .flatten()
                .zip(b.iter().flatten())
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{v}"
        );
        let spec: SolverSpec = v.parse().unwrap();
        let mut s = spec.with_tol(1e-9).with_max_iter(20_000).build().unwrap();
        let mut c = zero.clone();
        s.solve(&p, &mut c).unwrap();
        let mut d = vec![[0.0; 3]; q.len()];
        s.solve(&q, &mut d).unwrap();
        let mut e = zero.clone();
        s.solve(&p, &mut e).unwrap();
        assert!(
            a.iter()
                .flatten()
                .zip(c.iter().flatten())
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{v}"
        );
        assert!(
            a.iter()
                .flatten()
                .zip(e.iter().flatten())
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{v}: reused solver"
        );
    }
}

/// The Delassus form has no body velocities: the options are ignored and the solve is plain
/// NSGS's, bit for bit.
#[test]
fn delassus_form_is_plain_nsgs() {
    let p = random_ccp(4, RandomCcpOptions::packing(8, 8)).to_delassus();
    let zero = vec![[0.0; 3]; p.len()];
    let (a, ia) = solve(&p, "nsgs", 1e-9, 20_000, &zero);
    for v in ["nsgs-aa5", "nsgs-c5"] {
        let (b, ib) = solve(&p, v, 1e-9, 20_000, &zero);
        assert_eq!(ia.iterations, ib.iterations, "{v}");
        assert!(
            a.iter()
                .flatten()
                .zip(b.iter().flatten())
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{v}"
        );
    }
}

/// Bad modifiers are one-line errors naming the modifier.
#[test]
fn bad_modifiers_are_errors() {
    for bad in [
        "nsgs-aax", "nsgs-cx", "nsgs-px", "nsgs-p-1", "nsgs-ix", "nsgs-i-2",
    ] {
        let e = bad.parse::<SolverSpec>().unwrap_err().to_string();
        assert!(!e.contains('\n') && e.contains("nsgs"), "{bad}: {e}");
    }
    for (name, label) in [
        ("nsgs-aa5", "nsgs-aa5"),
        ("nsgs-f3-c10", "nsgs-f3-c10"),
        ("nsgs-c5-p0.5", "nsgs-c5-p0.5"),
        ("nsgs-c5-i3", "nsgs-c5-i3"),
    ] {
        let s: SolverSpec = name.parse().unwrap();
        assert_eq!(s.label(), label);
    }
}
