//! Measurements quoted in notes/clarabel.md (ignored by default: they print, they do not
//! assert). Run with
//!
//! ```text
//! cargo test --release -p ccp-solvers --test clarabel_measure -- --ignored --nocapture --test-threads 1
//! ```

use ccp_solvers::clarabel::{Clarabel, ClarabelSettings, Form, LinearSolver};
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
use ccp_solvers::{Ccp, Solver, residuals};

fn row(label: &str, p: &Ccp, s: &mut dyn Solver) {
    let mut r = vec![[0.0; 3]; p.len()];
    let info = s.solve(p, &mut r).expect("valid problem");
    let res = residuals(p, &r);
    println!(
        "{label:<34} {:<12} outer {:>4} inner {:>5}  exact {:>8.1e}  relaxed {:>8.1e}  {:>8.3} s  {}",
        info.status.as_str(),
        info.iterations,
        info.inner_iterations,
        res.exact,
        res.relaxed,
        info.time_s,
        info.detail
    );
}

/// One ~1100-contact packing (20×20 discs, μ = 0.3, μ_R = 0.2): NSGS vs Clarabel.
#[test]
#[ignore]
fn packing_20x20() {
    for seed in [0u64, 1] {
        let p = random_ccp(seed, RandomCcpOptions::packing(20, 20));
        println!(
            "packing 20x20 seed {seed}: {} contacts, {} rows",
            p.len(),
            p.row_count()
        );
        row(
            "nsgs tol 1e-10",
            &p,
            &mut Nsgs::new(NsgsSettings {
                tol: 1e-10,
                max_iter: 100_000,
                ..Default::default()
            }),
        );
        for (form, ls) in [
            (Form::Primal, LinearSolver::Qdldl),
            (Form::Primal, LinearSolver::Faer),
            (Form::Dual, LinearSolver::Qdldl),
            (Form::Dual, LinearSolver::Faer),
        ] {
            let s = ClarabelSettings {
                form,
                linear_solver: ls,
                exact: false,
                ..Default::default()
            };
            row("clarabel-relaxed", &p, &mut Clarabel::new(s));
        }
        for ls in [LinearSolver::Qdldl, LinearSolver::Faer] {
            let s = ClarabelSettings {
                linear_solver: ls,
                ..Default::default()
            };
            row("clarabel (exact, tol 1e-9)", &p, &mut Clarabel::new(s));
        }
    }
}

/// Robustness of the fixed point on 48 small packings (6 material sets × 8 seeds), for the
/// default and for the plain (undamped, cold) iteration.
#[test]
#[ignore]
fn fixed_point_robustness() {
    let sets = [
        (
            "plain",
            RandomCcpOptions {
                mu_r: 0.0,
                ..RandomCcpOptions::packing(4, 4)
            },
        ),
        ("rolling", RandomCcpOptions::packing(4, 4)),
        (
            "cohesion 1e3",
            RandomCcpOptions {
                cohesion: 1e3,
                ..RandomCcpOptions::packing(4, 4)
            },
        ),
        (
            "mixed rows",
            RandomCcpOptions {
                mixed_rows: true,
                wall_mu: 0.5,
                cohesion: 10.0,
                ..RandomCcpOptions::packing(4, 4)
            },
        ),
        (
            "mu 1, mu_r 0.5",
            RandomCcpOptions {
                mu: 1.0,
                mu_r: 0.5,
                ..RandomCcpOptions::packing(4, 4)
            },
        ),
        ("6x6", RandomCcpOptions::packing(6, 6)),
    ];
    for (label, base) in [
        (
            "default (warm start q, adaptive θ ≤ 1)",
            ClarabelSettings::default(),
        ),
        (
            "cold s0 = 0, adaptive θ ≤ 1",
            ClarabelSettings {
                warm_start: false,
                ..Default::default()
            },
        ),
        (
            "cold s0 = 0, adaptive θ ≤ 0.5",
            ClarabelSettings {
                warm_start: false,
                relaxation: 0.5,
                ..Default::default()
            },
        ),
    ] {
        println!("{label}");
        for (name, o) in &sets {
            let mut line = String::new();
            let (mut conv, mut outer, mut inner, mut nsgs_conv) = (0, 0, 0, 0);
            for seed in 0..8u64 {
                let p = random_ccp(seed, o.clone());
                let mut r = vec![[0.0; 3]; p.len()];
                let info = Clarabel::new(base.clone())
                    .solve(&p, &mut r)
                    .expect("valid");
                if info.status.is_converged() {
                    conv += 1;
                    outer += info.iterations;
                    inner += info.inner_iterations;
                } else {
                    line += &format!(
                        " seed {seed}: {} {:.0e};",
                        info.status.as_str(),
                        info.solver_residual
                    );
                }
                let mut rn = vec![[0.0; 3]; p.len()];
                let s = NsgsSettings {
                    tol: 1e-10,
                    max_iter: 100_000,
                    ..Default::default()
                };
                if Nsgs::new(s)
                    .solve(&p, &mut rn)
                    .expect("valid")
                    .status
                    .is_converged()
                {
                    nsgs_conv += 1;
                }
            }
            let c = conv.max(1) as f64;
            println!(
                "  {name:<16} converged {conv}/8 (nsgs {nsgs_conv}/8), mean outer {:.0}, inner {:.0};{line}",
                outer as f64 / c,
                inner as f64 / c
            );
        }
    }
}

/// The sliding disc of `clarabel_basic.rs` (μ = 0.5, v_x = 1, gravity impulse 0.1 into the
/// floor): relaxed vs exact, and the fixed-point iterations for a few μ.
#[test]
#[ignore]
fn sliding_disc() {
    use ccp_solvers::{ContactLaw, JacobianOp, Operator};
    use std::f64::consts::PI;
    for mu in [0.1, 0.5, 1.0, 2.0] {
        let p = Ccp {
            laws: vec![ContactLaw::new(mu, 0.0, 0.0)],
            op: Operator::Jacobian(JacobianOp {
                inv_mass: vec![0.0, 0.0, 0.0, 1.0 / PI, 1.0 / PI, 2.0 / PI],
                v_free: vec![0.0, 0.0, 0.0, 1.0, -0.1, 0.0],
                bodies: vec![[0, 1]],
                jac: vec![[
                    [0.0, -1.0, 0.0, 0.0, 1.0, 0.0],
                    [1.0, 0.0, 0.0, -1.0, 0.0, -1.0],
                    [0.0; 6],
                ]],
                b: vec![[0.0; 3]],
            }),
        };
        for (label, s) in [
            (
                "relaxed",
                ClarabelSettings {
                    exact: false,
                    ..Default::default()
                },
            ),
            (
                "exact, cold (s0 = 0)",
                ClarabelSettings {
                    warm_start: false,
                    ..Default::default()
                },
            ),
            ("exact, default", ClarabelSettings::default()),
        ] {
            let mut r = vec![[0.0; 3]];
            let info = Clarabel::new(s).solve(&p, &mut r).expect("valid");
            let u = p.velocities(&r);
            println!(
                "mu {mu:<4} {label:<22} {:<10} outer {:>3} inner {:>4}  u_n {:>10.3e}  u_t {:>8.5}  mu|u_t| {:.5}  r = ({:.6}, {:.6})",
                info.status.as_str(),
                info.iterations,
                info.inner_iterations,
                u[0][0],
                u[0][1],
                mu * u[0][1].abs(),
                r[0][0],
                r[0][1]
            );
        }
    }
}
