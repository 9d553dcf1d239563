//! `kneader compare --kneading STATE --periods K` on a tiny prepared state (40 discs, a coarse
//! step): one CSV row per run and period in grid order; the period averages, step counts and
//! unconverged steps are those `kneader knead` reports for the same solver, tolerance and
//! periods (its own `series.csv` and `summary.md`); an iteration cap too low to converge shows
//! in `not_converged`; a study run again keeps its finished runs and recomputes the missing one
//! with the same bits (timing columns aside); options that do not apply are refused on one line.

mod common;

use common::{kneader, kneader_err, kneader_ok, scratch};
use std::collections::HashMap;
use std::path::Path;

/// The columns of `periods.csv` (the module docs of `kneader::compare::periods`).
const HEADER: &str = "solver,tol,status,period,sigma_x,sigma_y,d_sigma_x,d_sigma_y,period_wall_s,period_steps,wall_s,cpu_s,steps,iterations_per_step,inner_per_step,not_converged,tightened,cohesion_not_converged,max_overlap,over_budget,error";

/// Columns that hold times (differ from run to run).
const TIMING: [&str; 3] = ["period_wall_s", "wall_s", "cpu_s"];

fn s(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

/// The rows of a `periods.csv` as column → field maps (no field holds a comma here).
fn rows(text: &str) -> Vec<HashMap<String, String>> {
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), HEADER);
    let cols: Vec<&str> = HEADER.split(',').collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), cols.len(), "{l}");
            cols.iter()
                .zip(f)
                .map(|(c, v)| (c.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

fn num(r: &HashMap<String, String>, c: &str) -> f64 {
    r[c].parse()
        .unwrap_or_else(|e| panic!("column {c} = '{}': {e}", r[c]))
}

/// `kneader knead` of `prep` for `periods` periods with the study's step; its period averages
/// (mean of the `series.csv` rows with ⌊t/T⌋ = k − 1, in row order, as the module docs define
/// them), its unconverged steps (summed over the rows) and its `summary.md`.
fn knead(
    prep: &Path,
    out: &Path,
    periods: usize,
    extra: &[&str],
) -> (Vec<(f64, f64)>, u64, String) {
    let mut args = vec![
        "knead".to_string(),
        "--init".into(),
        s(prep),
        "--periods".into(),
        periods.to_string(),
        "--dt".into(),
        "4e-3".into(),
        "--out".into(),
        s(out),
        "--quiet".into(),
    ];
    args.extend(extra.iter().map(|x| x.to_string()));
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = kneader(&a);
    // At this coarse step some runs end above the overlap budget (exit code 7) or, capped,
    // mostly unconverged (3): written all the same.
    assert!(
        matches!(o.status.code(), Some(0) | Some(3) | Some(7)),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let mut lines = series.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (ct, cx, cy, cn) = (
        col("t_over_T"),
        col("sigma_x"),
        col("sigma_y"),
        col("nonconverged"),
    );
    let mut sums = vec![(0.0, 0.0, 0usize); periods];
    let mut nonconverged = 0u64;
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        nonconverged += f[cn].parse::<u64>().unwrap();
        let p = f[ct].parse::<f64>().unwrap().floor();
        if p >= 0.0 && (p as usize) < periods {
            let e = &mut sums[p as usize];
            e.0 += f[cx].parse::<f64>().unwrap();
            e.1 += f[cy].parse::<f64>().unwrap();
            e.2 += 1;
        }
    }
    let avg = sums
        .into_iter()
        .map(|(x, y, n)| (x / n as f64, y / n as f64))
        .collect();
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    (avg, nonconverged, md)
}

/// The numbers of knead's summary line "- N steps in .. s (.. s in the solver), X
/// iterations/step, U steps not converged, G steps tightened by the overlap guard".
fn knead_counts(md: &str) -> (u64, String, u64, u64) {
    let line = md
        .lines()
        .find(|l| l.contains(" iterations/step, "))
        .unwrap_or_else(|| panic!("{md}"));
    let w: Vec<&str> = line.split_whitespace().collect();
    let at = |word: &str, back: usize| {
        let k = w.iter().position(|x| x.starts_with(word)).unwrap();
        w[k - back].trim_end_matches(',').to_string()
    };
    (
        w[1].parse().unwrap(),
        at("iterations/step", 1),
        at("converged,", 3).parse().unwrap(),
        at("tightened", 2).parse().unwrap(),
    )
}

#[test]
fn whole_periods_match_knead() {
    let tmp = scratch("compare_periods");
    let prep = tmp.join("prep");
    kneader_ok(&[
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
    let out = tmp.join("study");
    let study = |out: &Path| {
        kneader_ok(&[
            "compare",
            "--kneading",
            &s(&prep),
            "--periods",
            "2",
            "--dt",
            "4e-3",
            "--solvers",
            "newton,nsgs-f3",
            "--tols",
            "1e-2,1e-3",
            "--out",
            &s(out),
            "--quiet",
        ])
    };
    study(&out);
    let text = std::fs::read_to_string(out.join("periods.csv")).unwrap();
    let rs = rows(&text);
    // One row per run and period, grid order: variant outer, tolerance inner.
    let keys: Vec<(String, String, String)> = rs
        .iter()
        .map(|r| (r["solver"].clone(), r["tol"].clone(), r["period"].clone()))
        .collect();
    let want: Vec<(String, String, String)> = [
        ("newton", "0.01"),
        ("newton", "0.001"),
        ("nsgs-f3", "0.01"),
        ("nsgs-f3", "0.001"),
    ]
    .iter()
    .flat_map(|(v, t)| ["1", "2"].map(|p| (v.to_string(), t.to_string(), p.to_string())))
    .collect();
    assert_eq!(keys, want, "{text}");
    for r in &rs {
        assert_eq!(r["status"], "ok", "{r:?}");
        assert_eq!(r["error"], "");
        // 2 periods of S = 360 steps at dt 4e-3, A = 0.36 (T = 1.44); a compacted ballistic
        // rectangle starts at t = 0.
        assert_eq!(r["steps"], "720", "{r:?}");
        assert_eq!(r["period_steps"], "360", "{r:?}");
        assert!(num(r, "wall_s") > 0.0 && num(r, "period_wall_s") > 0.0);
        assert!(num(r, "iterations_per_step") >= 1.0);
        assert!(num(r, "inner_per_step") >= num(r, "iterations_per_step") - 1e-12);
        let nc = num(r, "not_converged");
        assert!((0.0..=720.0).contains(&nc), "{r:?}");
        assert!(num(r, "max_overlap") >= 0.0);
        assert_eq!(
            r["over_budget"] == "true",
            num(r, "max_overlap") > 1e-3,
            "{r:?}"
        );
        // The reference is the first variant at the smallest tolerance.
        let (dx, dy) = (num(r, "d_sigma_x"), num(r, "d_sigma_y"));
        if r["solver"] == "newton" && r["tol"] == "0.001" {
            assert_eq!((dx, dy), (0.0, 0.0), "{r:?}");
        } else {
            assert!(
                dx.is_finite() && dy.is_finite() && (dx != 0.0 || dy != 0.0),
                "{r:?}"
            );
            let rf = rs
                .iter()
                .find(|q| {
                    q["solver"] == "newton" && q["tol"] == "0.001" && q["period"] == r["period"]
                })
                .unwrap();
            assert_eq!(dx, num(r, "sigma_x") - num(rf, "sigma_x"));
            assert_eq!(dy, num(r, "sigma_y") - num(rf, "sigma_y"));
        }
    }

    // The strong test: knead's own files for the same solver, tolerance and periods.
    for (solver, tol) in [("nsgs-f3", "1e-3"), ("newton", "1e-2")] {
        let k = tmp.join(format!("knead-{solver}-{tol}"));
        let (avg, nonconv, md) = knead(&prep, &k, 2, &["--solver", solver, "--tol", tol]);
        let t = format!("{:?}", tol.parse::<f64>().unwrap());
        let mine: Vec<&HashMap<String, String>> = rs
            .iter()
            .filter(|r| r["solver"] == solver && r["tol"] == t)
            .collect();
        assert_eq!(mine.len(), 2);
        for (r, (ax, ay)) in mine.iter().zip(&avg) {
            // Same trajectory, same rows, same summation order: the same bits.
            assert_eq!(
                num(r, "sigma_x"),
                *ax,
                "{solver} {tol} period {}",
                r["period"]
            );
            assert_eq!(
                num(r, "sigma_y"),
                *ay,
                "{solver} {tol} period {}",
                r["period"]
            );
        }
        let (steps, its, nc, tightened) = knead_counts(&md);
        assert_eq!(steps, 720, "{md}");
        assert_eq!(nc, nonconv, "knead's summary against its series: {md}");
        assert_eq!(num(mine[0], "not_converged") as u64, nc, "{md}");
        assert_eq!(num(mine[0], "tightened") as u64, tightened, "{md}");
        assert_eq!(
            format!("{:.1}", num(mine[0], "iterations_per_step")),
            its,
            "{md}"
        );
        let overlap = md
            .lines()
            .find(|l| l.starts_with("- largest disc overlap "))
            .unwrap();
        assert!(
            overlap.starts_with(&format!(
                "- largest disc overlap {:.3e} r",
                num(mine[0], "max_overlap")
            )),
            "{overlap}"
        );
    }

    // An iteration cap far too low to converge: counted, and as knead counts it.
    let capped = tmp.join("capped");
    kneader_ok(&[
        "compare",
        "--kneading",
        &s(&prep),
        "--periods",
        "1",
        "--dt",
        "4e-3",
        "--solvers",
        "nsgs-f3",
        "--tols",
        "1e-4",
        "--max-iter",
        "2",
        "--out",
        &s(&capped),
        "--quiet",
    ]);
    let rc = rows(&std::fs::read_to_string(capped.join("periods.csv")).unwrap());
    assert_eq!(rc.len(), 1);
    let nc = num(&rc[0], "not_converged");
    assert!(nc > 100.0, "{:?}", rc[0]);
    let (_, knc, _) = knead(
        &prep,
        &tmp.join("knead-capped"),
        1,
        &["--solver", "nsgs-f3", "--tol", "1e-4", "--max-iter", "2"],
    );
    assert_eq!(nc as u64, knc);
    let md = std::fs::read_to_string(capped.join("summary.md")).unwrap();
    assert!(
        md.contains("mixes numerical error with the chaotic"),
        "{md}"
    );
    assert!(md.contains("did **not** converge"), "{md}");

    // Run again after an interruption (the last run's rows lost): the finished runs are kept
    // as they are, the missing one is run again with the same bits but its times.
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(
        out.join("periods.csv"),
        lines[..lines.len() - 2].join("\n") + "\n",
    )
    .unwrap();
    let o = kneader_ok(&[
        "compare",
        "--kneading",
        &s(&prep),
        "--periods",
        "2",
        "--dt",
        "4e-3",
        "--solvers",
        "newton,nsgs-f3",
        "--tols",
        "1e-2,1e-3",
        "--out",
        &s(&out),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("3 of 4 runs finished earlier"), "{err}");
    let again = std::fs::read_to_string(out.join("periods.csv")).unwrap();
    let ra = rows(&again);
    assert_eq!(ra.len(), rs.len());
    for (k, (a, b)) in ra.iter().zip(&rs).enumerate() {
        for (c, v) in a {
            if k < 6 || !TIMING.contains(&c.as_str()) {
                assert_eq!(v, &b[c], "row {k} column {c}");
            }
        }
    }
    assert!(out.join("summary.md").is_file());
    assert!(out.join("periods_work_precision.svg").is_file());
    assert!(out.join("periods_work_precision.png").is_file());

    // Options that do not apply, and a directory of another study: one line, non-zero exit.
    let bad = s(&tmp.join("bad"));
    let p = s(&prep);
    let base = ["compare", "--kneading", &p, "--out", &bad];
    let with = |extra: &[&str]| {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        kneader_err(&v)
    };
    let grid = ["--solvers", "newton", "--tols", "1e-3"];
    for (extra, expect) in [
        (
            vec!["--periods", "1", "--steps", "10"],
            "--steps applies to --kneading without --periods",
        ),
        (
            vec!["--periods", "1", "--reference", "newton:1e-8"],
            "--reference applies to --kneading without --periods",
        ),
        (
            vec!["--periods", "1", "--tols", "1e-3"],
            "--kneading --periods needs --solvers",
        ),
        (
            vec!["--periods", "1", "--solvers", "newton"],
            "--kneading --periods needs --tols",
        ),
        (
            vec!["--dt", "1e-3"],
            "--dt applies to --kneading --periods only",
        ),
        (
            vec!["--max-iter", "3"],
            "--max-iter applies to --kneading --periods only",
        ),
        (vec!["--periods", "0"], "--periods must be at least 1"),
        (
            vec!["--periods", "1", "--overlap-budget", "0"],
            "--overlap-budget 0",
        ),
    ] {
        let mut e = extra.clone();
        if !extra.contains(&"--solvers") && !extra.contains(&"--tols") {
            e.extend_from_slice(&grid);
        }
        let msg = with(&e);
        assert!(
            msg.contains(expect) && msg.trim().lines().count() == 1,
            "{extra:?}: {msg}"
        );
    }
    let msg = kneader_err(&["compare", "--problems", &p, "--periods", "1", "--out", &bad]);
    assert!(
        msg.contains("--periods applies to --kneading only"),
        "{msg}"
    );
    let msg = kneader_err(&[
        "compare",
        "--kneading",
        &p,
        "--periods",
        "1",
        "--solvers",
        "newton",
        "--tols",
        "1e-4",
        "--out",
        &s(&out),
    ]);
    assert!(
        msg.contains("other settings") && msg.trim().lines().count() == 1,
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&tmp);
}
