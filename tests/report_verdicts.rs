//! Issue 39 item 4: `summary.md` of `kneader experiment --preset tiny` prints no verdict for
//! data it shows to be invalid or empty. A run whose largest disc–disc overlap exceeds the
//! overlap budget is left out of the verdicts (and counted); with fewer than two valid runs a
//! verdict reads `not computable: run invalid: ...`; one period after the transient makes (b)
//! `not computable: one period after the transient`; with two periods in the pattern the table
//! says that periods 2 and 3 are equal by construction; `NaN` appears nowhere.
//!
//! The tiny preset runs without the overlap guard, so the budget does not change the runs (only
//! their validity): the same runs are judged against several budgets.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "kneader-report-verdicts-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `kneader experiment --preset tiny --out OUT EXTRA...`; returns `summary.md` and stderr. The
/// exit status is not asserted (a run over the overlap budget may end with a distinct code);
/// the summary must be written and nothing may panic.
fn tiny(out: &Path, extra: &[&str]) -> (String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_kneader"))
        .args([
            "experiment",
            "--preset",
            "tiny",
            "--out",
            out.to_str().unwrap(),
        ])
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!err.contains("panicked"), "{err}");
    let summary = std::fs::read_to_string(out.join("summary.md"))
        .unwrap_or_else(|e| panic!("no summary.md ({e}): {err}"));
    (summary, err)
}

/// Largest `disc_overlap` of each run (compaction and kneading samples), read from the run
/// files independently of the report: `(id, prep, overlap)`.
fn overlaps(out: &Path) -> Vec<(String, String, f64)> {
    let mut v = Vec::new();
    let mut dirs: Vec<_> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    dirs.sort();
    for d in dirs {
        let mut worst: f64 = 0.0;
        for f in ["compaction.csv", "series.csv"] {
            let s = std::fs::read_to_string(d.join(f)).unwrap();
            let mut lines = s.lines();
            let head: Vec<&str> = lines.next().unwrap().split(',').collect();
            let col = head.iter().position(|&c| c == "disc_overlap").unwrap();
            for l in lines {
                let x: f64 = l.split(',').nth(col).unwrap().parse().unwrap();
                worst = worst.max(x);
            }
        }
        let id = d.file_name().unwrap().to_string_lossy().to_string();
        let prep = id.split('-').next().unwrap().to_string();
        v.push((id, prep, worst));
    }
    v
}

/// The verdict rows of the main table: `(claim, statistic, verdict)`.
fn verdict_rows(summary: &str) -> Vec<(String, String, String)> {
    let table = summary
        .split("| claim | statistic | verdict |")
        .nth(1)
        .expect("verdict table");
    table
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let c: Vec<&str> = l.trim_matches('|').split(" | ").map(str::trim).collect();
            (c[0].to_string(), c[1].to_string(), c[2].to_string())
        })
        .collect()
}

fn row<'a>(rows: &'a [(String, String, String)], claim: &str) -> &'a (String, String, String) {
    rows.iter()
        .find(|r| r.0.starts_with(claim))
        .unwrap_or_else(|| panic!("no row {claim}: {rows:?}"))
}

#[test]
fn tiny_preset_prints_no_verdict_beside_invalid_runs() {
    let out = tmp("default");
    let (summary, err) = tiny(&out, &[]);
    assert!(!summary.contains("NaN"), "{summary}");
    assert!(!err.contains("NaN"), "{err}");
    // The validity table agrees with the run files: every run over 1e-3 r is listed invalid.
    let ov = overlaps(&out);
    for prep in ["ballistic", "dla"] {
        let valid = ov.iter().filter(|r| r.1 == prep && r.2 <= 1e-3).count();
        let line = format!("| 0.42 | {prep} | {valid} of 2 |");
        assert!(summary.contains(&line), "{line} missing:\n{summary}");
    }
    for (id, _, o) in ov.iter().filter(|r| r.2 > 1e-3) {
        assert!(
            summary.contains(&format!("{id} (")),
            "{id} ({o}) not listed invalid"
        );
    }
    let rows = verdict_rows(&summary);
    let few = ["ballistic", "dla"]
        .iter()
        .any(|p| ov.iter().filter(|r| r.1 == *p && r.2 <= 1e-3).count() < 2);
    // This is the case the issue saw (every tiny run overlaps by 0.2-1.9 r); if the physics
    // ever keeps two runs per preparation valid, the test says so instead of passing vacuously.
    assert!(few, "tiny runs are valid now: {ov:?}");
    for claim in ["(a)", "(b)", "(c)"] {
        let r = row(&rows, claim);
        assert!(
            r.2.starts_with("not computable: run invalid: overlap up to ")
                && r.2.contains("> budget 1e-3 r"),
            "{r:?}"
        );
        assert!(!r.2.contains("**"), "{r:?}");
    }
    assert_eq!(
        row(&rows, "(d)").2,
        "not computable: not run in this preset (needs nu = 0.42 and 0.63)"
    );
    // The strut section's second table and the numbers table: no number stands for nothing.
    assert!(
        summary.contains("not computable (no valid run)"),
        "{summary}"
    );
    // The command line prints the same reasons.
    assert!(
        err.contains("-> not computable: run invalid: overlap up to "),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn invalid_runs_are_left_out_and_counted() {
    let out = tmp("three");
    tiny(&out, &["--repetitions", "3"]);
    let mut ov: Vec<f64> = overlaps(&out).iter().map(|r| r.2).collect();
    ov.sort_by(f64::total_cmp);
    let (worst, second) = (ov[5], ov[4]);
    assert!(worst > second, "{ov:?}");
    // A budget between the two largest overlaps leaves exactly the worst run out.
    let budget = format!("{}", 0.5 * (worst + second));
    let out2 = tmp("three-budget");
    let (summary, _) = tiny(&out2, &["--repetitions", "3", "--overlap-budget", &budget]);
    assert!(!summary.contains("NaN"), "{summary}");
    let rows = verdict_rows(&summary);
    for claim in ["(a)", "(c)"] {
        let r = row(&rows, claim);
        assert!(r.2 == "**holds**" || r.2 == "**does not hold**", "{r:?}");
        assert!(
            r.1.contains("1 of 3 ") && r.1.contains(" runs left out as invalid (overlap up to "),
            "{r:?}"
        );
    }
    // Three periods are not run: (b) is not computable for that reason, not for the runs.
    let b = row(&rows, "(b)");
    assert!(
        b.2.starts_with("not computable: one period after the transient"),
        "{b:?}"
    );
    for d in [out, out2] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn two_periods_in_the_pattern_are_said_to_be_equal_by_construction() {
    let out = tmp("periods3");
    let (summary, err) = tiny(&out, &["--overlap-budget", "10", "--periods", "3"]);
    assert!(!summary.contains("NaN"), "{summary}");
    assert!(
        summary.contains("| 0.42 | ballistic | 2 of 2 | none |"),
        "{summary}"
    );
    // Every period-2 and period-3 row says it; the two chi are the same number.
    let table: Vec<&str> = summary
        .lines()
        .filter(|l| l.starts_with("| ballistic | sigma_") || l.starts_with("| dla | sigma_"))
        .collect();
    assert_eq!(table.len(), 12, "{summary}");
    for pair in table.chunks(3) {
        let chi = |l: &str| l.split(" | ").nth(3).unwrap().to_string();
        assert!(!chi(pair[0]).contains("construction"), "{pair:?}");
        assert_eq!(
            chi(pair[1]).replace("(= period 3, by construction)", ""),
            chi(pair[2]).replace("(= period 2, by construction)", ""),
            "{pair:?}"
        );
        assert!(
            chi(pair[1]).ends_with("(= period 3, by construction)"),
            "{pair:?}"
        );
    }
    let rows = verdict_rows(&summary);
    let b = row(&rows, "(b)");
    assert!(b.2.starts_with("**"), "{b:?}");
    assert!(b.1.contains("equal by construction"), "{b:?}");
    assert!(err.contains("equal by construction"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}
