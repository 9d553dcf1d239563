//! `kneader experiment --preset limit` end to end at a toy size (12 discs, 1 run per
//! preparation, 2 periods; ~15 s): every variant is computed, the report, CSV and figure are
//! written, a rerun resumes without recomputing and gives the same report, options the study
//! sets itself are refused, and the study computed in two `--runs` halves and merged (per
//! variant, or the two study folders at once) with `kneader aggregate` gives the same report.

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kneader"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kneader-limit-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn limit_study_writes_every_variant_and_resumes() {
    let d = tmp("toy");
    let ds = d.to_str().unwrap();
    let args = [
        "experiment",
        "--preset",
        "limit",
        "--n",
        "12",
        "--repetitions",
        "1",
        "--periods",
        "2",
        "--quiet",
        "--out",
        ds,
    ];
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(d.join("limit.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "axis",
        "value",
        "tol",
        "S",
        "S_se",
        "rel_change",
        "D",
        "D_se",
        "D_rel_change",
        "nonconverged_sample_fraction",
        "sample_median",
        "sample_max",
    ] {
        assert!(header.contains(&col), "column {col} missing: {header:?}");
    }
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    // 4 rate numbers, 3 time steps, 3 tolerances (the default once per axis).
    assert_eq!(rows.len(), 10, "{csv}");
    for axis in ["ic", "dt", "tol"] {
        let defaults = rows
            .iter()
            .filter(|r| {
                r[col("axis")] == axis && r[col("rel_change")].parse::<f64>().unwrap() == 0.0
            })
            .count();
        assert_eq!(defaults, 1, "axis {axis}: {csv}");
    }
    for r in &rows {
        let f: f64 = r[col("nonconverged_sample_fraction")].parse().unwrap();
        assert!((0.0..=1.0).contains(&f), "{r:?}");
        let (med, max): (f64, f64) = (
            r[col("sample_median")].parse().unwrap(),
            r[col("sample_max")].parse().unwrap(),
        );
        assert!(med <= max, "{r:?}");
        assert!(r[col("S")].parse::<f64>().unwrap().is_finite(), "{r:?}");
        assert!(r[col("D")].parse::<f64>().unwrap().is_finite(), "{r:?}");
    }
    // The slow-rate variant ran at the matched tolerance (100× tighter per decade of I_c).
    let tol_of = |axis: &str, value: f64| -> f64 {
        rows.iter()
            .find(|r| r[col("axis")] == axis && r[col("value")].parse::<f64>().unwrap() == value)
            .unwrap()[col("tol")]
        .parse()
        .unwrap()
    };
    assert_eq!(tol_of("ic", 1e-4), 1e-6, "{csv}");
    assert_eq!(tol_of("ic", 1e-2), 1e-4, "{csv}");
    let md = std::fs::read_to_string(d.join("limit.md")).unwrap();
    for s in [
        "## Verdict",
        "## ic",
        "## dt",
        "## tol",
        "| default |",
        "largest sample",
    ] {
        assert!(md.contains(s), "{s} missing from limit.md");
    }
    // One overall line per statistic, over the six ten-fold changes.
    for stat in ["- S: **", "- D: **"] {
        let line = md
            .lines()
            .find(|l| l.starts_with(stat))
            .unwrap_or_else(|| panic!("{md}"));
        assert!(
            ["**met**", "**not met**", "**not decided**"]
                .iter()
                .any(|v| line.contains(v)),
            "{line}"
        );
        assert!(
            line.contains("of 6 changes") || line.contains("all 6 changes"),
            "{line}"
        );
    }
    assert!(d.join("limit.svg").is_file());
    // Rerun: everything is done, nothing recomputed, same report.
    let out = bin().args(args).output().unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("0 runs to compute"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("limit.md")).unwrap(), md);
    // Options the study sets itself, or would ignore, are refused with one line naming them.
    for (opt, value) in [("--tol", "1e-3"), ("--radius-spread", "0")] {
        let out = bin()
            .args(["experiment", "--preset", "limit", opt, value, "--out", ds])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{opt}");
        let e = String::from_utf8_lossy(&out.stderr);
        let last = e.trim().lines().last().unwrap().to_string();
        assert!(
            last.contains("--preset limit varies") && last.contains(opt),
            "{opt}: {e}"
        );
    }
    // One volume fraction per study.
    let out = bin()
        .args([
            "experiment",
            "--preset",
            "limit",
            "--nu",
            "0.42,0.63",
            "--out",
            ds,
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--nu takes one value, got 2"));

    // The same study in two halves (`--runs`, as batch-array tasks would), each variant merged
    // with `kneader aggregate`, gives the same report as the single-machine run above.
    let (da, db, dc) = (tmp("half-a"), tmp("half-b"), tmp("merged"));
    let with_out = |out: &PathBuf, runs: Option<&str>| {
        let mut v: Vec<String> = args[..args.len() - 1]
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.push(out.to_str().unwrap().into());
        if let Some(r) = runs {
            v.extend(["--runs".to_string(), r.to_string()]);
        }
        bin().args(v).output().unwrap()
    };
    let out = with_out(&da, Some("0..7"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("9 of 16 runs still missing"), "{err}");
    assert!(!da.join("limit.md").exists());
    let out = with_out(&db, Some("7..16"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for entry in std::fs::read_dir(&d).unwrap() {
        let entry = entry.unwrap();
        if !entry.file_type().unwrap().is_dir() {
            continue;
        }
        let v = entry.file_name();
        let out = bin()
            .arg("aggregate")
            .arg(da.join(&v))
            .arg(db.join(&v))
            .arg("--out")
            .arg(dc.join(&v))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{v:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = with_out(&dc, None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains(" 0 runs to compute"));
    assert_eq!(std::fs::read_to_string(dc.join("limit.md")).unwrap(), md);
    assert_eq!(
        std::fs::read_to_string(dc.join("limit.csv")).unwrap(),
        std::fs::read_to_string(d.join("limit.csv")).unwrap()
    );
    // The study folders merged in one command (what the merge job of `--slurm` runs): the same
    // report; one half alone is refused, naming what is missing.
    let (de, df) = (tmp("merged-roots"), tmp("merged-half"));
    let out = bin()
        .arg("aggregate")
        .args([&da, &db])
        .arg("--out")
        .arg(&de)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(std::fs::read_to_string(de.join("limit.md")).unwrap(), md);
    assert_eq!(
        std::fs::read_to_string(de.join("limit.csv")).unwrap(),
        std::fs::read_to_string(d.join("limit.csv")).unwrap()
    );
    let out = bin()
        .arg("aggregate")
        .arg(&da)
        .arg("--out")
        .arg(&df)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("9 of 16 runs of the study still missing"), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    for x in [&d, &da, &db, &dc, &de, &df] {
        let _ = std::fs::remove_dir_all(x);
    }
}
