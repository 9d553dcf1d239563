//! ADMM with an adaptive penalty (`admm`, issue 36's candidate 3): honest statuses on planted
//! problems (it does not converge on all of them: `notes/fast-solver.md`), the classes it does
//! solve, the iteration cap, a strut, and the same bits twice.

mod common;

use ccp_solvers::admm::{Admm, AdmmSettings};
use ccp_solvers::newton::faces::Rays;
use ccp_solvers::newton::kkt::{Kkt, SymbolicCache};
use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
use ccp_solvers::torture::{self, Class};
use ccp_solvers::{Ccp, SolveInfo, Solver, Status, residuals};
use common::straight_strut;

fn solve(p: &Ccp, settings: AdmmSettings) -> (Vec<[f64; 3]>, SolveInfo) {
    let mut r = vec![[0.0; 3]; p.len()];
    let info = Admm::new(settings).solve(p, &mut r).expect("valid problem");
    (r, info)
}

fn at(tol: f64, max_iter: usize) -> AdmmSettings {
    AdmmSettings {
        tol,
        max_iter,
        ..Default::default()
    }
}

/// Every class: `Converged` only with the shared residual below the tolerance, finite
/// impulses always; stick-open, zero-row and duplicate-contact problems are solved on every
/// seed, both operator forms (measured: `cargo run --release -p ccp-solvers --example torture`).
#[test]
fn statuses_are_honest_and_sticking_classes_are_solved() {
    for class in Class::ALL {
        for seed in 0..4 {
            let pl = torture::generate(class, seed);
            for p in [pl.ccp.clone(), pl.ccp.to_delassus()] {
                let (r, info) = solve(&p, at(1e-8, 20_000));
                assert!(
                    r.iter().flatten().all(|x| x.is_finite()),
                    "{class:?} {seed}"
                );
                if info.status == Status::Converged {
                    assert!(residuals(&p, &r).exact_max <= 1e-8, "{class:?} {seed}");
                }
                if matches!(
                    class,
                    Class::StickOpen | Class::ZeroRows | Class::Duplicates
                ) {
                    assert_eq!(info.status, Status::Converged, "{class:?} {seed}: {info:?}");
                }
            }
        }
    }
}

/// The cap is reported as `max_iter` with a residual above the tolerance.
#[test]
fn the_iteration_cap_is_reported() {
    let p = random_ccp(7, RandomCcpOptions::packing(8, 8));
    let (r, info) = solve(&p, at(1e-12, 3));
    assert_eq!(info.status, Status::MaxIterations, "{info:?}");
    assert_eq!(info.iterations, 3);
    assert!(residuals(&p, &r).exact_max > 1e-12);
    assert!(info.detail.contains("factorisations"), "{}", info.detail);
}

/// A strut with no rigid solution is never `Converged`.
#[test]
fn a_strut_is_not_claimed_solved() {
    let p = straight_strut(10);
    for p in [p.clone(), p.to_delassus()] {
        let (r, info) = solve(&p, at(1e-8, 500));
        assert_ne!(info.status, Status::Converged, "{info:?}");
        assert!(r.iter().flatten().all(|x| x.is_finite()));
    }
}

/// Same problem and settings, the same bits (also after the solver kept another pattern).
#[test]
fn solves_are_deterministic() {
    let p = random_ccp(11, RandomCcpOptions::packing(10, 10));
    let (a, ia) = solve(&p, at(1e-8, 2_000));
    let mut s = Admm::new(at(1e-8, 2_000));
    let other = torture::generate(Class::Mixed, 1).ccp;
    s.solve(&other, &mut vec![[0.0; 3]; other.len()]).unwrap();
    let mut b = vec![[0.0; 3]; p.len()];
    let ib = s.solve(&p, &mut b).unwrap();
    assert_eq!(a, b);
    assert_eq!((ia.iterations, ia.status), (ib.iterations, ib.status));
}

/// Bad settings are one-line errors.
#[test]
fn bad_settings_are_refused() {
    let p = random_ccp(1, RandomCcpOptions::packing(3, 3));
    let mut r = vec![[0.0; 3]; p.len()];
    let e = Admm::new(AdmmSettings {
        rho: -1.0,
        ..Default::default()
    })
    .solve(&p, &mut r)
    .unwrap_err();
    assert!(e.to_string().contains("rho"), "{e}");
}

/// The factor solves `(W + D_ρ) x = b` on the contact rows, in both operator forms.
#[test]
fn the_factor_solves_w_plus_rho() {
    let pl = torture::generate(Class::Mixed, 2);
    for p in [pl.ccp.clone(), pl.ccp.to_delassus()] {
        let nc = p.len();
        let rays: Vec<Rays> = p.laws.iter().map(Rays::coordinates).collect();
        let mut kkt = Kkt::with_rays(&p, rays, &mut SymbolicCache::default()).unwrap();
        let rho = 0.7;
        kkt.factor(&vec![rho; kkt.nf], None).unwrap();
        let mut rhs = vec![0.0; kkt.size()];
        let b: Vec<[f64; 3]> = (0..nc)
            .map(|a| [1.0 + a as f64, -0.5 * a as f64, 0.25])
            .collect();
        for a in 0..nc {
            for (i, k) in (0..3).filter(|&k| p.laws[a].rows.has(k)).enumerate() {
                rhs[kkt.nm + kkt.face_ptr[a] + i] = -b[a][k];
            }
        }
        kkt.solve(&mut rhs).unwrap();
        let mut x = vec![[0.0; 3]; nc];
        for a in 0..nc {
            for (i, k) in (0..3).filter(|&k| p.laws[a].rows.has(k)).enumerate() {
                x[a][k] = rhs[kkt.nm + kkt.face_ptr[a] + i];
            }
        }
        let mut wx = vec![[0.0; 3]; nc];
        p.product(&x, &mut Vec::new(), &mut wx);
        for a in 0..nc {
            for k in 0..3 {
                if p.laws[a].rows.has(k) {
                    let got = wx[a][k] + rho * x[a][k];
                    assert!(
                        (got - b[a][k]).abs() < 1e-9 * (1.0 + b[a][k].abs()),
                        "{a} {k}: {got} vs {}",
                        b[a][k]
                    );
                }
            }
        }
    }
}
