//! `kneader compare --kneading` on a tiny prepared state: one CSV row per solver x tolerance,
//! the documented columns, the reference row at zero stress error and the others not.

mod common;

use common::{kneader_err, kneader_ok as kneader};
use std::path::Path;

#[test]
fn kneading_speed_against_error_table() {
    let tmp = std::env::temp_dir().join(format!("kneader_cmp_kneading_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let prep = tmp.join("prep");
    let out = tmp.join("out");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    kneader(&[
        "prepare",
        "--kind",
        "ballistic",
        "--n",
        "40",
        "--nu",
        "0.42",
        "--seed",
        "1",
        "--out",
        &s(&prep),
        "--quiet",
    ]);
    kneader(&[
        "compare",
        "--kneading",
        &s(&prep),
        "--steps",
        "30",
        "--solvers",
        "nsgs,clarabel",
        "--tols",
        "1e-3,1e-7",
        "--reference",
        "clarabel:1e-7",
        "--out",
        &s(&out),
        "--quiet",
    ]);
    let text = std::fs::read_to_string(out.join("kneading.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "solver,tol,wall_s,steps,not_converged,cohesion_not_converged,stress_err_x,stress_err_y,stress_err_max,nu_drift,max_penetration"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(
        rows.len(),
        4,
        "one row per solver x tol (reference reused): {text}"
    );
    let f = |r: &Vec<String>, k: usize| r[k].parse::<f64>().unwrap();
    let mut keys: Vec<(String, f64)> = rows.iter().map(|r| (r[0].clone(), f(r, 1))).collect();
    keys.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    assert_eq!(
        keys,
        vec![
            ("clarabel".to_string(), 1e-7),
            ("clarabel".to_string(), 1e-3),
            ("nsgs".to_string(), 1e-7),
            ("nsgs".to_string(), 1e-3),
        ]
    );
    for r in &rows {
        assert_eq!(r.len(), 11);
        assert_eq!(r[3], "30", "steps: {r:?}");
        assert!(f(r, 2) > 0.0, "wall time: {r:?}");
        // Steps whose cohesion fixed point stopped at its cap: counted (a number, at most all).
        assert!(
            r[5].parse::<usize>().unwrap() <= 30,
            "cohesion fixed point: {r:?}"
        );
        // Constant-area kneading: the volume fraction is kept to rounding.
        assert!(f(r, 9) < 1e-12, "nu drift: {r:?}");
        assert!(f(r, 10) >= 0.0 && f(r, 10) < 0.05, "penetration: {r:?}");
        let errs = [f(r, 6), f(r, 7), f(r, 8)];
        if r[0] == "clarabel" && f(r, 1) == 1e-7 {
            assert_eq!(errs, [0.0, 0.0, 0.0], "reference row: {r:?}");
        } else {
            assert!(errs.iter().all(|e| e.is_finite() && *e > 0.0), "{r:?}");
        }
    }
    // The loose solves are further from the reference than the tight NSGS solve.
    let err = |s: &str, t: f64| {
        let r = rows.iter().find(|r| r[0] == s && f(r, 1) == t).unwrap();
        f(r, 6).max(f(r, 7))
    };
    assert!(err("nsgs", 1e-7) < err("nsgs", 1e-3));
    assert!(err("nsgs", 1e-7) < err("clarabel", 1e-3));
    let md = std::fs::read_to_string(out.join("kneading.md")).unwrap();
    assert!(md.contains("clarabel (reference)"));
    assert!(
        md.contains("walls: membrane stiffness 1e6 F_c/r; cohesion rule: energy"),
        "{md}"
    );
    // Rigid walls on request, with Newton as reference; a negative stiffness is refused.
    let rigid = tmp.join("rigid");
    kneader(&[
        "compare",
        "--kneading",
        &s(&prep),
        "--steps",
        "10",
        "--solvers",
        "newton",
        "--tols",
        "1e-4",
        "--reference",
        "newton:1e-8",
        "--wall-stiffness",
        "0",
        "--cohesion-rule",
        "start-of-step",
        "--out",
        &s(&rigid),
        "--quiet",
    ]);
    let md = std::fs::read_to_string(rigid.join("kneading.md")).unwrap();
    assert!(
        md.contains("walls: rigid; cohesion rule: start-of-step"),
        "{md}"
    );
    let bad = s(&tmp.join("bad"));
    let e = kneader_err(&[
        "compare",
        "--kneading",
        &s(&prep),
        "--wall-stiffness",
        "-1",
        "--out",
        &bad,
    ]);
    assert!(
        e.contains("--wall-stiffness") && e.lines().count() == 1,
        "{e}"
    );
    assert!(out.join("kneading_error_vs_time.svg").exists());
    assert!(out.join("kneading_error_vs_time.png").exists());
    let _ = std::fs::remove_dir_all(&tmp);
}
