//! `kneader hardcases --record-unconverged DIR`: the problem of every step a solver does not
//! converge is written with its warm start, and re-solving it reproduces that step.

mod common;
use ccp_solvers::io::read_problem_file;
use ccp_solvers::{SolverSpec, residuals};
use common::{kneader_err, kneader_ok, scratch};
use std::path::Path;

/// A column of 12 discs on a floor; `max_iter` NSGS sweeps per step at tol 1e-13 (one sweep
/// cannot converge a 12-contact chain, 10^5 sweeps can).
fn case_dir(root: &Path, max_iter: usize) -> std::path::PathBuf {
    let d = root.join(format!("cases{max_iter}"));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("column.toml"),
        format!(
            r#"description = "a column of 12 discs on a floor"
gravity = [0.0, -1.0]

[time]
dt = 1e-3
steps = 8

[material]
mu = 0.3

[solver]
tol = 1e-13
max_iter = {max_iter}

[generator]
kind = "column"
n = 12

[[check]]
name = "penetration"
quantity = "max_penetration"
window = 100000
target = 0.0
op = "le"
tol = 1.0
"#
        ),
    )
    .unwrap();
    d
}

/// `kneader hardcases` on `cases` with NSGS, recording into `rec`, report into `out`.
fn run_suite(cases: &Path, rec: &Path, out: &Path) {
    kneader_ok(&[
        "hardcases",
        "--cases",
        cases.to_str().unwrap(),
        "--solvers",
        "nsgs",
        "--quiet",
        "--record-unconverged",
        rec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
}

fn csv_field(csv: &str, column: &str) -> String {
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let at = r
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == column)
        .unwrap_or_else(|| panic!("no column {column}"));
    r.records().next().unwrap().unwrap()[at].to_string()
}

#[test]
fn unconverged_steps_are_recorded_and_reproduce() {
    let tmp = scratch("hardcases-record-unconverged");
    let cases = case_dir(&tmp, 1);
    let (rec, out) = (tmp.join("rec"), tmp.join("hc"));
    run_suite(&cases, &rec, &out);
    let csv = std::fs::read_to_string(out.join("hardcases.csv")).unwrap();
    let unconverged: usize = csv_field(&csv, "max_iter").parse().unwrap();
    assert_eq!(unconverged, 8, "every step is cut at one sweep: {csv}");
    let dir = rec.join("column__nsgs");
    let index = std::fs::read_to_string(dir.join("index.csv")).unwrap();
    assert_eq!(index.lines().count(), 1 + unconverged, "{index}");

    // Re-solve each recorded step with the run's solver (one sweep, warm start from the file):
    // the largest residual is the run's, to the bit.
    let mut worst = 0.0f64;
    for line in index.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (ccp, meta, _) = read_problem_file(dir.join(f[0]), None).unwrap();
        assert!(meta.source.unwrap().contains("column with nsgs"));
        let mut r = kneader::compare::record::read_warm(&dir.join(f[6]), ccp.len()).unwrap();
        let mut spec: SolverSpec = "nsgs".parse().unwrap();
        spec = spec.with_tol(1e-13);
        if let SolverSpec::Nsgs(s) = &mut spec {
            s.max_iter = 1;
        }
        let mut solver = spec.build().unwrap();
        let info = solver.solve(&ccp, &mut r).unwrap();
        assert!(!info.status.is_converged());
        worst = worst.max(residuals(&ccp, &r).exact);
    }
    let reported: f64 = csv_field(&csv, "residual_max").parse().unwrap();
    assert_eq!(
        worst, reported,
        "re-solved {worst:e}, reported {reported:e}"
    );
}

#[test]
fn converged_runs_record_nothing_and_slurm_refuses() {
    let tmp = scratch("hardcases-record-converged");
    let cases = case_dir(&tmp, 100000);
    let (rec, out) = (tmp.join("rec"), tmp.join("hc"));
    run_suite(&cases, &rec, &out);
    let index = std::fs::read_to_string(rec.join("column__nsgs/index.csv")).unwrap();
    assert_eq!(index.lines().count(), 1, "{index}");
    let err = kneader_err(&[
        "hardcases",
        "--cases",
        cases.to_str().unwrap(),
        "--record-unconverged",
        rec.to_str().unwrap(),
        "--slurm",
        tmp.join("slurm").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("--record-unconverged and --slurm"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
