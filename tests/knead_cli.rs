//! `kneader experiment` / `aggregate` / `knead` end to end on the tiny preset: resume and
//! distributed subsets give the single-machine result bit for bit; bad input is a one-line
//! error.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kneader"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kneader-knead-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_ok(args: &[&str]) {
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "kneader {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// One-line error with exit code 1.
fn run_err(args: &[&str]) -> String {
    let out = bin().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "kneader {args:?} should fail");
    let e = String::from_utf8_lossy(&out.stderr).trim().to_string();
    let last = e.lines().last().unwrap_or("").to_string();
    assert!(
        last.starts_with("kneader: error: "),
        "not an error line: {e}"
    );
    assert!(!last.contains("panicked"), "{e}");
    last
}

/// `kneader experiment --preset tiny --out OUT EXTRA... --quiet`.
fn tiny<'a>(out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "experiment",
        "--preset",
        "tiny",
        "--out",
        out.to_str().unwrap(),
    ];
    v.extend_from_slice(extra);
    v.push("--quiet");
    v
}

/// Every deterministic result file of an analysed experiment, by relative path.
fn results(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v = Vec::new();
    for sub in ["curves", "runs"] {
        collect(&dir.join(sub), dir, &mut v);
    }
    v.push((
        "summary.md".into(),
        std::fs::read(dir.join("summary.md")).unwrap(),
    ));
    v.push((
        "experiment.toml".into(),
        std::fs::read(dir.join("experiment.toml")).unwrap(),
    ));
    v.sort();
    v
}

fn collect(d: &Path, root: &Path, v: &mut Vec<(String, Vec<u8>)>) {
    for e in std::fs::read_dir(d).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            collect(&p, root, v);
        } else if p.extension().is_some_and(|x| x == "csv") {
            v.push((
                p.strip_prefix(root).unwrap().display().to_string(),
                std::fs::read(&p).unwrap(),
            ));
        }
    }
}

fn same(a: &Path, b: &Path) {
    let (ra, rb) = (results(a), results(b));
    let names = |r: &[(String, Vec<u8>)]| r.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&ra), names(&rb));
    for ((n, x), (_, y)) in ra.iter().zip(&rb) {
        assert!(
            x == y,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn resume_and_aggregate_equal_the_single_run() {
    let a = tmp("single");
    run_ok(&tiny(&a, &[]));
    for f in [
        "summary.md",
        "figures/fig3_nu0.42.svg",
        "figures/fig5.png",
        "figures/fig2e_ballistic_nu0.42.png",
        "curves/period_dla_nu0.42.csv",
    ] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    let summary = std::fs::read_to_string(a.join("summary.md")).unwrap();
    assert!(
        summary.contains("(a) nu = 0.42") && summary.contains("(d) nu = 0.63"),
        "{summary}"
    );

    // Distributed: two subsets, merged.
    let (b, c, d) = (tmp("part-b"), tmp("part-c"), tmp("merged"));
    run_ok(&tiny(&b, &["--runs", "0..2"]));
    assert!(
        !b.join("summary.md").exists(),
        "a subset must not be analysed"
    );
    run_ok(&tiny(&c, &["--runs", "2..4"]));
    run_ok(&[
        "aggregate",
        b.to_str().unwrap(),
        c.to_str().unwrap(),
        "--out",
        d.to_str().unwrap(),
    ]);
    same(&a, &d);

    // Interrupted: one run done, then the full command resumes.
    let e = tmp("resumed");
    run_ok(&tiny(&e, &["--runs", "1"]));
    let before = std::fs::read(e.join("runs/ballistic-nu0.42-r001/run.toml")).unwrap();
    run_ok(&tiny(&e, &[]));
    assert_eq!(
        before,
        std::fs::read(e.join("runs/ballistic-nu0.42-r001/run.toml")).unwrap(),
        "finished run recomputed"
    );
    same(&a, &e);

    // More repetitions extend an experiment: its finished runs are kept.
    let f = tmp("extended");
    run_ok(&tiny(&f, &["--repetitions", "1"]));
    let first = std::fs::read(f.join("runs/dla-nu0.42-r000/run.toml")).unwrap();
    assert!(!f.join("runs/dla-nu0.42-r001").exists());
    run_ok(&tiny(&f, &[]));
    assert_eq!(
        first,
        std::fs::read(f.join("runs/dla-nu0.42-r000/run.toml")).unwrap(),
        "finished run recomputed on extension"
    );
    same(&a, &f);
    // Fewer repetitions than the directory holds are another experiment.
    let msg = run_err(&tiny(&f, &["--repetitions", "1"]));
    assert!(
        msg.contains("other settings") && msg.contains("runs"),
        "{msg}"
    );

    // A different experiment in the same directory is refused.
    let msg = run_err(&tiny(&a, &["--seed", "2"]));
    assert!(
        msg.contains("other settings") && msg.contains("seed"),
        "{msg}"
    );

    // `kneader knead` on a compacted state of the experiment.
    let init = a.join("runs/dla-nu0.42-r000/compacted");
    let k = tmp("knead");
    // At this coarse step the tiny run leaves disc overlaps far above the budget: the results
    // are written and the exit code says not to trust them (7); this test checks the files.
    let o = bin()
        .args([
            "knead",
            "--init",
            init.to_str().unwrap(),
            "--periods",
            "1",
            "--dt",
            "4e-3",
            "--every",
            "5",
            "--out",
            k.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(matches!(o.status.code(), Some(0) | Some(7)), "{err}");
    if o.status.code() == Some(7) {
        assert!(
            err.trim().lines().last().unwrap().contains("overlap"),
            "{err}"
        );
    }
    let series = std::fs::read_to_string(k.join("series.csv")).unwrap();
    assert!(series.starts_with("t,t_over_T,eps_x,"), "{}", &series[..60]);
    assert!(k.join("cycle1/state.csv").is_file() && k.join("stress.svg").is_file());
    let msg = run_err(&[
        "knead",
        "--init",
        init.to_str().unwrap(),
        "--amplitude",
        "-1",
        "--out",
        k.to_str().unwrap(),
    ]);
    assert!(msg.contains("--amplitude") && msg.contains("-1"), "{msg}");

    for p in [a, b, c, d, e, f, k] {
        let _ = std::fs::remove_dir_all(p);
    }
}

/// Every file under `d`, relative to it.
fn files(d: &Path) -> Vec<String> {
    let mut v = Vec::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(x) = stack.pop() {
        for e in std::fs::read_dir(&x).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                v.push(p.strip_prefix(d).unwrap().display().to_string());
            }
        }
    }
    v.sort();
    v
}

/// A long study commits run records (`aggregate --records`), not run trees: the report rebuilt
/// from the records is the report of the trees, a partial report says what it is over, and the
/// records hold no state files.
#[test]
fn run_records_rebuild_the_report() {
    let (a, b, c, r) = (
        tmp("rec-full"),
        tmp("rec-b"),
        tmp("rec-c"),
        tmp("rec-records"),
    );
    run_ok(&tiny(&a, &[]));
    run_ok(&tiny(&b, &["--runs", "0..2"]));
    // Only ballistic runs so far: the records are merged, but a partial report needs one run
    // of each preparation.
    let o = bin()
        .args([
            "aggregate",
            b.to_str().unwrap(),
            "--out",
            r.to_str().unwrap(),
            "--records",
            "--partial",
        ])
        .output()
        .unwrap();
    let msg = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{msg}");
    assert!(
        msg.contains("no partial report yet") && msg.contains("nu = 0.42, dla"),
        "{msg}"
    );
    assert!(!r.join("summary.md").exists());
    assert!(r.join("runs/ballistic-nu0.42-r001/series.csv.gz").is_file());
    run_ok(&tiny(&c, &["--runs", "2"]));
    run_ok(&[
        "aggregate",
        b.to_str().unwrap(),
        c.to_str().unwrap(),
        "--out",
        r.to_str().unwrap(),
        "--records",
        "--partial",
    ]);
    let partial = std::fs::read_to_string(r.join("summary.md")).unwrap();
    assert!(
        partial.contains("Partial report: 3 of 4 runs finished")
            && partial.contains("nu = 0.42, dla: 1 of 2 (dla-nu0.42-r000)"),
        "{partial}"
    );
    // The rest, computed later in another folder, merged into the records.
    run_ok(&tiny(&c, &["--runs", "3"]));
    run_ok(&[
        "aggregate",
        c.to_str().unwrap(),
        r.to_str().unwrap(),
        "--out",
        r.to_str().unwrap(),
        "--records",
    ]);
    let kept = files(&r);
    assert!(
        kept.iter()
            .all(|f| !f.ends_with("state.csv") && !f.ends_with("contacts.csv")),
        "{kept:?}"
    );
    assert!(kept.contains(&"runs/dla-nu0.42-r001/series.csv.gz".to_string()));
    assert!(kept.contains(&"runs/dla-nu0.42-r000/cycle1/snapshot.png".to_string()));
    assert!(
        !kept
            .iter()
            .any(|f| f.starts_with("runs/dla-nu0.42-r001/cycle1"))
    );
    // The report from the records is the report from the run trees.
    let report = |d: &Path| {
        let mut v: Vec<(String, Vec<u8>)> = files(d)
            .into_iter()
            .filter(|f| f.starts_with("curves/") || f == "summary.md")
            .map(|f| (f.clone(), std::fs::read(d.join(&f)).unwrap()))
            .collect();
        v.sort();
        v
    };
    let (ra, rr) = (report(&a), report(&r));
    assert_eq!(ra.len(), rr.len());
    for ((n, x), (m, y)) in ra.iter().zip(&rr) {
        assert_eq!(n, m);
        assert!(x == y, "{n} differs between the run trees and the records");
    }
    // And it is rebuilt from the records alone.
    std::fs::remove_file(r.join("summary.md")).unwrap();
    run_ok(&["aggregate", r.to_str().unwrap()]);
    assert_eq!(report(&a), report(&r));
    // Only experiments have records.
    let msg = run_err(&["aggregate", b.join("runs").to_str().unwrap(), "--records"]);
    assert_eq!(msg.trim().lines().count(), 1, "{msg}");
    for p in [a, b, c, r] {
        let _ = std::fs::remove_dir_all(p);
    }
}

#[test]
fn bad_input_is_a_one_line_error() {
    let out = tmp("bad");
    let msg = run_err(&[
        "knead",
        "--init",
        "/nonexistent/kneader-state",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        msg.contains("/nonexistent/kneader-state") && msg.contains("state.csv"),
        "{msg}"
    );
    let msg = run_err(&[
        "experiment",
        "--preset",
        "huge",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(msg.contains("unknown preset 'huge'"), "{msg}");
    let msg = run_err(&[
        "experiment",
        "--preset",
        "tiny",
        "--nu",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(msg.contains("0.5"), "{msg}");
    let msg = run_err(&[
        "experiment",
        "--preset",
        "tiny",
        "--runs",
        "3..9",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(msg.contains("--runs"), "{msg}");
    let msg = run_err(&[
        "experiment",
        "--preset",
        "tiny",
        "--solver",
        "bogus",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(msg.contains("--solver bogus"), "{msg}");
    let msg = run_err(&["aggregate", "/nonexistent/kneader-exp"]);
    assert!(msg.contains("experiment.toml"), "{msg}");
    let _ = std::fs::remove_dir_all(out);
}

/// `--solver` chooses the experiment's solver through the registry (here Newton), and the
/// summary says which solver computed it.
#[test]
fn experiment_runs_with_the_solver_given() {
    let out = tmp("newton");
    run_ok(&[
        "experiment",
        "--preset",
        "tiny",
        "--solver",
        "newton",
        "--threads",
        "1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("solver newton tol"), "{summary}");
    let _ = std::fs::remove_dir_all(out);
}
