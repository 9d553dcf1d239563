//! `kneader compare` end to end on problems recorded from a tiny scene: the CSV has the
//! columns and one row per (problem, variant, tolerance), statuses are honest (a converged
//! exact-law Clarabel row meets its tolerance in the common residual), plots are written,
//! Siconos rows appear when Siconos is installed, and bad input is a one-line error.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn kneader(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kneader"))
        .args(args)
        .output()
        .expect("run kneader")
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("compare-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn record(d: &Path) -> PathBuf {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/box_compaction.toml");
    let rec = d.join("rec");
    ok(&kneader(&[
        "record",
        "--scene",
        scene.to_str().unwrap(),
        "--every",
        "400",
        "--steps",
        "1200",
        "--out",
        rec.to_str().unwrap(),
    ]));
    rec
}

fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect::<Vec<_>>())
        .collect::<Vec<_>>();
    for r in &rows {
        assert_eq!(r.len(), head.len(), "{r:?}");
    }
    (head, rows)
}

#[test]
fn every_solver_row_present_and_honest() {
    let d = scratch("wp");
    let rec = record(&d);
    let out = d.join("cmp");
    ok(&kneader(&[
        "compare",
        "--problems",
        rec.to_str().unwrap(),
        "--solvers",
        "nsgs,nsgs-cold,clarabel,clarabel-relaxed-dual",
        "--variants",
        "none",
        "--tols",
        "1e-4,1e-8",
        "--repeats",
        "2",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]));
    let (head, rows) = table(&out.join("results.csv"));
    for c in [
        "problem",
        "contacts",
        "solver",
        "tol",
        "status",
        "iterations",
        "residual_exact",
        "residual_relaxed",
        "time_s",
        "inner_iterations",
        "siconos_error",
        "max_penetration_velocity",
    ] {
        assert!(head.iter().any(|h| h == c), "column {c} missing: {head:?}");
    }
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let problems: std::collections::BTreeSet<&String> =
        rows.iter().map(|r| &r[col("problem")]).collect();
    assert_eq!(problems.len(), 3);
    assert_eq!(rows.len(), 3 * 4 * 2);
    for s in ["nsgs", "nsgs-cold", "clarabel", "clarabel-relaxed-dual"] {
        for t in ["1e-4", "1e-8"] {
            assert_eq!(
                rows.iter()
                    .filter(|r| r[col("solver")] == s && r[col("tol")] == t)
                    .count(),
                3,
                "{s} {t}"
            );
        }
    }
    let allowed = [
        "converged",
        "max_iter",
        "stalled",
        "numerical_failure",
        "infeasible",
        "error",
    ];
    for r in &rows {
        let status = r[col("status")].as_str();
        assert!(allowed.contains(&status), "{status}");
        let tol: f64 = r[col("tol")].parse().unwrap();
        let exact: f64 = r[col("residual_exact")].parse().unwrap();
        let relaxed: f64 = r[col("residual_relaxed")].parse().unwrap();
        let time: f64 = r[col("time_s")].parse().unwrap();
        assert!(time > 0.0 && time.is_finite());
        // Clarabel's exact-law target is the common exact residual: converged means met.
        if r[col("solver")] == "clarabel" && status == "converged" {
            assert!(exact <= tol, "{r:?}");
        }
        if r[col("solver")] == "clarabel-relaxed-dual" && status == "converged" {
            assert!(relaxed <= tol.max(1e-9) * 10.0, "{r:?}");
        }
        // Warm start was recorded and used.
        assert_eq!(r[col("warm_start")], "recorded");
    }
    // Both NSGS starts did work.
    let its = |s: &str| {
        rows.iter()
            .filter(|r| r[col("solver")] == s)
            .map(|r| r[col("iterations")].parse::<usize>().unwrap())
            .sum::<usize>()
    };
    assert!(its("nsgs-cold") > 0 && its("nsgs") > 0);
    for f in ["work_precision.svg", "work_precision.png", "summary.md"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 100, "{f}");
    }
}

#[test]
fn siconos_side_by_side_or_skipped() {
    let d = scratch("sic");
    let rec = record(&d);
    let out = d.join("cmp");
    let o = kneader(&[
        "compare",
        "--problems",
        rec.to_str().unwrap(),
        "--solvers",
        "nsgs",
        "--variants",
        "none",
        "--tols",
        "1e-6",
        "--repeats",
        "1",
        "--siconos",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    let installed = Command::new("/usr/bin/python3")
        .args(["-c", "import siconos.numerics"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !installed {
        assert!(err.contains("Siconos SKIPPED"), "{err}");
        eprintln!("SKIPPED: Siconos not installed");
        return;
    }
    let (head, rows) = table(&out.join("siconos.csv"));
    assert_eq!(rows.len(), 3, "one row per problem and tolerance");
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    for r in &rows {
        // Same error formula: Siconos's own 7-digit error agrees with ours on its solution.
        let ours: f64 = r[col("siconos_error")].parse().unwrap();
        let theirs: f64 = r[col("siconos_own_error")].parse().unwrap();
        assert!(
            (ours - theirs).abs() <= 1e-6 * theirs.max(1e-300) + 1e-15,
            "{r:?}"
        );
        assert!(
            r[col("kneader_siconos_error")].parse::<f64>().unwrap() <= ours,
            "{r:?}"
        );
        assert!(r[col("speedup")].parse::<f64>().unwrap() > 0.0);
    }
    let (h2, all) = table(&out.join("results.csv"));
    let s = h2.iter().position(|h| h == "solver").unwrap();
    assert!(all.iter().any(|r| r[s].starts_with("siconos-")));
}

#[test]
fn bad_input_is_one_line() {
    let d = scratch("bad");
    let rec = record(&d);
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = d.join("x");
    let r = rec.to_str().unwrap();
    for (args, needle) in [
        (vec!["--problems", r, "--tols", "1e-4,abc"], "abc"),
        (vec!["--problems", r, "--tols", "-1"], "-1"),
        (vec!["--problems", r, "--solvers", "gauss"], "gauss"),
        (vec!["--problems", r, "--solvers", "nsgs-dual"], "dual"),
        (vec!["--problems", "/nonexistent-dir"], "not a directory"),
        (
            vec!["--problems", empty.to_str().unwrap()],
            "no problem files",
        ),
        (vec!["--problems", r, "--repeats", "0"], "--repeats"),
    ] {
        let mut a = vec!["compare", "--out", o.to_str().unwrap()];
        a.extend(args.iter());
        let out = kneader(&a);
        assert!(!out.status.success(), "{a:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{a:?}: {err}");
        assert!(err.contains(needle), "{a:?}: {err}");
    }
    assert!(!o.exists());
}

/// The `x` attributes of the SVG `<text>` elements whose content is `label`, and the largest x
/// of any polyline point (the curves and error bars, all inside the axes).
fn svg_label_x(svg: &str, label: &str) -> Vec<f64> {
    let mut xs = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text ") {
        let t = &rest[i..];
        let end = t.find("</text>").unwrap();
        let el = &t[..end];
        let body = el[el.find('>').unwrap() + 1..].trim();
        if body == label {
            let a = el.find(" x=\"").unwrap() + 4;
            let b = a + el[a..].find('"').unwrap();
            xs.push(el[a..b].parse().unwrap());
        }
        rest = &t[end..];
    }
    xs
}

fn svg_max_polyline_x(svg: &str) -> f64 {
    let mut m: f64 = 0.0;
    for part in svg.split("<polyline").skip(1) {
        let a = part.find("points=\"").unwrap() + 8;
        let b = a + part[a..].find('"').unwrap();
        for p in part[a..b].split_whitespace() {
            m = m.max(p.split(',').next().unwrap().parse().unwrap());
        }
    }
    m
}

/// Issue 39 item 8: `compare --solvers nsgs,newton` compares the two named solvers (the
/// registry's variant sets only with `--variants all`), `summary.md` explains every variant in
/// one line, and the figure's legend stands outside the data.
#[test]
fn named_solvers_by_default_each_explained_legend_outside() {
    let d = scratch("names");
    let rec = record(&d);
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "compare",
            "--problems",
            rec.to_str().unwrap(),
            "--solvers",
            "nsgs,newton",
        ];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--tols", "1e-4,1e-8", "--repeats", "1", "--quiet", "--out"]);
        args.push(out.to_str().unwrap());
        ok(&kneader(&args));
        let (head, rows) = table(&out.join("results.csv"));
        let col = head.iter().position(|h| h == "solver").unwrap();
        let mut solvers: Vec<String> = Vec::new();
        for r in &rows {
            if !solvers.contains(&r[col]) {
                solvers.push(r[col].clone());
            }
        }
        let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
        let svg = std::fs::read_to_string(out.join("work_precision.svg")).unwrap();
        (solvers, summary, svg)
    };
    // The exact command of the issue, without --variants.
    let (solvers, summary, svg) = run(&d.join("default"), &[]);
    assert_eq!(solvers, ["nsgs", "newton"]);
    let legend: Vec<&str> = summary
        .split("## Variants\n\n")
        .nth(1)
        .expect("a Variants section")
        .lines()
        .take_while(|l| l.starts_with("- `"))
        .collect();
    assert_eq!(legend.len(), 2, "{summary}");
    assert!(
        legend[0].starts_with("- `nsgs`: nonsmooth Gauss-Seidel")
            && legend[0].contains("warm start from the recorded impulses"),
        "{legend:?}"
    );
    assert!(legend[1].starts_with("- `newton`: Newton"), "{legend:?}");
    // Legend labels right of every curve point: outside the data area.
    let right = svg_max_polyline_x(&svg);
    for s in ["nsgs", "newton"] {
        let xs = svg_label_x(&svg, s);
        assert_eq!(xs.len(), 1, "{s}: {xs:?}");
        assert!(
            xs[0] > right,
            "{s} label at x = {} inside the data (to {right})",
            xs[0]
        );
    }

    // --variants all is still there: twelve variants, each with its own explained line.
    let (solvers, summary, svg) = run(&d.join("all"), &["--variants", "all"]);
    assert_eq!(solvers.len(), 12, "{solvers:?}");
    let right = svg_max_polyline_x(&svg);
    for s in &solvers {
        let line = summary
            .lines()
            .find(|l| l.starts_with(&format!("- `{s}`: ")))
            .unwrap_or_else(|| panic!("{s} not explained:\n{summary}"));
        // Every modifier of the name is explained in words.
        for m in s.split('-').skip(1) {
            assert!(line.contains(&format!("`{m}`: ")), "{line}");
        }
        let xs = svg_label_x(&svg, s);
        assert!(xs.len() == 1 && xs[0] > right, "{s}: {xs:?} vs {right}");
    }
}
