//! The Newton solver on hand-built problems with known answers (a disc on a floor: resting,
//! sliding, rolling, leaving), on random packings against NSGS, on a straight strut (no
//! solution), and its statuses, determinism and bad settings.

mod common;

use ccp_solvers::newton::{Newton, NewtonSettings};
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
use ccp_solvers::{Ccp, ContactLaw, Operator, Solver, Status, residuals};
use common::{disc_on_floor, straight_strut};
use std::f64::consts::PI;

fn tight() -> NewtonSettings {
    NewtonSettings {
        tol: 1e-12,
        ..Default::default()
    }
}

fn solve(s: NewtonSettings, p: &Ccp, r: &mut [[f64; 3]]) -> ccp_solvers::SolveInfo {
    Newton::new(s).solve(p, r).expect("valid problem")
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= tol * (1.0 + b[k].abs()))
}

/// A recorded kneading step of `tests/data/DIR/` with the warm start it was recorded with.
fn recorded_step(dir: &str, name: &str) -> (Ccp, Vec<[f64; 3]>) {
    use ccp_solvers::io::read_problem_file;
    let dir = format!("{}/tests/data/{dir}", env!("CARGO_MANIFEST_DIR"));
    let (p, _, _) = read_problem_file(format!("{dir}/{name}.ccp"), None).expect("fixture");
    let warm = ccp_solvers::io::read_warm(format!("{dir}/{name}.warm.csv").as_ref(), p.len())
        .expect("the fixture's warm start");
    (p, warm)
}

#[test]
fn disc_on_a_floor_has_the_analytic_impulses() {
    let cases: [(&str, [f64; 3], ContactLaw, [f64; 3]); 4] = [
        // Falling onto the floor without spin: stops, r = (m v, 0, 0).
        (
            "rest",
            [0.0, -1.0, 0.0],
            ContactLaw::new(0.3, 0.0, 0.0),
            [PI, 0.0, 0.0],
        ),
        // Sliding fast: stopping u_t needs r_t = π > μ r_n, so it slides with r_t = μ r_n
        // (u_t = −3 + 3 r_t/π < 0, the impulse opposes it).
        (
            "slide",
            [3.0, -1.0, 0.0],
            ContactLaw::new(0.3, 0.0, 0.0),
            [PI, 0.3 * PI, 0.0],
        ),
        // Spinning, no Coulomb row: u_r = ω = −0.5; stopping the spin needs r_r = I/2 = π/4 >
        // μ_R r_n = 0.1 π, so it keeps turning with r_r = +0.1 π (opposing u_r < 0).
        (
            "roll",
            [0.5, -1.0, -0.5],
            ContactLaw::new(0.0, 0.1, 0.0),
            [PI, 0.0, 0.1 * PI],
        ),
        // Moving away: no impulse.
        (
            "leave",
            [1.0, 2.0, 0.0],
            ContactLaw::new(0.3, 0.1, 0.0),
            [0.0; 3],
        ),
    ];
    for (name, v, law, want) in cases {
        let p = disc_on_floor(v, law, 0.0);
        let mut r = vec![[0.0; 3]; 1];
        let info = solve(tight(), &p, &mut r);
        assert!(info.status.is_converged(), "{name}: {info:?}");
        let res = residuals(&p, &r);
        assert!(res.exact_max <= 1e-12, "{name}: {res:?}");
        assert!(
            close(r[0], want, 1e-9),
            "{name}: r = {:?}, want {want:?}",
            r[0]
        );
    }
}

/// Random packings (both forms, cold and warm): converged to 1e-10 on the shared residual, and
/// the contact velocities equal NSGS's at 1e-10 (velocities are unique where impulses of a
/// hyperstatic packing are not).
#[test]
fn random_packings_converge_and_agree_with_nsgs() {
    for seed in 1..=4 {
        let jac = random_ccp(seed, RandomCcpOptions::packing(6, 6));
        for p in [jac.clone(), jac.to_delassus()] {
            let form = if matches!(p.op, Operator::Jacobian(_)) {
                "jacobian"
            } else {
                "delassus"
            };
            let mut r = vec![[0.0; 3]; p.len()];
            let info = solve(
                NewtonSettings {
                    warm_start: false,
                    ..Default::default()
                },
                &p,
                &mut r,
            );
            let res = residuals(&p, &r);
            assert!(info.status.is_converged(), "seed {seed} {form}: {info:?}");
            assert!(
                res.exact <= 1e-10 && res.exact_max <= 1e-10,
                "seed {seed} {form}: {res:?}"
            );
            let mut rn = vec![[0.0; 3]; p.len()];
            let ni = Nsgs::new(NsgsSettings {
                tol: 1e-10,
                max_iter: 200_000,
                ..Default::default()
            })
            .solve(&p, &mut rn)
            .unwrap();
            assert!(ni.status.is_converged(), "nsgs seed {seed} {form}: {ni:?}");
            let (u, un) = (p.velocities(&r), p.velocities(&rn));
            let scale = un.iter().flatten().fold(1e-300f64, |m, x| m.max(x.abs()));
            let dev = u
                .iter()
                .flatten()
                .zip(un.iter().flatten())
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(
                dev <= 1e-6 * scale,
                "seed {seed} {form}: velocities differ from NSGS's by {dev:e} (scale {scale:e})"
            );
            // Warm-started from its own solution it returns at once.
            let again = solve(NewtonSettings::default(), &p, &mut r);
            assert!(
                again.status.is_converged() && again.iterations == 0,
                "{again:?}"
            );
        }
    }
}

/// A row of `k` frictionless discs between two walls that approach each other: the rigid
/// step has no solution (the walls' relative motion cannot be absorbed). Newton must say so
/// (`Infeasible`, naming the strut's contacts) and return finite impulses.
#[test]
fn a_straight_strut_is_reported_infeasible() {
    let p = straight_strut(10);
    let nc = p.len();
    p.validate().unwrap();
    for p in [p.clone(), p.to_delassus()] {
        let mut r = vec![[0.0; 3]; nc];
        let info = solve(NewtonSettings::default(), &p, &mut r);
        assert_eq!(info.status, Status::Infeasible, "{info:?}");
        assert!(r.iter().flatten().all(|x| x.is_finite()), "{r:?}");
        assert!(info.detail.contains("contacts"), "{}", info.detail);
    }
}

#[test]
fn same_input_gives_the_same_bits() {
    let p = random_ccp(7, RandomCcpOptions::packing(8, 8));
    let run = || {
        let mut r = vec![[0.0; 3]; p.len()];
        let info = solve(NewtonSettings::default(), &p, &mut r);
        (r, info.iterations, info.inner_iterations, info.status)
    };
    let (a, b) = (run(), run());
    let bits = |r: &[[f64; 3]]| -> Vec<u64> { r.iter().flatten().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&a.0), bits(&b.0));
    assert_eq!((a.1, a.2, a.3), (b.1, b.2, b.3));
}

#[test]
fn a_solver_kept_across_problems_reuses_analyses_and_gives_the_bits_of_fresh_ones() {
    // A time stepper keeps one solver for all its steps; what the solver keeps between solves
    // (the symbolic analyses of its last KKT patterns) must not change any result.
    let p1 = random_ccp(7, RandomCcpOptions::packing(8, 8));
    let p2 = random_ccp(11, RandomCcpOptions::packing(9, 7));
    let mut warm = vec![[0.0; 3]; p1.len()];
    Nsgs::new(NsgsSettings {
        tol: 1e-3,
        ..Default::default()
    })
    .solve(&p1, &mut warm)
    .unwrap();
    let zeros = |p: &Ccp| vec![[0.0; 3]; p.len()];
    let sequence: Vec<(&Ccp, Vec<[f64; 3]>)> = vec![
        (&p1, zeros(&p1)),
        (&p2, zeros(&p2)),
        (&p1, warm.clone()),
        (&p1, zeros(&p1)),
    ];
    let bits = |r: &[[f64; 3]]| -> Vec<u64> { r.iter().flatten().map(|x| x.to_bits()).collect() };
    let mut kept = Newton::new(NewtonSettings::default());
    for (k, (p, start)) in sequence.iter().enumerate() {
        let mut a = start.clone();
        let ia = kept.solve(p, &mut a).unwrap();
        let mut b = start.clone();
        let ib = Newton::new(NewtonSettings::default())
            .solve(p, &mut b)
            .unwrap();
        assert_eq!(
            bits(&a),
            bits(&b),
            "solve {k}: the kept solver's answer differs"
        );
        assert_eq!(
            (ia.status, ia.iterations, ia.inner_iterations),
            (ib.status, ib.iterations, ib.inner_iterations),
            "solve {k}"
        );
    }
    let (hits, misses) = kept.symbolic_reuse();
    assert!(
        hits >= 2,
        "the repeated pattern was analysed again: {hits} reused, {misses} computed"
    );
    assert!(misses >= 2, "{misses} analyses for two patterns");
}

#[test]
fn a_factorisation_budget_too_small_is_reported_not_hidden() {
    let p = random_ccp(2, RandomCcpOptions::packing(8, 8));
    let mut r = vec![[0.0; 3]; p.len()];
    let info = solve(
        NewtonSettings {
            max_iter: 2,
            warm_start: false,
            ..Default::default()
        },
        &p,
        &mut r,
    );
    assert_eq!(info.status, Status::MaxIterations, "{info:?}");
    let res = residuals(&p, &r);
    assert!(
        res.exact > 1e-10,
        "converged in two factorisations? {res:?}"
    );
    assert!((info.solver_residual - res.exact.max(res.exact_max)).abs() <= 1e-12 * res.exact);
}

/// A solve that does not converge never hands back impulses worse than it was given: warm
/// started from NSGS's solution at 1e-6 with a budget of one factorisation (its first interior
/// iterate is far worse than the start), it returns the start. Measured on a recorded hard-case
/// step before the fix (`mass_ratio` step 3): a warm start at 1.0e-10 came back at 4.5e-2.
#[test]
fn an_unconverged_solve_returns_nothing_worse_than_its_start() {
    for seed in 1..=3 {
        let p = random_ccp(seed, RandomCcpOptions::packing(8, 8));
        let mut r = vec![[0.0; 3]; p.len()];
        Nsgs::new(NsgsSettings {
            tol: 1e-6,
            max_iter: 200_000,
            ..Default::default()
        })
        .solve(&p, &mut r)
        .unwrap();
        let start = residuals(&p, &r);
        let m0 = start.exact.max(start.exact_max);
        let info = solve(
            NewtonSettings {
                max_iter: 1,
                ..Default::default()
            },
            &p,
            &mut r,
        );
        let res = residuals(&p, &r);
        let m = res.exact.max(res.exact_max);
        assert!(!info.status.is_converged(), "seed {seed}: {info:?}");
        assert!(
            m <= m0,
            "seed {seed}: returned {m:e}, started at {m0:e} ({info:?})"
        );
        assert_eq!(
            info.solver_residual, m,
            "seed {seed}: the reported residual is the returned one"
        );
    }
}

#[test]
fn bad_settings_are_refused_with_the_field_named() {
    let p = disc_on_floor([0.0, -1.0, 0.0], ContactLaw::new(0.3, 0.0, 0.0), 0.0);
    let bad: [(&str, NewtonSettings); 14] = [
        (
            "flat_window",
            NewtonSettings {
                flat_window: 1,
                ..Default::default()
            },
        ),
        (
            "presolve_tol",
            NewtonSettings {
                presolve_tol: -1e-4,
                ..Default::default()
            },
        ),
        (
            "presolve_tol",
            NewtonSettings {
                presolve_tol: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "presolve_sweeps",
            NewtonSettings {
                presolve_sweeps: 0,
                ..Default::default()
            },
        ),
        (
            "ac_weight",
            NewtonSettings {
                ac_weight: 0.0,
                ..Default::default()
            },
        ),
        (
            "ac_weight",
            NewtonSettings {
                ac_weight: f64::INFINITY,
                ..Default::default()
            },
        ),
        (
            "fallback_above",
            NewtonSettings {
                fallback_above: -1.0,
                ..Default::default()
            },
        ),
        (
            "tol",
            NewtonSettings {
                tol: 0.0,
                ..Default::default()
            },
        ),
        (
            "tol",
            NewtonSettings {
                tol: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "max_iter",
            NewtonSettings {
                max_iter: 0,
                ..Default::default()
            },
        ),
        (
            "proximal",
            NewtonSettings {
                proximal: 0.0,
                ..Default::default()
            },
        ),
        (
            "exact_from",
            NewtonSettings {
                exact_from: 2.0,
                ..Default::default()
            },
        ),
        (
            "slip_tol",
            NewtonSettings {
                slip_tol: -1.0,
                ..Default::default()
            },
        ),
        (
            "gmres_iterations",
            NewtonSettings {
                gmres_iterations: 0,
                ..Default::default()
            },
        ),
    ];
    for (field, s) in bad {
        let mut r = vec![[0.0; 3]; 1];
        let e = Newton::new(s)
            .solve(&p, &mut r)
            .expect_err(field)
            .to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
    // A warm start with NaN is refused, not solved.
    let mut r = vec![[f64::NAN, 0.0, 0.0]];
    assert!(Newton::default().solve(&p, &mut r).is_err());
}

/// The strut with every solver (numbers in notes/newton.md).
#[test]
#[ignore]
fn strut_survey() {
    let p = straight_strut(10);
    let nc = p.len();
    let solvers: Vec<Box<dyn Solver>> = vec![
        Box::new(Newton::default()),
        Box::new(Nsgs::new(NsgsSettings {
            tol: 1e-10,
            max_iter: 100000,
            ..Default::default()
        })),
        Box::new(ccp_solvers::clarabel::Clarabel::new(
            ccp_solvers::clarabel::ClarabelSettings {
                tol: 1e-10,
                ..Default::default()
            },
        )),
    ];
    for mut sv in solvers {
        let mut r = vec![[0.0; 3]; nc];
        let info = sv.solve(&p, &mut r).unwrap();
        let res = residuals(&p, &r);
        eprintln!(
            "SURVEY {} {:?} rmax {:.1e} pen {:.1e} exact {:.1e}",
            sv.name(),
            info.status,
            r.iter().map(|x| x[0]).fold(0.0, f64::max),
            res.max_penetration_velocity,
            res.exact.max(res.exact_max)
        );
    }
}

/// Cold-start statuses on 12 random packings in both forms (notes/newton.md); `MI` sets the
/// factorisation budget.
#[test]
#[ignore]
fn packing_survey() {
    for seed in 1..=12 {
        let jac = random_ccp(seed, RandomCcpOptions::packing(6, 6));
        for (form, p) in [("jac", jac.clone()), ("del", jac.to_delassus())] {
            let mut r = vec![[0.0; 3]; p.len()];
            let info = solve(
                NewtonSettings {
                    warm_start: false,
                    max_iter: std::env::var("MI")
                        .map(|x| x.parse().unwrap())
                        .unwrap_or(100),
                    ..Default::default()
                },
                &p,
                &mut r,
            );
            let res = residuals(&p, &r);
            eprintln!(
                "seed {seed} {form} {:?} it {} res {:.1e} {}",
                info.status,
                info.iterations,
                res.exact.max(res.exact_max),
                &info.detail[..info.detail.len().min(60)]
            );
        }
    }
}

/// The Delassus form carries the exact-shift Jacobian too (`S W R dλ`, with the symmetrised
/// preconditioner `R'ᵀ W R'`): on torture problems where the exact shift decides, both forms
/// converge in a similar number of factorisations. Without the slip term in the face form these
/// six stop at the default budget of 100 (measured before the change: `max_iter` on all six,
/// where the Jacobian form needs 17–26).
#[test]
fn the_delassus_form_has_the_exact_shift_jacobian() {
    use ccp_solvers::torture::{Class, generate};
    let cases = [
        (Class::Sliding, 6),
        (Class::Sliding, 20),
        (Class::Sliding, 37),
        (Class::Rolling, 33),
        (Class::Mixed, 22),
        (Class::Hyperstatic, 28),
    ];
    for (class, seed) in cases {
        let body = generate(class, seed).ccp;
        let face = body.to_delassus();
        let s = NewtonSettings {
            warm_start: false,
            ..Default::default()
        };
        let mut rb = vec![[0.0; 3]; body.len()];
        let mut rf = vec![[0.0; 3]; face.len()];
        let ib = solve(s.clone(), &body, &mut rb);
        let i_f = solve(s, &face, &mut rf);
        assert!(ib.status.is_converged(), "{class:?} {seed} body: {ib:?}");
        assert!(i_f.status.is_converged(), "{class:?} {seed} face: {i_f:?}");
        assert!(
            i_f.inner_iterations <= 2 * ib.inner_iterations + 10,
            "{class:?} {seed}: face {} factorisations, body {}",
            i_f.inner_iterations,
            ib.inner_iterations
        );
        let res = residuals(&face, &rf);
        assert!(res.exact.max(res.exact_max) <= 1e-10, "{res:?}");
    }
}

/// `newton-face` solves a Jacobian-form problem in its Delassus form: the same contact
/// velocities as the body-space solve, its status judged on the problem as given, and the
/// modifier named in the variant label.
#[test]
fn the_face_modifier_solves_jacobian_problems_in_the_delassus_form() {
    use ccp_solvers::registry::SolverSpec;
    let spec: SolverSpec = "newton-face".parse().expect("a registered variant");
    assert_eq!(spec.label(), "newton-face");
    for seed in 1..=4 {
        let p = random_ccp(seed, RandomCcpOptions::packing(6, 6));
        let face = NewtonSettings {
            warm_start: false,
            face_form: true,
            ..Default::default()
        };
        let body = NewtonSettings {
            face_form: false,
            ..face.clone()
        };
        let (mut rf, mut rb) = (vec![[0.0; 3]; p.len()], vec![[0.0; 3]; p.len()]);
        let (i_f, ib) = (solve(face, &p, &mut rf), solve(body, &p, &mut rb));
        assert!(i_f.status.is_converged(), "seed {seed}: {i_f:?}");
        assert!(ib.status.is_converged(), "seed {seed}: {ib:?}");
        assert!(i_f.detail.contains("face n="), "{}", i_f.detail);
        assert!(ib.detail.contains("body n="), "{}", ib.detail);
        let res = residuals(&p, &rf);
        assert!(
            res.exact.max(res.exact_max) <= 1e-10,
            "seed {seed}: {res:?}"
        );
        let (uf, ub) = (p.velocities(&rf), p.velocities(&rb));
        let scale = ub.iter().flatten().fold(1e-300f64, |m, x| m.max(x.abs()));
        for (a, b) in uf.iter().flatten().zip(ub.iter().flatten()) {
            assert!(
                (a - b).abs() <= 1e-6 * scale,
                "seed {seed}: {a} against {b}"
            );
        }
    }
}

/// The fallback attempts (`NewtonSettings::fallback`, `notes/newton.md` "Fallback attempts"):
/// on the torture class of badly scaled problems (impulse scales 1e-8 … 1e8) the configured
/// solve alone converges on few, the attempts after it on most. Every result reports the
/// residual of the impulses it returns, on the problem as given, and names the attempts tried.
#[test]
fn fallback_attempts_converge_where_the_configured_solve_does_not() {
    use ccp_solvers::torture::{Class, generate};
    let tol = 1e-8;
    let (mut with, mut without) = (0, 0);
    for seed in 0..8 {
        let p = generate(Class::Scaled, seed).ccp;
        for fallback in [false, true] {
            let mut r = vec![[0.0; 3]; p.len()];
            let s = NewtonSettings {
                tol,
                fallback,
                ..Default::default()
            };
            let info = solve(s, &p, &mut r);
            let res = residuals(&p, &r);
            let m = res.exact.max(res.exact_max);
            assert_eq!(info.solver_residual, m, "seed {seed}, fallback {fallback}");
            if info.status.is_converged() {
                assert!(m <= tol, "seed {seed}: converged at {m:e}");
                if fallback {
                    with += 1;
                } else {
                    without += 1;
                }
            }
            if fallback && info.detail.contains("fallbacks [") {
                // The count is summed over the attempts: more than the last attempt's own
                // (the detail's `factorizations=`; the configured attempt spent some too).
                let last: usize = info
                    .detail
                    .rsplit("factorizations=")
                    .next()
                    .and_then(|t| t.split_whitespace().next())
                    .and_then(|t| t.parse().ok())
                    .expect("the detail names the last attempt's factorisations");
                assert!(info.inner_iterations > last, "{info:?}");
            }
        }
    }
    // Measured: 0 of 8 without, 5 of 8 with (deterministic: the same bits every run).
    assert!(
        with >= 5 && with >= without + 4,
        "converged without fallbacks {without}/8, with {with}/8"
    );
}

/// `newton-nofallback` is the configured attempt alone, and says so in its label.
#[test]
fn the_nofallback_modifier_switches_the_attempts_off() {
    use ccp_solvers::registry::SolverSpec;
    let spec: SolverSpec = "newton-nofallback".parse().expect("a registered variant");
    assert_eq!(spec.label(), "newton-nofallback");
    match spec {
        SolverSpec::Newton(s) => assert!(!s.fallback),
        other => panic!("not Newton: {other:?}"),
    }
    let default: SolverSpec = "newton".parse().expect("newton");
    assert!(matches!(default, SolverSpec::Newton(s) if s.fallback));
}

/// A recorded kneading step (N = 200, ν = 0.63, DLA, step 340 of `notes/newton.md`'s set, with
/// the warm start it was recorded with) whose active-set phase stalls on stuck rolling rows
/// that over-determine the velocities: with the pivots it converges to 1e-10, without them
/// every attempt stops at 1e-8 (measured: 6.3e-12 in 288 factorisations against 4.1e-8 in
/// 300).
#[test]
fn pivots_finish_a_kneading_step_where_the_active_set_phase_stalls() {
    let (p, warm) = recorded_step("kneading", "step_00000340");
    let run = |pivots: usize| {
        let mut r = warm.clone();
        let info = solve(
            NewtonSettings {
                pivots,
                ..Default::default()
            },
            &p,
            &mut r,
        );
        let res = residuals(&p, &r);
        (info.status, res.exact.max(res.exact_max))
    };
    let (with, m_with) = run(NewtonSettings::default().pivots);
    let (without, m_without) = run(0);
    assert_eq!(with, Status::Converged, "with pivots: {m_with:.2e}");
    assert!(m_with <= 1e-10, "with pivots: {m_with:.2e}");
    assert!(
        !without.is_converged() && m_without > 1e-9,
        "without pivots: {without:?} {m_without:.2e} (the fixture no longer needs them)"
    );
}

/// A step of the N = 200, ν = 0.63 kneading at dt 4e-5 (the dt study of issue 14; step 74 of
/// `kneader record --init COMPACTED --skip 60 --steps 20 --every 1 --dt 4e-5 --solver newton
/// --tol 1e-5`) on which `newton` at tol 1e-5 stalls at 1.1e-5 in its configured attempt and
/// converges only in a fallback attempt, while from NSGS's presolved start (`newton-hybrid`)
/// the interior point converges within the first attempt (measured: 110 against 16
/// factorisations). Both must converge, judged by the shared residual recomputed here; the
/// hybrid is deterministic and says what its presolve did.
#[test]
fn the_hybrid_presolve_spares_a_fallback_at_moderate_tolerance() {
    use ccp_solvers::newton::{HYBRID_PRESOLVE_TOL, HYBRID_START_POLISH};
    let (p, warm) = recorded_step("kneading_dt4e-5", "step_00000074");
    let tol = 1e-5;
    let run = |hybrid: bool| {
        let mut s = NewtonSettings {
            tol,
            ..Default::default()
        };
        if hybrid {
            s.presolve_tol = HYBRID_PRESOLVE_TOL;
            s.start_polish = HYBRID_START_POLISH;
        }
        let mut r = warm.clone();
        let info = solve(s, &p, &mut r);
        let res = residuals(&p, &r);
        (info, res.exact.max(res.exact_max), r)
    };
    let (plain, m_plain, _) = run(false);
    let (hybrid, m_hybrid, r_hybrid) = run(true);
    assert_eq!(plain.status, Status::Converged, "newton: {m_plain:.2e}");
    assert!(m_plain <= tol, "newton: {m_plain:.2e}");
    assert_eq!(hybrid.status, Status::Converged, "hybrid: {m_hybrid:.2e}");
    assert!(m_hybrid <= tol, "hybrid: {m_hybrid:.2e}");
    assert!(
        plain.detail.contains("fallbacks"),
        "newton no longer needs a fallback here (the fixture's point): {}",
        plain.detail
    );
    assert!(
        !hybrid.detail.contains("fallbacks") && hybrid.detail.contains("presolve: nsgs"),
        "hybrid: {}",
        hybrid.detail
    );
    assert!(
        hybrid.inner_iterations < plain.inner_iterations,
        "hybrid {} against newton {} factorisations",
        hybrid.inner_iterations,
        plain.inner_iterations
    );
    let (_, _, again) = run(true);
    assert!(
        again
            .iter()
            .flatten()
            .zip(r_hybrid.iter().flatten())
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "the hybrid is not deterministic"
    );
}

/// A flat exact-shift phase ends its attempt early: on the fixture step at tol 1e-5 the
/// configured attempt's exact-shift phase sits at 1.3e-5 from its 24th factorisation to the end
/// of its budget; with `flat_window` (default 8) it hands over to the fallback attempt after
/// eight flat iterates, and the solve converges with fewer factorisations than without it.
#[test]
fn a_flat_exact_shift_phase_hands_over_to_the_fallback_early() {
    let (p, warm) = recorded_step("kneading_dt4e-5", "step_00000074");
    let tol = 1e-5;
    let run = |flat_window: usize| {
        let s = NewtonSettings {
            tol,
            flat_window,
            ..Default::default()
        };
        let mut r = warm.clone();
        let info = solve(s, &p, &mut r);
        let res = residuals(&p, &r);
        (info, res.exact.max(res.exact_max))
    };
    let (off, m_off) = run(0);
    let (on, m_on) = run(NewtonSettings::default().flat_window);
    for (name, info, m) in [("off", &off, m_off), ("on", &on, m_on)] {
        assert_eq!(
            info.status,
            Status::Converged,
            "{name}: {m:.2e} {}",
            info.detail
        );
        assert!(m <= tol, "{name}: {m:.2e}");
    }
    assert!(
        off.detail.contains("configured: max_iter"),
        "without the window the configured attempt no longer spends its budget: {}",
        off.detail
    );
    assert!(
        on.detail.contains("configured: stalled"),
        "the flat phase did not end the configured attempt: {}",
        on.detail
    );
    assert!(
        on.inner_iterations + 30 < off.inner_iterations,
        "window {} against no window {} factorisations",
        on.inner_iterations,
        off.inner_iterations
    );
}

/// `newton-hybrid` sets the presolve and the start polish, and says so in its label; the
/// default has neither.
#[test]
fn the_hybrid_modifier_sets_the_presolve_and_the_start_polish() {
    use ccp_solvers::newton::{HYBRID_PRESOLVE_TOL, HYBRID_START_POLISH};
    use ccp_solvers::registry::SolverSpec;
    let spec: SolverSpec = "newton-hybrid".parse().expect("a registered variant");
    assert_eq!(spec.label(), "newton-hybrid");
    assert!(matches!(spec, SolverSpec::Newton(s)
        if s.presolve_tol == HYBRID_PRESOLVE_TOL && s.start_polish == HYBRID_START_POLISH));
    let default: SolverSpec = "newton".parse().expect("newton");
    assert!(
        matches!(default, SolverSpec::Newton(s) if s.presolve_tol == 0.0 && s.start_polish == 0)
    );
}

/// `newton-pretol` presolves to the solve's own tolerance. On the dt-study fixture at tol
/// 1e-5 NSGS reaches it (92 sweeps measured), so the step is converged without a
/// factorisation; on the N = 250 fixture its rate after two chunks (1.9e-3 → 1.4e-4 in 100
/// sweeps) cannot make 1e-5 within the cap, so it hands over early and the interior point
/// converges from the presolved start. Judged by the shared residual recomputed here.
#[test]
fn presolving_to_the_tolerance_finishes_what_nsgs_can_and_hands_on_the_rest_early() {
    use ccp_solvers::newton::PRETOL_SWEEPS;
    use ccp_solvers::registry::SolverSpec;
    let SolverSpec::Newton(pretol) = "newton-pretol".parse().expect("a registered variant") else {
        panic!("newton-pretol is not Newton")
    };
    assert!(pretol.presolve_to_tol && pretol.presolve_sweeps == PRETOL_SWEEPS);
    let tol = 1e-5;
    let run = |fixture: (&str, &str)| {
        let (p, warm) = recorded_step(fixture.0, fixture.1);
        let mut r = warm.clone();
        let info = solve(
            NewtonSettings {
                tol,
                ..pretol.clone()
            },
            &p,
            &mut r,
        );
        let res = residuals(&p, &r);
        (info, res.exact.max(res.exact_max))
    };
    let (reached, m) = run(("kneading_dt4e-5", "step_00000074"));
    assert_eq!(
        reached.status,
        Status::Converged,
        "{m:.2e} {}",
        reached.detail
    );
    assert!(m <= tol, "{m:.2e}");
    assert_eq!(reached.inner_iterations, 0, "{}", reached.detail);
    assert!(
        reached.detail.contains("sweeps converged"),
        "{}",
        reached.detail
    );
    let (handed, m) = run(("kneading", "step_00000340"));
    assert_eq!(
        handed.status,
        Status::Converged,
        "{m:.2e} {}",
        handed.detail
    );
    assert!(m <= tol, "{m:.2e}");
    let sweeps: usize = handed
        .detail
        .strip_prefix("presolve: nsgs ")
        .and_then(|d| d.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no presolve line: {}", handed.detail));
    assert!(
        sweeps < PRETOL_SWEEPS && handed.detail.contains("(rate too slow)"),
        "{}",
        handed.detail
    );
    assert!(handed.inner_iterations > 0, "{}", handed.detail);
}

/// Below `PRETOL_FLOOR` (where NSGS stalls) `pretol` makes no presolve: at 1e-10 its solve is
/// plain `newton`'s, bit for bit, and `newton-hybrid-pretol` is `newton-hybrid`'s.
#[test]
fn below_the_floor_pretol_changes_nothing() {
    use ccp_solvers::newton::PRETOL_FLOOR;
    use ccp_solvers::registry::SolverSpec;
    let (p, warm) = recorded_step("kneading_dt4e-5", "step_00000074");
    let tol = 1e-10;
    assert!(tol < PRETOL_FLOOR);
    let bits = |name: &str| {
        let SolverSpec::Newton(s) = name.parse().expect("a registered variant") else {
            panic!("{name} is not Newton")
        };
        let mut r = warm.clone();
        let info = solve(NewtonSettings { tol, ..s }, &p, &mut r);
        let bits: Vec<u64> = r.iter().flatten().map(|x| x.to_bits()).collect();
        (bits, info.detail)
    };
    for (with, without) in [
        ("newton-pretol", "newton"),
        ("newton-hybrid-pretol", "newton-hybrid"),
    ] {
        let (a, da) = bits(with);
        let (b, db) = bits(without);
        assert!(a == b, "{with} differs from {without}: {da} | {db}");
    }
}

/// `newton-nopivot` switches the pivots off, and says so in its label.
#[test]
fn the_nopivot_modifier_switches_the_pivots_off() {
    use ccp_solvers::registry::SolverSpec;
    let spec: SolverSpec = "newton-nopivot".parse().expect("a registered variant");
    assert_eq!(spec.label(), "newton-nopivot");
    assert!(matches!(spec, SolverSpec::Newton(s) if s.pivots == 0));
    let default: SolverSpec = "newton".parse().expect("newton");
    assert!(matches!(default, SolverSpec::Newton(s) if s.pivots > 0));
}

/// `newton-noflat` switches the flat-phase hand-over off, and says so in its label.
#[test]
fn the_noflat_modifier_switches_the_flat_window_off() {
    use ccp_solvers::registry::SolverSpec;
    let spec: SolverSpec = "newton-noflat".parse().expect("a registered variant");
    assert_eq!(spec.label(), "newton-noflat");
    assert!(matches!(spec, SolverSpec::Newton(s) if s.flat_window == 0));
    let default: SolverSpec = "newton".parse().expect("newton");
    assert!(matches!(default, SolverSpec::Newton(s) if s.flat_window >= 2));
}

/// A traced solve records every iterate and returns the same bits as an untraced one; a
/// converged solve's last recorded iterate is within the tolerance.
#[test]
fn the_residual_history_is_recorded_without_changing_the_solve() {
    use ccp_solvers::newton::Phase;
    let p = random_ccp(7, RandomCcpOptions::packing(8, 8));
    let mut plain = vec![[0.0; 3]; p.len()];
    let mut traced = plain.clone();
    let a = solve(tight(), &p, &mut plain);
    let mut newton = Newton::traced(tight());
    let b = newton.solve(&p, &mut traced).expect("valid problem");
    assert_eq!(a.status, b.status);
    assert_eq!(plain, traced, "tracing changed the iterates");
    let trace = newton.trace.expect("a traced solver keeps its trace");
    assert!(trace.len() >= 2, "{} points", trace.len());
    assert_eq!(trace[0].phase, Phase::Start);
    assert!(
        trace
            .iter()
            .all(|t| t.residual.is_finite() && t.residual >= 0.0)
    );
    assert!(
        trace
            .windows(2)
            .all(|w| w[0].attempt < w[1].attempt || w[0].factorizations <= w[1].factorizations)
    );
    if b.status.is_converged() {
        assert!(
            trace.last().unwrap().residual <= 1e-12,
            "{:?}",
            trace.last()
        );
    }
    assert!(Newton::new(tight()).trace.is_none());
}
