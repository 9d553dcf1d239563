//! The small versions of every hard case (`hardcases/*.toml`, `--size small`), with NSGS on all
//! of them and Clarabel on the smallest. Each test asserts the verdict the physics and the
//! solver deserve: a case a solver handles must pass its checks; a case a solver (or double
//! precision) genuinely fails must be *reported* as failing — `passed = false` with the failing
//! check or the failure in the CSV row and the markdown report — never hidden.

use ccp_solvers::SolverSpec;
use kneader::hardcases::report::{csv_row, markdown};
use kneader::hardcases::runner::CaseResult;
use kneader::hardcases::{CaseInstance, Size, case, load_case, run_case};
use std::path::PathBuf;

fn cases(file: &str) -> Vec<CaseInstance> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("hardcases")
        .join(file);
    load_case(&p, Size::Small).unwrap_or_else(|e| panic!("{e}"))
}

fn describe(r: &CaseResult) -> String {
    let checks: Vec<String> = r
        .checks
        .iter()
        .map(|c| {
            format!(
                "{} = {:e} (target {:e} ± {:e}, {})",
                c.name, c.value, c.target, c.tol, c.passed
            )
        })
        .collect();
    format!(
        "{} / {}: passed {} checks [{}] failure {:?} stats {:?}",
        r.case,
        r.solver,
        r.passed,
        checks.join("; "),
        r.failure,
        r.stats
    )
}

fn assert_passes(r: &CaseResult) {
    assert!(r.passed, "expected a pass: {}", describe(r));
    assert!(r.checks.iter().all(|c| c.passed && c.value.is_finite()));
    assert_eq!(csv_row(r)[2], "true");
}

/// A failure must be visible: not passed, a failing check (or the reason the run ended), and
/// `false` / `**FAIL**` in the CSV row and the markdown table.
fn assert_reported_failure(r: &CaseResult, c: &CaseInstance) {
    assert!(!r.passed, "expected a reported failure: {}", describe(r));
    assert!(
        r.failure.is_some() || r.checks.iter().any(|c| !c.passed),
        "{}",
        describe(r)
    );
    let row = csv_row(r);
    assert_eq!(row[2], "false");
    let md = markdown(std::slice::from_ref(r), std::slice::from_ref(c), "");
    assert!(
        md.contains(&format!("| {} | {} | **FAIL** |", r.case, r.solver)),
        "{md}"
    );
}

fn run(c: &CaseInstance, k: &str) -> CaseResult {
    run_case(c, &solver(k), Some(60.0))
}

fn solver(name: &str) -> SolverSpec {
    SolverSpec::named(name).unwrap()
}

fn find<'a>(cs: &'a [CaseInstance], name: &str) -> &'a CaseInstance {
    cs.iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no case {name}"))
}

#[test]
fn column_floor_carries_the_weight() {
    let c = &cases("column100.toml")[0];
    for k in ["nsgs", "clarabel"] {
        let r = run(c, k);
        assert_passes(&r);
        // The check's target is n m g: 20 discs of mass π under g = 1.
        let f = r.checks.iter().find(|c| c.name == "floor_force").unwrap();
        assert!((f.target - 20.0 * std::f64::consts::PI).abs() < 1e-12);
    }
}

#[test]
fn pyramid_floor_carries_the_weight_at_rest() {
    let c = &cases("pyramid.toml")[0];
    for k in ["nsgs", "clarabel"] {
        assert_passes(&run(c, k));
    }
}

#[test]
fn heavy_disc_is_supported_without_penetration() {
    let c = &cases("mass_ratio.toml")[0];
    for k in ["nsgs", "clarabel"] {
        let r = run(c, k);
        assert_passes(&r);
        let s = r.checks.iter().find(|c| c.name == "heavy_support").unwrap();
        assert!(
            (s.target - 1000.0 * std::f64::consts::PI).abs() < 1e-9,
            "{}",
            s.target
        );
    }
}

#[test]
fn confined_packing_rests_and_walls_balance_the_weight() {
    let c = &cases("confined.toml")[0];
    assert_passes(&run(c, "nsgs"));
}

#[test]
fn ramp_regimes_have_their_analytic_accelerations() {
    let cs = cases("ramp.toml");
    assert_eq!(cs.len(), 20);
    let mut regimes = std::collections::BTreeSet::new();
    for c in &cs {
        for k in ["nsgs", "clarabel"] {
            let r = run(c, k);
            assert_passes(&r);
            regimes.insert(r.metrics["regime"].clone());
        }
    }
    // All three regimes are exercised.
    assert_eq!(
        regimes.into_iter().collect::<Vec<_>>(),
        ["rest", "roll", "slide"]
    );
    // One known value: mu = 0.5, mu_R = 0.1 rolls with a = (2/3)(sin − 0.1 cos).
    let r = run(find(&cs, "ramp/mu0.5_muR0.1"), "nsgs");
    let th = 0.4f64.atan();
    assert!((r.checks[0].target - 2.0 / 3.0 * (th.sin() - 0.1 * th.cos())).abs() < 1e-15);
}

#[test]
fn cohesive_chain_holds_below_and_breaks_above_pull_off() {
    let hold = &cases("chain_hold.toml")[0];
    let brk = &cases("chain_break.toml")[0];
    for k in ["nsgs", "clarabel"] {
        assert_passes(&run(hold, k));
        assert_passes(&run(brk, k));
    }
}

#[test]
fn dla_arm_holds_below_and_moves_above_the_rolling_limit() {
    let hold = &cases("dla_arm_hold.toml")[0];
    let brk = &cases("dla_arm_break.toml")[0];
    // Clarabel resolves the static arm; NSGS hits its sweep cap on every step of this long
    // lever (rolling resistance propagating along a chain) and the residual motion exceeds
    // the hold tolerance: reported as failing.
    assert_passes(&run(hold, "clarabel"));
    let r = run(hold, "nsgs");
    assert_reported_failure(&r, hold);
    assert!(
        r.stats.status_counts[1] > 0,
        "the unconverged steps are counted: {}",
        describe(&r)
    );
    assert!(
        r.stats
            .first_unconverged
            .as_deref()
            .is_some_and(|s| s.contains("max_iter"))
    );
    for k in ["nsgs", "clarabel"] {
        let r = run(brk, k);
        assert_passes(&r);
        assert!(r.metrics.contains_key("load_limit"));
    }
}

#[test]
fn overlaps_are_pushed_out_with_bounded_energy() {
    let c = &cases("overlap_recovery.toml")[0];
    let r = run(c, "nsgs");
    assert_passes(&r);
    // The initial overlap is 0.1 r (minus jitter), and it was seen.
    assert!(r.stats.max_penetration > 0.05, "{}", describe(&r));
}

#[test]
fn far_from_the_origin_precision_is_lost_at_1e12() {
    for file in ["far_roll.toml", "far_pile.toml"] {
        let cs = cases(file);
        for k in ["nsgs", "clarabel"] {
            if k == "clarabel" && file == "far_pile.toml" {
                continue; // seconds per run; the full suite runs it
            }
            for c in &cs {
                let r = run(c, k);
                if c.name.ends_with("/1e12") {
                    assert_reported_failure(&r, c);
                } else {
                    assert_passes(&r);
                }
            }
        }
    }
}

#[test]
fn quasistatic_rest_double_precision_limit() {
    let cs = cases("quasistatic_rest.toml");
    for c in &cs {
        let r = run(c, "nsgs");
        let fc: f64 = c.scene.material.cohesion;
        // Up to F_c = 1e10 the lattice stays put; from 1e14 on (velocity error ~ tol·F_c h/m
        // and round-off ~ eps·F_c h/m) it cannot.
        if fc <= 1e10 {
            assert_passes(&r);
        } else {
            assert_reported_failure(&r, c);
        }
    }
    for name in ["quasistatic_rest/Fc1e2", "quasistatic_rest/Fc1e22"] {
        let c = find(&cs, name);
        let r = run(c, "clarabel");
        if name.ends_with("1e2") {
            assert_passes(&r)
        } else {
            assert_reported_failure(&r, c)
        }
    }
}

#[test]
fn quasistatic_compression_plateau() {
    let cs = cases("quasistatic_compression.toml");
    // F_c = 1e2 is not quasi-static (I_c = 0.18): σ/F_c differs from the plateau.
    let c = find(&cs, "quasistatic_compression/Fc1e2");
    assert_reported_failure(&run(c, "nsgs"), c);
    // Clarabel reaches the plateau at F_c = 1e10 and breaks down at 1e14.
    let c = find(&cs, "quasistatic_compression/Fc1e10");
    let r = run(c, "clarabel");
    assert_passes(&r);
    assert!(
        r.metrics.contains_key("stress_over_cohesion")
            && r.metrics.contains_key("reference_unconverged_steps")
    );
    let c = find(&cs, "quasistatic_compression/Fc1e14");
    let r = run(c, "clarabel");
    assert_reported_failure(&r, c);
    // At the paper's F_c neither solver resolves the compression.
    let c = find(&cs, "quasistatic_compression/Fc1e22");
    assert_reported_failure(&run(c, "nsgs"), c);
}

#[test]
fn every_case_file_loads_in_both_sizes_and_builds() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("hardcases");
    let files = case::case_files(&dir).unwrap();
    assert!(files.len() >= 14, "{files:?}");
    for f in files {
        for s in [Size::Small, Size::Full] {
            for c in load_case(&f, s).unwrap_or_else(|e| panic!("{e}")) {
                assert!(!c.description.is_empty(), "{} has no description", c.name);
                if s == Size::Small {
                    kneader::hardcases::runner::build_world(&c)
                        .unwrap_or_else(|e| panic!("{}: {e}", c.name));
                }
            }
        }
    }
}

const NAN_CASE: &str = r#"
description = "a disc so fast that its position overflows in the first step"
[time]
dt = 10.0
steps = 5
[[disc]]
x = 0.0
y = 0.0
r = 1.0
vx = 1.7e308
[[check]]
quantity = "max_speed"
target = 0.0
op = "le"
tol = 1.0
"#;

#[test]
fn a_non_finite_state_is_a_reported_failure_with_its_step() {
    let p = std::path::Path::new("nan.toml");
    let c = &case::expand("nan.toml", "nan", p, NAN_CASE, Size::Full).unwrap()[0];
    for k in ["nsgs", "clarabel"] {
        let r = run_case(c, &solver(k), None);
        assert_reported_failure(&r, c);
        let f = r.failure.as_deref().unwrap();
        assert!(f.starts_with("step 1:") && f.contains("not finite"), "{f}");
        assert_eq!(csv_row(&r)[23], f);
    }
}

#[test]
fn an_exhausted_time_budget_is_a_reported_failure() {
    let c = &cases("column100.toml")[0];
    let r = run_case(c, &solver("nsgs"), Some(1e-12));
    assert_reported_failure(&r, c);
    assert!(
        r.failure.as_deref().unwrap().contains("time budget"),
        "{:?}",
        r.failure
    );
    assert_eq!(r.stats.steps, 1);
}
