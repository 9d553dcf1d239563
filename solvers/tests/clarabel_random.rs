//! Clarabel on random disc packings (`ccp_solvers::testing::random_ccp`, ≈ 44 contacts on 16
//! discs inside four walls) and on small towers with unique impulses: exact-law residual,
//! agreement with tight NSGS, primal vs dual form, QDLDL vs faer, the Delassus form, and
//! honest statuses where the fixed point fails.

use ccp_solvers::clarabel::{Clarabel, ClarabelSettings, Form, LinearSolver};
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
use ccp_solvers::{
    Ccp, ContactLaw, DOF, JacobianOp, N, Operator, SolveInfo, Solver, Status, residuals,
};

fn clarabel(settings: ClarabelSettings, p: &Ccp) -> (Vec<[f64; 3]>, SolveInfo) {
    let mut r = vec![[0.0; 3]; p.len()];
    let info = Clarabel::new(settings)
        .solve(p, &mut r)
        .expect("valid problem");
    (r, info)
}

fn nsgs(p: &Ccp) -> Vec<[f64; 3]> {
    let mut r = vec![[0.0; 3]; p.len()];
    let s = NsgsSettings {
        tol: 1e-12,
        max_iter: 100_000,
        ..Default::default()
    };
    let info = Nsgs::new(s).solve(p, &mut r).expect("valid problem");
    assert_eq!(
        info.status,
        Status::Converged,
        "tight NSGS reference: {info:?}"
    );
    r
}

fn norm2(v: &[[f64; 3]]) -> f64 {
    v.iter().flatten().map(|x| x * x).sum::<f64>().sqrt()
}

fn max_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs()))
        .fold(0.0, f64::max)
}

/// The residual's normalisation `max(‖r‖, ‖u‖, ‖q‖)`: differences are measured against it so
/// that cohesive problems (large q and r, small u) are judged like the others.
fn scale(p: &Ccp, r: &[[f64; 3]]) -> f64 {
    norm2(r).max(norm2(&p.velocities(r))).max(norm2(&p.q()))
}

/// Two seeds per material set among seeds 0–2, on all of which the fixed point converges with
/// the default settings (seeds where it does not: `failures_are_reported`, notes/clarabel.md).
fn converging_cases() -> Vec<(&'static str, RandomCcpOptions, u64)> {
    let plain = RandomCcpOptions {
        mu_r: 0.0,
        ..RandomCcpOptions::packing(4, 4)
    };
    let rolling = RandomCcpOptions::packing(4, 4);
    let cohesion = RandomCcpOptions {
        cohesion: 1e3,
        ..RandomCcpOptions::packing(4, 4)
    };
    let mixed = RandomCcpOptions {
        mixed_rows: true,
        wall_mu: 0.5,
        cohesion: 10.0,
        ..RandomCcpOptions::packing(4, 4)
    };
    vec![
        ("plain", plain.clone(), 0),
        ("plain", plain, 1),
        ("rolling", rolling.clone(), 0),
        ("rolling", rolling, 1),
        ("cohesion", cohesion.clone(), 0),
        ("cohesion", cohesion, 2),
        ("mixed", mixed.clone(), 0),
        ("mixed", mixed, 2),
    ]
}

#[test]
fn exact_law_reaches_tolerance_and_agrees_with_nsgs() {
    for (name, o, seed) in converging_cases() {
        let p = random_ccp(seed, o);
        let (r, info) = clarabel(ClarabelSettings::default(), &p);
        let res = residuals(&p, &r);
        assert_eq!(info.status, Status::Converged, "{name}/{seed}: {info:?}");
        assert!(
            res.exact <= 1e-8,
            "{name}/{seed}: exact residual {:e}",
            res.exact
        );
        assert_eq!(info.solver_residual, res.exact);
        assert!(
            info.inner_iterations >= info.iterations * 5,
            "{name}/{seed}: {info:?}"
        );
        let rn = nsgs(&p);
        let du = max_diff(&p.velocities(&r), &p.velocities(&rn));
        assert!(
            du <= 1e-7 * scale(&p, &rn),
            "{name}/{seed}: contact velocities differ by {du:e}"
        );
    }
}

#[test]
fn primal_and_dual_forms_agree() {
    for (name, o, seed) in converging_cases().into_iter().step_by(2) {
        let p = random_ccp(seed, o);
        let (rp, ip) = clarabel(
            ClarabelSettings {
                form: Form::Primal,
                ..Default::default()
            },
            &p,
        );
        let (rd, id) = clarabel(
            ClarabelSettings {
                form: Form::Dual,
                ..Default::default()
            },
            &p,
        );
        assert!(
            ip.status.is_converged() && id.status.is_converged(),
            "{name}/{seed}: {ip:?} {id:?}"
        );
        assert!(id.detail.starts_with("dual/"));
        let du = max_diff(&p.velocities(&rp), &p.velocities(&rd));
        assert!(du <= 1e-7 * scale(&p, &rp), "{name}/{seed}: {du:e}");
        // The relaxed problem is convex with the same optimal u in both forms.
        let relaxed = ClarabelSettings {
            exact: false,
            ..Default::default()
        };
        let (rp, ip) = clarabel(
            ClarabelSettings {
                form: Form::Primal,
                ..relaxed.clone()
            },
            &p,
        );
        let (rd, id) = clarabel(
            ClarabelSettings {
                form: Form::Dual,
                ..relaxed
            },
            &p,
        );
        assert!(
            ip.status.is_converged() && id.status.is_converged(),
            "{name}/{seed}: {ip:?} {id:?}"
        );
        let du = max_diff(&p.velocities(&rp), &p.velocities(&rd));
        assert!(du <= 1e-8 * scale(&p, &rp), "{name}/{seed}: relaxed {du:e}");
        assert!(residuals(&p, &rp).relaxed <= 1e-9 && residuals(&p, &rd).relaxed <= 1e-9);
    }
}

#[test]
fn qdldl_and_faer_agree() {
    for (name, o, seed) in converging_cases().into_iter().skip(1).step_by(2) {
        let p = random_ccp(seed, o);
        let (ra, ia) = clarabel(
            ClarabelSettings {
                linear_solver: LinearSolver::Qdldl,
                ..Default::default()
            },
            &p,
        );
        let (rb, ib) = clarabel(
            ClarabelSettings {
                linear_solver: LinearSolver::Faer,
                ..Default::default()
            },
            &p,
        );
        assert!(
            ia.status.is_converged() && ib.status.is_converged(),
            "{name}/{seed}: {ia:?} {ib:?}"
        );
        assert_eq!(ib.detail, "primal/faer");
        let du = max_diff(&p.velocities(&ra), &p.velocities(&rb));
        assert!(du <= 1e-7 * scale(&p, &ra), "{name}/{seed}: {du:e}");
    }
}

/// The relaxed solution satisfies the associated law: u ∈ K*, so every contact dilates by at
/// least μ|u_t| + μ_R|u_r|, with equality where it pushes (r̃_n > 0).
#[test]
fn relaxed_solution_dilates() {
    let p = random_ccp(1, RandomCcpOptions::packing(4, 4));
    let (r, info) = clarabel(
        ClarabelSettings {
            exact: false,
            ..Default::default()
        },
        &p,
    );
    assert_eq!(info.status, Status::Converged);
    assert_eq!(info.iterations, 1);
    let u = p.velocities(&r);
    let sc = scale(&p, &r);
    let mut active = 0;
    for ((ua, ra), l) in u.iter().zip(&r).zip(&p.laws) {
        let s = l.mu * ua[1].abs() + l.mu_r * ua[2].abs();
        assert!(ua[N] >= s - 1e-8 * sc, "u = {ua:?} outside K*");
        if ra[N] > 1e-6 * sc {
            active += 1;
            assert!(
                (ua[N] - s).abs() <= 1e-7 * sc,
                "active contact: u_n = {} vs μ|u_t| + μ_R|u_r| = {s}",
                ua[N]
            );
        }
    }
    assert!(active > 10, "{active} active contacts");
    assert!(
        residuals(&p, &r).exact > 1e-4,
        "the relaxed solution is not an exact-law solution"
    );
}

/// A Delassus-form problem (`Ccp::to_delassus`) is solved in the dual form (Auto) and agrees
/// with the primal solution of the Jacobian form.
#[test]
fn delassus_form_agrees() {
    let (_, o, seed) = converging_cases().swap_remove(2);
    let p = random_ccp(seed, o);
    let d = p.to_delassus();
    let (rj, ij) = clarabel(ClarabelSettings::default(), &p);
    let (rd, id) = clarabel(ClarabelSettings::default(), &d);
    assert!(
        ij.status.is_converged() && id.status.is_converged(),
        "{ij:?} {id:?}"
    );
    assert!(id.detail.starts_with("dual/"));
    let du = max_diff(&p.velocities(&rj), &d.velocities(&rd));
    assert!(du <= 1e-7 * scale(&p, &rj), "{du:e}");
}

/// SplitMix64, for the towers.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A leaning tower of `n` discs on a kinematic floor: contacts floor–0, 0–1, ..., with
/// friction and rolling resistance, so rows = 3n = movable dofs: `W` is non-singular and the
/// impulses are unique. Random free velocities, compressive on average; optional cohesion.
fn tower(seed: u64, n: usize, cohesion: f64) -> Ccp {
    let mut rng = Rng(seed);
    let mut inv_mass = vec![0.0; DOF];
    let mut v_free = vec![0.0; DOF];
    let mut radius = vec![0.0];
    for _ in 0..n {
        let rad = 0.8 + 0.4 * rng.next();
        let m = std::f64::consts::PI * rad * rad;
        inv_mass.extend([1.0 / m, 1.0 / m, 2.0 / (m * rad * rad)]);
        v_free.extend([
            0.6 * (rng.next() - 0.5),
            -0.3 - 0.3 * rng.next(),
            rng.next() - 0.5,
        ]);
        radius.push(rad);
    }
    let (mut laws, mut bodies, mut jac, mut b) = (vec![], vec![], vec![], vec![]);
    for k in 0..n {
        let angle = if k == 0 {
            0.0
        } else {
            0.5 * (rng.next() - 0.5)
        };
        let nrm = [-angle.sin(), angle.cos()];
        let t = [-nrm[1], nrm[0]];
        let (ri, rj) = (radius[k], radius[k + 1]);
        jac.push([
            [-nrm[0], -nrm[1], 0.0, nrm[0], nrm[1], 0.0],
            [-t[0], -t[1], -ri, t[0], t[1], -rj],
            [0.0, 0.0, -1.0, 0.0, 0.0, 1.0],
        ]);
        bodies.push([k as u32, k as u32 + 1]);
        b.push([0.05 * rng.next(), 0.0, 0.0]);
        laws.push(ContactLaw::new(
            0.2 + 0.6 * rng.next(),
            0.05 + 0.1 * rng.next(),
            cohesion,
        ));
    }
    // Cohesion: v_free −= c M⁻¹ H_nᵀ (the shift folded into the free momentum).
    for (a, &[bi, bj]) in bodies.iter().enumerate() {
        for (k, &h) in jac[a][N].iter().enumerate() {
            let d = if k < DOF {
                bi as usize * DOF + k
            } else {
                bj as usize * DOF + k - DOF
            };
            v_free[d] -= cohesion * inv_mass[d] * h;
        }
    }
    Ccp {
        laws,
        op: Operator::Jacobian(JacobianOp {
            inv_mass,
            v_free,
            bodies,
            jac,
            b,
        }),
    }
}

#[test]
fn towers_unique_impulses_agree_with_nsgs() {
    let mut slipping = 0;
    for seed in 0..6 {
        for cohesion in [0.0, 50.0] {
            let p = tower(seed, 4, cohesion);
            assert!(p.validate().is_ok());
            let (r, info) = clarabel(ClarabelSettings::default(), &p);
            assert_eq!(
                info.status,
                Status::Converged,
                "tower {seed}/{cohesion}: {info:?}"
            );
            assert!(residuals(&p, &r).exact <= 1e-8);
            let rn = nsgs(&p);
            let sc = scale(&p, &rn);
            let (du, dr) = (
                max_diff(&p.velocities(&r), &p.velocities(&rn)),
                max_diff(&r, &rn),
            );
            assert!(
                du <= 1e-7 * sc && dr <= 1e-7 * sc,
                "tower {seed}/{cohesion}: du {du:e}, dr {dr:e}"
            );
            slipping += info.iterations.min(2) - 1;
        }
    }
    assert!(
        slipping >= 3,
        "too few towers exercise the fixed point ({slipping})"
    );
}

/// Where the fixed point does not converge, the status says so and the reported residual is
/// the true one.
#[test]
fn failures_are_reported() {
    let p = random_ccp(
        3,
        RandomCcpOptions {
            mu_r: 0.0,
            ..RandomCcpOptions::packing(4, 4)
        },
    );
    let (r, info) = clarabel(ClarabelSettings::default(), &p);
    let res = residuals(&p, &r).exact;
    if info.status.is_converged() {
        assert!(res <= 1e-9);
    } else {
        assert!(
            matches!(info.status, Status::Stalled | Status::MaxIterations),
            "{info:?}"
        );
        assert_eq!(info.solver_residual, res);
        assert!(res > 1e-9);
    }
    // A packing squeezed by walls with no room left: no velocity field satisfies the
    // constraints, Clarabel reports infeasibility instead of a wrong answer.
    // Frictionless, so the relaxed and exact laws coincide and infeasibility is geometric.
    let o = RandomCcpOptions {
        mu: 0.0,
        mu_r: 0.0,
        ..RandomCcpOptions::packing(2, 2)
    };
    let p = random_ccp(0, o.clone());
    for form in [Form::Primal, Form::Dual] {
        let (_, info) = clarabel(
            ClarabelSettings {
                form,
                exact: false,
                ..Default::default()
            },
            &p,
        );
        assert_eq!(info.status, Status::Infeasible, "{form:?}: {info:?}");
    }
    // With friction the exact solver tries to restore feasibility, then gives up honestly.
    let p = random_ccp(
        0,
        RandomCcpOptions {
            mu: 0.3,
            wall_mu: 0.3,
            ..o
        },
    );
    let (_, info) = clarabel(ClarabelSettings::default(), &p);
    assert_eq!(info.status, Status::Infeasible, "{info:?}");
    assert!(
        info.iterations > 1,
        "feasibility restoration was attempted: {info:?}"
    );
}
