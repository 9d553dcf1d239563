//! NSGS properties: both operator forms agree, warm start, determinism of the random order,
//! settings and input validation, failure statuses; and `Ccp::to_delassus`.

use ccp_solvers::nsgs::{Nsgs, NsgsSettings, Order, solve_local};
use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
use ccp_solvers::{
    Ccp, ContactLaw, JacobianOp, Operator, SolveError, SolveInfo, Solver, Status, residuals,
};

fn settings(tol: f64) -> NsgsSettings {
    NsgsSettings {
        tol,
        max_iter: 20_000,
        ..Default::default()
    }
}

fn solve_with(s: NsgsSettings, p: &Ccp) -> (Vec<[f64; 3]>, SolveInfo) {
    let mut r = vec![[0.0; 3]; p.len()];
    let info = Nsgs::new(s).solve(p, &mut r).expect("valid problem");
    (r, info)
}

fn max_abs(r: &[[f64; 3]]) -> f64 {
    r.iter().flatten().fold(0.0, |m, x| m.max(x.abs()))
}

fn max_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn to_delassus_reproduces_the_velocities() {
    let opts = RandomCcpOptions {
        mixed_rows: true,
        wall_mu: 0.4,
        fixed_fraction: 0.5,
        cohesion: 0.5,
        ..RandomCcpOptions::packing(8, 8)
    };
    let p = random_ccp(11, opts);
    let d = p.to_delassus();
    d.validate().expect("Delassus form is valid");
    let Operator::Delassus(op) = &d.op else {
        panic!("not Delassus")
    };
    // Random impulses (also on absent rows, which both forms must ignore).
    let r: Vec<[f64; 3]> = (0..p.len())
        .map(|a| {
            let x = a as f64;
            [(x * 0.37).sin().abs(), (x * 1.3).cos(), (x * 0.7).sin()]
        })
        .collect();
    let (uj, ud) = (p.velocities(&r), d.velocities(&r));
    let scale = max_abs(&uj);
    assert!(
        max_diff(&uj, &ud) <= 1e-13 * scale,
        "velocities differ by {:e}",
        max_diff(&uj, &ud)
    );
    // W is symmetric and each diagonal block is the Jacobian form's.
    for a in 0..d.len() {
        let (wd, wj) = (d.diagonal_block(a), p.diagonal_block(a));
        let dw = wd
            .iter()
            .flatten()
            .zip(wj.iter().flatten())
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(
            dw <= 1e-14 * wj[0][0],
            "contact {a}: diagonal blocks differ by {dw:e}"
        );
        for k in op.row_ptr[a]..op.row_ptr[a + 1] {
            let b = op.cols[k] as usize;
            let kt = (op.row_ptr[b]..op.row_ptr[b + 1])
                .find(|&l| op.cols[l] as usize == a)
                .expect("symmetric pattern");
            for i in 0..3 {
                for j in 0..3 {
                    assert!(
                        (op.blocks[k][i][j] - op.blocks[kt][j][i]).abs() <= 1e-14,
                        "W not symmetric at ({a},{b})"
                    );
                }
            }
        }
    }
    // Walls (kinematic) couple nothing: a disc has at most 6 disc neighbours + walls, so a
    // block row holds at most 1 + 2·(6 + 2) blocks, far fewer than with walls coupling.
    let widest = (0..d.len())
        .map(|a| op.row_ptr[a + 1] - op.row_ptr[a])
        .max()
        .unwrap();
    assert!(widest <= 17, "block row with {widest} blocks");
}

#[test]
fn jacobian_and_delassus_forms_give_the_same_solution() {
    for (seed, opts) in [
        (21, RandomCcpOptions::packing(10, 10)),
        (
            22,
            RandomCcpOptions {
                mu_r: 0.0,
                cohesion: 2.0,
                cohesion_range: 1e-2,
                ..RandomCcpOptions::packing(10, 10)
            },
        ),
    ] {
        let p = random_ccp(seed, opts);
        let d = p.to_delassus();
        let (rj, ij) = solve_with(settings(1e-12), &p);
        let (rd, id) = solve_with(settings(1e-12), &d);
        assert_eq!(ij.status, Status::Converged, "{ij:?}");
        assert_eq!(id.status, Status::Converged, "{id:?}");
        let (ej, ed) = (residuals(&p, &rj).exact, residuals(&d, &rd).exact);
        assert!(ej <= 1e-10 && ed <= 1e-10, "exact residuals {ej:e} {ed:e}");
        // Same sweeps in the same order: the iterates agree up to roundoff.
        let diff = max_diff(&rj, &rd) / max_abs(&rj);
        eprintln!(
            "seed {seed}: sweeps {} vs {}, relative difference {diff:e}",
            ij.iterations, id.iterations
        );
        assert!(diff <= 1e-8, "seed {seed}: forms differ by {diff:e}");
        assert!(
            ij.iterations.abs_diff(id.iterations) <= 2,
            "{} vs {} sweeps",
            ij.iterations,
            id.iterations
        );
    }
}

#[test]
fn warm_start_from_the_solution_takes_one_sweep() {
    let p = random_ccp(31, RandomCcpOptions::packing(10, 10));
    for form in [p.clone(), p.to_delassus()] {
        let mut s = Nsgs::new(settings(1e-10));
        let mut r = vec![[0.0; 3]; p.len()];
        let first = s.solve(&form, &mut r).unwrap();
        assert_eq!(first.status, Status::Converged);
        assert!(first.iterations > 10, "problem too easy: {first:?}");
        let again = s.solve(&form, &mut r).unwrap();
        assert_eq!(again.status, Status::Converged, "{again:?}");
        assert_eq!(again.iterations, 1, "{again:?}");
        assert!(residuals(&form, &r).exact <= 1e-8);
        // Without warm start the impulses passed in are ignored.
        let mut cold = Nsgs::new(NsgsSettings {
            warm_start: false,
            ..settings(1e-10)
        });
        let mut r2 = r.clone();
        let info = cold.solve(&form, &mut r2).unwrap();
        assert_eq!(info.iterations, first.iterations);
    }
}

#[test]
fn random_order_is_deterministic_for_a_seed() {
    let p = random_ccp(41, RandomCcpOptions::packing(8, 8));
    let s = |seed| NsgsSettings {
        order: Order::Random { seed },
        ..settings(1e-10)
    };
    let (r1, i1) = solve_with(s(5), &p);
    // A reused solver (buffers from another problem) gives the same bits as a fresh one.
    let mut reused = Nsgs::new(s(5));
    let other = random_ccp(42, RandomCcpOptions::packing(9, 7));
    reused
        .solve(&other, &mut vec![[0.0; 3]; other.len()])
        .unwrap();
    let mut r2 = vec![[0.0; 3]; p.len()];
    let i2 = reused.solve(&p, &mut r2).unwrap();
    assert_eq!(i1.iterations, i2.iterations);
    assert!(
        r1.iter()
            .flatten()
            .zip(r2.iter().flatten())
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "not bit-identical"
    );
    let (r3, _) = solve_with(s(6), &p);
    assert!(
        r1.iter()
            .flatten()
            .zip(r3.iter().flatten())
            .any(|(a, b)| a.to_bits() != b.to_bits()),
        "seed has no effect"
    );
    let (rs, is) = solve_with(settings(1e-10), &p);
    assert_eq!(is.status, Status::Converged);
    assert!(
        max_diff(&rs, &r1) > 0.0,
        "random order equals sequential order"
    );
}

#[test]
fn invalid_input_is_an_error_not_a_panic() {
    let p = random_ccp(51, RandomCcpOptions::packing(4, 4));
    let mut nsgs = Nsgs::new(settings(1e-10));
    // NaN in the free velocity.
    let mut bad = p.clone();
    if let Operator::Jacobian(j) = &mut bad.op {
        j.v_free[4] = f64::NAN;
    }
    let err = nsgs.solve(&bad, &mut vec![[0.0; 3]; p.len()]).unwrap_err();
    assert!(matches!(err, SolveError::Problem(_)), "{err}");
    // NaN in a Delassus block.
    let mut bad = p.to_delassus();
    if let Operator::Delassus(d) = &mut bad.op {
        d.blocks[0][0][0] = f64::NAN;
    }
    assert!(matches!(
        nsgs.solve(&bad, &mut vec![[0.0; 3]; p.len()]),
        Err(SolveError::Problem(_))
    ));
    // NaN in the warm start.
    let mut r = vec![[0.0; 3]; p.len()];
    r[3][0] = f64::NAN;
    assert!(matches!(
        nsgs.solve(&p, &mut r),
        Err(SolveError::Problem(_))
    ));
    // Wrong impulse length.
    assert!(matches!(
        nsgs.solve(&p, &mut vec![[0.0; 3]; p.len() + 1]),
        Err(SolveError::ImpulseLength { .. })
    ));
    // Bad settings.
    for s in [
        NsgsSettings {
            tol: 0.0,
            ..settings(1e-10)
        },
        NsgsSettings {
            tol: f64::NAN,
            ..settings(1e-10)
        },
        NsgsSettings {
            max_iter: 0,
            ..settings(1e-10)
        },
        NsgsSettings {
            relaxation: 2.0,
            ..settings(1e-10)
        },
        NsgsSettings {
            relaxation: 0.0,
            ..settings(1e-10)
        },
    ] {
        assert!(s.validate().is_err(), "{s:?}");
        let err = Nsgs::new(s)
            .solve(&p, &mut vec![[0.0; 3]; p.len()])
            .unwrap_err();
        assert!(matches!(err, SolveError::Settings(_)), "{err}");
    }
}

/// One movable disc (body 1) resting on a kinematic floor (body 0), plus a second disc.
fn two_contacts(b1: f64, v_free_y: f64) -> Ccp {
    let law = ContactLaw::new(0.3, 0.0, 0.0);
    let jac = [
        [0.0, -1.0, 0.0, 0.0, 1.0, 0.0],
        [1.0, 0.0, 0.0, -1.0, 0.0, -1.0],
        [0.0; 6],
    ];
    Ccp {
        laws: vec![law, law],
        op: Operator::Jacobian(JacobianOp {
            inv_mass: vec![0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 1.0, 1.0, 2.0],
            v_free: vec![0.0, 0.0, 0.0, 0.1, v_free_y, 0.0, 0.0, -1.0, 0.0],
            bodies: vec![[0, 1], [0, 2]],
            jac: vec![jac, jac],
            b: vec![[0.0; 3], [b1, 0.0, 0.0]],
        }),
    }
}

#[test]
fn failures_are_statuses() {
    // A tiny problem with a known answer: the disc on the floor stops, friction holds it.
    let p = two_contacts(0.0, -1.0);
    let (r, info) = solve_with(settings(1e-12), &p);
    assert_eq!(info.status, Status::Converged);
    assert!(
        (r[0][0] - 1.0).abs() < 1e-12 && (r[0][1] - 0.1 / 3.0).abs() < 1e-12,
        "{r:?}"
    );
    // Valid (finite) data whose velocities overflow: a numerical failure at that contact.
    let p = two_contacts(-1.7e308, -1.7e308);
    let mut r = vec![[0.0; 3]; 2];
    let info = Nsgs::new(settings(1e-10)).solve(&p, &mut r).unwrap();
    assert_eq!(info.status, Status::NumericalFailure, "{info:?}");
    assert_eq!(info.failed_contact, Some(0));
    // The iteration cap: a status with the criterion value.
    let p = random_ccp(61, RandomCcpOptions::packing(10, 10));
    let (_, info) = solve_with(
        NsgsSettings {
            max_iter: 3,
            ..settings(1e-10)
        },
        &p,
    );
    assert_eq!(info.status, Status::MaxIterations);
    assert_eq!(info.iterations, 3);
    assert!(
        info.solver_residual > 1e-10 && info.solver_residual.is_finite(),
        "{info:?}"
    );
    // No contacts: trivially converged.
    let empty = Ccp {
        laws: vec![],
        op: Operator::Jacobian(JacobianOp::default()),
    };
    let info = Nsgs::new(settings(1e-10)).solve(&empty, &mut []).unwrap();
    assert_eq!(info.status, Status::Converged);
}

#[test]
fn local_solver_public_entry_handles_an_open_contact() {
    let law = ContactLaw::new(0.5, 0.1, 0.0);
    let w = [[2.0, 0.0, 0.0], [0.0, 3.0, 1.0], [0.0, 1.0, 4.0]];
    assert_eq!(solve_local(&law, &w, [0.5, -1.0, 2.0]), [0.0; 3]);
    // Pressed and fully stuck: u = 0.
    let r = solve_local(&law, &w, [-2.0, 0.1, 0.01]);
    let u: Vec<f64> = (0..3)
        .map(|i| (0..3).map(|k| w[i][k] * r[k]).sum::<f64>() + [-2.0, 0.1, 0.01][i])
        .collect();
    assert!(u.iter().all(|x| x.abs() < 1e-15), "{u:?}");
}

#[test]
fn symmetric_order_sweeps_forward_then_backward() {
    let p = random_ccp(43, RandomCcpOptions::packing(8, 8));
    let s = |order, max_iter| NsgsSettings {
        order,
        max_iter,
        ..settings(1e-14)
    };
    let bits = |r: &[[f64; 3]]| r.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    // The first sweep is the forward one ...
    let (a1, _) = solve_with(s(Order::Symmetric, 1), &p);
    let (b1, _) = solve_with(s(Order::Sequential, 1), &p);
    assert_eq!(bits(&a1), bits(&b1));
    // ... the second runs backward, so the iterates part.
    let (a2, _) = solve_with(s(Order::Symmetric, 2), &p);
    let (b2, _) = solve_with(s(Order::Sequential, 2), &p);
    assert!(max_diff(&a2, &b2) > 0.0, "second sweep is not reversed");
    // And it converges.
    let conv = NsgsSettings {
        order: Order::Symmetric,
        ..settings(1e-10)
    };
    let (r, info) = solve_with(conv, &p);
    assert_eq!(info.status, Status::Converged, "{info:?}");
    assert!(residuals(&p, &r).exact_max <= 1e-10);
}

#[test]
fn focus_sweeps_keep_the_convergence_guarantee_and_determinism() {
    for (seed, opts) in [
        (51, RandomCcpOptions::packing(10, 10)),
        (
            52,
            RandomCcpOptions {
                cohesion: 1.0,
                cohesion_range: 5e-3,
                mixed_rows: true,
                ..RandomCcpOptions::packing(12, 9)
            },
        ),
    ] {
        let p = random_ccp(seed, opts);
        let s = |focus| NsgsSettings {
            focus,
            ..settings(1e-8)
        };
        let (r0, i0) = solve_with(s(0), &p);
        let (r1, i1) = solve_with(s(3), &p);
        let (r2, i2) = solve_with(s(3), &p);
        for (r, i) in [(&r0, &i0), (&r1, &i1)] {
            assert_eq!(i.status, Status::Converged, "seed {seed}: {i:?}");
            assert!(residuals(&p, r).exact_max <= 1e-8, "seed {seed}");
        }
        assert_eq!(i1.iterations, i2.iterations);
        assert!(
            r1.iter()
                .flatten()
                .zip(r2.iter().flatten())
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "focus sweeps not deterministic"
        );
        // The focus ran on these problems, and its work is reported (sweep equivalents beyond
        // the full sweeps).
        assert!(i1.detail.contains("focus"), "focus never ran: {i1:?}");
        assert!(i1.inner_iterations > i1.iterations, "{i1:?}");
        eprintln!(
            "seed {seed}: plain {} sweeps, focus {} sweeps + {}",
            i0.iterations, i1.iterations, i1.detail
        );
        // The Delassus form has no focus: same bits as plain.
        let d = p.to_delassus();
        let (a, _) = solve_with(s(0), &d);
        let (b, _) = solve_with(s(3), &d);
        assert!(max_diff(&a, &b) == 0.0);
    }
}
