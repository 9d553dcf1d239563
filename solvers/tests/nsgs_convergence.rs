//! NSGS converges to the requested tolerance on random disc-packing CCPs, judged by the
//! solver-independent residuals of `ccp_solvers::residuals`.

use ccp_solvers::nsgs::{Nsgs, NsgsSettings, Order};
use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
use ccp_solvers::{Ccp, Solver, Status, residuals};

fn solve(p: &Ccp, settings: NsgsSettings) -> (Vec<[f64; 3]>, ccp_solvers::SolveInfo) {
    let mut r = vec![[0.0; 3]; p.len()];
    let info = Nsgs::new(settings).solve(p, &mut r).expect("valid problem");
    (r, info)
}

fn check_converges(name: &str, opts: RandomCcpOptions, seed: u64) {
    let p = random_ccp(seed, opts);
    assert!(p.len() >= 200, "{name}: only {} contacts", p.len());
    let settings = NsgsSettings {
        tol: 1e-10,
        max_iter: 20_000,
        ..Default::default()
    };
    let (r, info) = solve(&p, settings);
    let res = residuals(&p, &r);
    eprintln!(
        "{name}: {} contacts, {} rows, {info:?}, exact {:e} exact_max {:e}",
        p.len(),
        p.row_count(),
        res.exact,
        res.exact_max
    );
    assert_eq!(info.status, Status::Converged, "{name}: {info:?}");
    assert!(info.solver_residual <= 1e-10, "{name}: {info:?}");
    assert!(res.exact <= 1e-8, "{name}: exact residual {:e}", res.exact);
    assert!(
        res.exact_max <= 1e-8,
        "{name}: exact max residual {:e}",
        res.exact_max
    );
    assert!(
        res.max_cone_violation <= 1e-12 * r.iter().map(|x| x[0]).fold(1.0, f64::max),
        "{name}: {res:?}"
    );
    // Non-trivial: a good share of the contacts carry load, some slide or roll.
    let closed = r.iter().filter(|x| x[0] > 0.0).count();
    let u = p.velocities(&r);
    let moving = |k: usize| {
        u.iter()
            .zip(&r)
            .filter(|(u, r)| r[0] > 0.0 && u[k].abs() > 1e-6)
            .count()
    };
    let (sliding, rolling) = (moving(1), moving(2));
    eprintln!("{name}: closed {closed}, sliding {sliding}, rolling {rolling}");
    assert!(
        closed * 4 >= p.len(),
        "{name}: only {closed} closed contacts of {}",
        p.len()
    );
}

#[test]
fn converges_with_friction_and_rolling() {
    check_converges("ntr", RandomCcpOptions::packing(12, 12), 1);
}

#[test]
fn converges_without_rolling() {
    check_converges(
        "nt",
        RandomCcpOptions {
            mu_r: 0.0,
            ..RandomCcpOptions::packing(12, 12)
        },
        2,
    );
}

#[test]
fn converges_with_cohesion() {
    let opts = RandomCcpOptions {
        cohesion: 5.0,
        cohesion_range: 1e-2,
        ..RandomCcpOptions::packing(12, 12)
    };
    check_converges("cohesive", opts.clone(), 3);
    // The shift matters: some contacts hold in tension (physical r_n < 0 while closed).
    let p = random_ccp(3, opts);
    let (r, _) = solve(
        &p,
        NsgsSettings {
            tol: 1e-10,
            max_iter: 20_000,
            ..Default::default()
        },
    );
    let tension = p
        .physical_impulses(&r)
        .iter()
        .zip(&r)
        .filter(|(x, y)| x[0] < 0.0 && y[0] > 0.0)
        .count();
    assert!(tension >= 10, "only {tension} contacts in cohesive tension");
}

#[test]
fn converges_with_mixed_rows_walls_and_fixed_discs() {
    let opts = RandomCcpOptions {
        mixed_rows: true,
        wall_mu: 0.5,
        wall_mu_r: 0.1,
        fixed_fraction: 0.5,
        cohesion: 1.0,
        cohesion_range: 5e-3,
        ..RandomCcpOptions::packing(12, 12)
    };
    check_converges("mixed", opts, 4);
}

#[test]
fn converges_in_random_order_with_relaxation() {
    let p = random_ccp(5, RandomCcpOptions::packing(10, 10));
    for (order, omega) in [
        (Order::Random { seed: 9 }, 1.0),
        (Order::Symmetric, 1.0),
        (Order::Sequential, 0.8),
        (Order::Random { seed: 1 }, 1.3),
    ] {
        let settings = NsgsSettings {
            tol: 1e-10,
            max_iter: 20_000,
            order,
            relaxation: omega,
            ..Default::default()
        };
        let (r, info) = solve(&p, settings);
        let res = residuals(&p, &r);
        eprintln!("{order:?} ω={omega}: {info:?} exact {:e}", res.exact);
        assert_eq!(
            info.status,
            Status::Converged,
            "{order:?} ω={omega}: {info:?}"
        );
        assert!(res.exact <= 1e-8, "{order:?} ω={omega}: {:e}", res.exact);
    }
}
