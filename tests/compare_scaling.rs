//! `kneader compare --scaling` with a chosen solver list (`--scaling-solvers`): one row per
//! state and solver, Newton among them, and the fitted exponents per solver; a bad list is one
//! error line before any child runs.

mod common;

use common::{kneader, kneader_ok as ok};
use std::path::Path;

#[test]
fn scaling_study_runs_the_solvers_it_is_given() {
    let tmp = std::env::temp_dir().join(format!("kneader_cmp_scaling_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let mut states = Vec::new();
    for n in ["30", "60"] {
        let prep = tmp.join(format!("prep{n}"));
        ok(&[
            "prepare",
            "--kind",
            "ballistic",
            "--n",
            n,
            "--nu",
            "0.42",
            "--seed",
            "1",
            "--out",
            &s(&prep),
            "--quiet",
        ]);
        states.push(s(&prep));
    }
    let out = tmp.join("out");
    let list = states.join(",");
    ok(&[
        "compare",
        "--scaling",
        &list,
        "--scaling-skip",
        "2",
        "--scaling-solvers",
        "newton:1e-10,nsgs-f3:1e-4",
        "--quiet",
        "--out",
        &s(&out),
    ]);
    let csv = std::fs::read_to_string(out.join("scaling.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 4, "2 states x 2 solvers:\n{csv}");
    for (k, r) in rows.iter().enumerate() {
        let (solver, tol, status) = (r[5], r[6], r[7]);
        let expect = if k % 2 == 0 {
            ("newton", "1e-10")
        } else {
            ("nsgs-f3", "1e-4")
        };
        assert_eq!((solver, tol), expect, "{csv}");
        let residual: f64 = r[9].parse().unwrap();
        // Newton's inner iterations are its factorisations: at least one per iteration.
        let (its, inner): (usize, usize) = (r[8].parse().unwrap(), r[12].parse().unwrap());
        if solver == "newton" {
            assert!(inner >= its.max(1), "{csv}");
        }
        // A converged row must meet its tolerance by the shared residual; any other status is
        // reported as it is (not asserted away).
        if status == "converged" {
            assert!(residual <= tol.parse::<f64>().unwrap(), "{csv}");
        }
    }
    let md = std::fs::read_to_string(out.join("scaling.md")).unwrap();
    assert!(md.contains("| newton solve at 1e-10 |"), "{md}");
    assert!(md.contains("| nsgs-f3 solve at 1e-4 |"), "{md}");

    for (bad, says) in [
        ("newton", "is not VARIANT:TOL"),
        ("newton:-1", "tolerance '-1'"),
        ("nosuch:1e-4", "nosuch"),
        (",", "empty list"),
    ] {
        let o = kneader(&[
            "compare",
            "--scaling",
            &list,
            "--scaling-solvers",
            bad,
            "--out",
            &s(&tmp.join("bad")),
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success()
                && e.contains("--scaling-solvers")
                && e.contains(says)
                && e.trim().lines().count() == 1,
            "{bad}: {e}"
        );
        assert!(!tmp.join("bad").exists());
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
