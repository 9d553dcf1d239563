//! A Newton step that does not converge must not hand a diverging iterate to the time stepper
//! (`solvers/src/newton/status.rs`, `BOUNDED` and `Candidate`). Measured on the full-size hard
//! cases before the bound: `far_pile/1e6` and `mass_ratio` with `--solvers newton` threw discs by
//! 1.2e7 r and 2.9e6 r (floor force 2.6e15 against 3.8e3). Both still fail their checks (that is
//! notes/newton.md's subject), but the largest penetration stays below 0.1 r.

mod common;

use common::kneader_ok;

#[test]
fn unconverged_newton_steps_do_not_throw_discs() {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = std::env::temp_dir().join(format!("kneader_newton_bounded_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let cases = format!("{root}/hardcases");
    kneader_ok(&[
        "hardcases",
        "--cases",
        &cases,
        "--size",
        "full",
        "--only",
        "far_pile,mass_ratio",
        "--solvers",
        "newton",
        "--quiet",
        "--time-budget",
        "120",
        "--out",
        out.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(out.join("hardcases.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(csv.as_bytes());
    let h = rdr.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (case, pen, steps, max_iter) = (
        col("case"),
        col("max_penetration"),
        col("steps"),
        col("max_iter"),
    );
    let mut seen = Vec::new();
    for r in rdr.records() {
        let r = r.unwrap();
        let name = r[case].to_string();
        let p: f64 = r[pen].parse().unwrap();
        println!(
            "{name}: max penetration {p:e}, {} steps, {} at max_iter",
            &r[steps], &r[max_iter]
        );
        if name == "far_pile/1e6" || name == "mass_ratio" {
            assert!(p < 0.1, "{name}: penetration {p} r");
            seen.push(name);
        }
    }
    assert_eq!(seen.len(), 2, "{csv}");
    let _ = std::fs::remove_dir_all(&out);
}
