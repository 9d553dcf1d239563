//! Clarabel on hand-built problems: a disc on a floor (resting, sliding, rolling), the
//! recovery of impulses from the duals, forms and backends, statuses and bad input.

mod common;

use ccp_solvers::clarabel::{Clarabel, ClarabelSettings, Form, LinearSolver};
use ccp_solvers::{
    Ccp, ContactLaw, DelassusOp, JacobianOp, N, Operator, R, SolveError, Solver, Status, T,
    residuals,
};
use common::disc_on_floor;
use std::f64::consts::PI;

fn solve(settings: ClarabelSettings, p: &Ccp) -> (Vec<[f64; 3]>, ccp_solvers::SolveInfo) {
    let mut r = vec![[0.0; 3]; p.len()];
    let info = Clarabel::new(settings)
        .solve(p, &mut r)
        .expect("valid problem");
    (r, info)
}

fn exact() -> ClarabelSettings {
    ClarabelSettings {
        tol: 1e-10,
        ..Default::default()
    }
}

fn relaxed() -> ClarabelSettings {
    ClarabelSettings {
        exact: false,
        tol: 1e-10,
        ..Default::default()
    }
}

#[test]
fn names_and_detail() {
    assert_eq!(Clarabel::new(exact()).name(), "clarabel");
    assert_eq!(Clarabel::new(relaxed()).name(), "clarabel-relaxed");
    let p = disc_on_floor([0.0, -0.1, 0.0], ContactLaw::new(0.5, 0.0, 0.0), 0.0);
    let (_, info) = solve(exact(), &p);
    assert_eq!(info.detail, "primal/qdldl");
    let s = ClarabelSettings {
        form: Form::Dual,
        linear_solver: LinearSolver::Faer,
        ..exact()
    };
    let (_, info) = solve(s, &p);
    assert_eq!(info.detail, "dual/faer");
}

/// Resting disc: r_n = m g h, no friction, u = 0; the impulse sign comes out of the duals.
#[test]
fn resting_disc_impulse_from_duals() {
    let p = disc_on_floor([0.0, -0.1, 0.0], ContactLaw::new(0.5, 0.0, 0.0), 0.0);
    for form in [Form::Primal, Form::Dual] {
        let (r, info) = solve(ClarabelSettings { form, ..exact() }, &p);
        assert_eq!(info.status, Status::Converged, "{form:?}: {info:?}");
        assert!((r[0][N] - 0.1 * PI).abs() < 1e-8, "{form:?}: r = {r:?}");
        assert!(r[0][T].abs() < 1e-8, "{form:?}: r = {r:?}");
        let u = p.velocities(&r);
        assert!(
            u[0][N].abs() < 1e-8 && u[0][T].abs() < 1e-8,
            "{form:?}: u = {u:?}"
        );
    }
}

/// A positive gap term lets the disc approach without impulse: u_n = b + v_n ≥ 0 stays open.
#[test]
fn open_contact_has_no_impulse() {
    let p = disc_on_floor([0.3, -0.1, 0.0], ContactLaw::new(0.5, 0.0, 0.0), 0.5);
    let (r, info) = solve(exact(), &p);
    assert_eq!(info.status, Status::Converged);
    assert!(r[0].iter().all(|x| x.abs() < 1e-8), "r = {r:?}");
    assert_eq!(
        info.iterations, 1,
        "no sliding contact, the relaxed solution is exact"
    );
}

/// THE SLIDING BLOCK TEST. Disc sliding at v_x = 1 with gravity impulse −0.1 into the floor,
/// μ = 0.5. With W_nn = 1/π, W_tt = 1/π + R²/I = 3/π, W_nt = 0, q = (−0.1, −1):
/// - exact law: the contact stays closed, u_n = 0, r_n = 0.1π, r_t = μ r_n,
///   u_t = −1 + (3/π) μ r_n = −0.85;
/// - relaxed (associated) law: the velocity is normal to the sliding face of K, so
///   u_n = μ|u_t| > 0 (dilatancy): with x = r_n/π, x − 0.1 = μ(1 − 3μx),
///   x = (0.1 + μ)/(1 + 3μ²), u_t = −1 + 3μx, u_n = μ|u_t|.
#[test]
fn sliding_disc_relaxed_dilates_exact_does_not() {
    let mu = 0.5;
    let p = disc_on_floor([1.0, -0.1, 0.0], ContactLaw::new(mu, 0.0, 0.0), 0.0);
    for form in [Form::Primal, Form::Dual] {
        let (r, info) = solve(ClarabelSettings { form, ..relaxed() }, &p);
        assert_eq!(info.status, Status::Converged, "{form:?}: {info:?}");
        let u = p.velocities(&r);
        let x = (0.1 + mu) / (1.0 + 3.0 * mu * mu);
        let ut = -1.0 + 3.0 * mu * x;
        assert!(
            u[0][N] > 0.2,
            "relaxed: spurious separation expected, u = {u:?}"
        );
        assert!(
            (u[0][N] - mu * u[0][T].abs()).abs() < 1e-8,
            "{form:?}: u_n = μ|u_t| violated: {u:?}"
        );
        assert!((u[0][T] - ut).abs() < 1e-8, "{form:?}: u = {u:?}");
        assert!(
            (r[0][N] - PI * x).abs() < 1e-7 && (r[0][T] - mu * r[0][N]).abs() < 1e-8,
            "{form:?}: {r:?}"
        );
        assert!(residuals(&p, &r).relaxed < 1e-9);
        assert!(
            residuals(&p, &r).exact > 1e-2,
            "the relaxed solution violates the exact law"
        );

        let (r, info) = solve(ClarabelSettings { form, ..exact() }, &p);
        assert_eq!(info.status, Status::Converged, "{form:?}: {info:?}");
        assert!(info.iterations > 1 && info.inner_iterations > info.iterations);
        let u = p.velocities(&r);
        assert!(
            u[0][N].abs() < 1e-8,
            "{form:?}: exact law keeps the contact closed: {u:?}"
        );
        assert!((u[0][T] + 0.85).abs() < 1e-8, "{form:?}: u = {u:?}");
        assert!(
            (r[0][N] - 0.1 * PI).abs() < 1e-8 && (r[0][T] - 0.05 * PI).abs() < 1e-8,
            "{form:?}: {r:?}"
        );
        assert!(residuals(&p, &r).exact <= 1e-10);
    }
}

/// Rolling resistance on a rolling disc (ω without slip): relaxed dilatancy μ_R|u_r|,
/// exact law u_n = 0 and |m_r| = μ_R r_n.
#[test]
fn rolling_disc_dilatancy_from_rolling_row() {
    let (mu, mu_r) = (0.8, 0.05);
    // v_x = 1, ω = −1: u_t = −v_x − R ω = 0 (rolling without slip), u_r = ω.
    let p = disc_on_floor([1.0, -0.1, -1.0], ContactLaw::new(mu, mu_r, 0.0), 0.0);
    let (r, _) = solve(relaxed(), &p);
    let u = p.velocities(&r);
    let s = mu * u[0][T].abs() + mu_r * u[0][R].abs();
    assert!(
        s > 1e-3 && (u[0][N] - s).abs() < 1e-8,
        "relaxed: u_n = μ|u_t| + μ_R|u_r|: {u:?}"
    );
    let (r, info) = solve(exact(), &p);
    assert_eq!(info.status, Status::Converged, "{info:?}");
    let u = p.velocities(&r);
    assert!(u[0][N].abs() < 1e-8, "{u:?}");
    assert!(
        u[0][R].abs() > 1e-3 && (r[0][R].abs() - mu_r * r[0][N]).abs() < 1e-9,
        "r = {r:?}, u = {u:?}"
    );
    assert!(residuals(&p, &r).exact <= 1e-10);
}

/// Cohesion: the shift c is inside v_free; with a large c the shifted impulse r̃_n ≈ c + m g h.
#[test]
fn cohesive_disc_large_impulses() {
    let c = 1e4;
    let (m, mu) = (PI, 0.4);
    // v_free_y = −0.1 − c/m (the shift −c H_nᵀ applied to the free momentum).
    let p = disc_on_floor([1.0, -0.1 - c / m, 0.0], ContactLaw::new(mu, 0.0, c), 0.0);
    for form in [Form::Primal, Form::Dual] {
        let (r, info) = solve(ClarabelSettings { form, ..exact() }, &p);
        assert_eq!(info.status, Status::Converged, "{form:?}: {info:?}");
        assert!(residuals(&p, &r).exact <= 1e-10);
        assert!(
            (r[0][N] - (c + 0.1 * m)).abs() < 1e-8 * c,
            "{form:?}: {r:?}"
        );
        // Stick: the friction cone is wide (μ r̃_n ≫ π/3 needed to stop the slip).
        let u = p.velocities(&r);
        assert!(
            u[0][T].abs() < 1e-8 * c && u[0][N].abs() < 1e-8 * c,
            "{form:?}: {u:?}"
        );
    }
}

#[test]
fn backends_agree() {
    let p = disc_on_floor([1.0, -0.1, 0.3], ContactLaw::new(0.3, 0.02, 0.0), 0.0);
    let (ra, ia) = solve(
        ClarabelSettings {
            linear_solver: LinearSolver::Qdldl,
            ..exact()
        },
        &p,
    );
    let (rb, ib) = solve(
        ClarabelSettings {
            linear_solver: LinearSolver::Faer,
            ..exact()
        },
        &p,
    );
    assert!(ia.status.is_converged() && ib.status.is_converged());
    for k in 0..3 {
        assert!((ra[0][k] - rb[0][k]).abs() < 1e-8, "{ra:?} vs {rb:?}");
    }
}

/// A Delassus-only problem is solved in the dual form (Auto), refused by the primal form, and
/// a non-symmetric W is an error.
#[test]
fn delassus_problems() {
    let jp = disc_on_floor([1.0, -0.1, 0.0], ContactLaw::new(0.5, 0.0, 0.0), 0.0);
    let w = jp.diagonal_block(0);
    let q = jp.q();
    let dp = Ccp {
        laws: jp.laws.clone(),
        op: Operator::Delassus(DelassusOp {
            row_ptr: vec![0, 1],
            cols: vec![0],
            blocks: vec![w],
            q,
        }),
    };
    let (r, info) = solve(exact(), &dp);
    assert_eq!(info.status, Status::Converged);
    assert!(info.detail.starts_with("dual/"));
    assert!(
        (r[0][N] - 0.1 * PI).abs() < 1e-8 && (r[0][T] - 0.05 * PI).abs() < 1e-8,
        "{r:?}"
    );

    let mut r = vec![[0.0; 3]];
    let e = Clarabel::new(ClarabelSettings {
        form: Form::Primal,
        ..exact()
    })
    .solve(&dp, &mut r);
    assert!(matches!(e, Err(SolveError::Unsupported { .. })), "{e:?}");

    let mut bad = dp.clone();
    if let Operator::Delassus(d) = &mut bad.op {
        d.blocks[0][N][T] = 0.1;
    }
    let e = Clarabel::new(exact()).solve(&bad, &mut r);
    assert!(
        matches!(
            e,
            Err(SolveError::Problem(
                ccp_solvers::ProblemError::NotSymmetric { .. }
            ))
        ),
        "{e:?}"
    );
}

#[test]
fn bad_input_is_an_error() {
    let p = disc_on_floor([1.0, -0.1, 0.0], ContactLaw::new(0.5, 0.0, 0.0), 0.0);
    let mut r = vec![[0.0; 3]; 2];
    assert!(matches!(
        Clarabel::default().solve(&p, &mut r),
        Err(SolveError::ImpulseLength { .. })
    ));
    let mut r = vec![[0.0; 3]];
    for s in [
        ClarabelSettings {
            tol: 0.0,
            ..Default::default()
        },
        ClarabelSettings {
            tol: f64::NAN,
            ..Default::default()
        },
        ClarabelSettings {
            max_iter: 0,
            ..Default::default()
        },
        ClarabelSettings {
            max_outer: 0,
            ..Default::default()
        },
        ClarabelSettings {
            relaxation: 0.0,
            ..Default::default()
        },
        ClarabelSettings {
            relaxation: 1.5,
            ..Default::default()
        },
        ClarabelSettings {
            ipm_tol: Some(-1.0),
            ..Default::default()
        },
    ] {
        assert!(s.validate().is_err());
        assert!(matches!(
            Clarabel::new(s).solve(&p, &mut r),
            Err(SolveError::Settings(_))
        ));
    }
    let mut nan = p.clone();
    if let Operator::Jacobian(j) = &mut nan.op {
        j.v_free[4] = f64::NAN;
    }
    assert!(matches!(
        Clarabel::default().solve(&nan, &mut r),
        Err(SolveError::Problem(_))
    ));
}

/// Caps are statuses: one IPM iteration cannot solve the QP, one outer iteration cannot fix
/// the dilatancy of a sliding contact.
#[test]
fn caps_are_statuses() {
    let p = disc_on_floor([1.0, -0.1, 0.0], ContactLaw::new(0.5, 0.0, 0.0), 0.0);
    let (_, info) = solve(
        ClarabelSettings {
            max_iter: 1,
            ..exact()
        },
        &p,
    );
    assert_eq!(info.status, Status::MaxIterations, "{info:?}");
    let (_, info) = solve(
        ClarabelSettings {
            max_outer: 1,
            ..exact()
        },
        &p,
    );
    assert_eq!(info.status, Status::MaxIterations, "{info:?}");
    assert_eq!(info.iterations, 1);
    assert!(info.solver_residual > 1e-3);
    // Without warm start the first QP is the relaxed problem itself.
    let (r1, _) = solve(
        ClarabelSettings {
            max_outer: 1,
            warm_start: false,
            ..exact()
        },
        &p,
    );
    let (rr, _) = solve(relaxed(), &p);
    assert_eq!(r1, rr);
}

#[test]
fn empty_problem() {
    let p = Ccp {
        laws: vec![],
        op: Operator::Jacobian(JacobianOp::default()),
    };
    let (r, info) = solve(exact(), &p);
    assert!(r.is_empty() && info.status == Status::Converged);
}
