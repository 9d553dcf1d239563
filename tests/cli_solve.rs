//! `kneader solve` end to end: good files (Siconos and native) give one header and one data
//! line with the residuals and the solution file; bad files give one error line and exit 1.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ccp_solvers::io::{Meta, Storage, write_native_file, write_siconos_file};
use ccp_solvers::testing::{RandomCcpOptions, random_ccp};

const HEADER: &str = "solver,tol,status,iterations,residual_exact,residual_relaxed,siconos_error,time_s,\
inner_iterations,contacts,rows,max_penetration_velocity,warm_start,detail";

fn kneader(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kneader"))
        .args(args)
        .output()
        .expect("run kneader")
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("solvers/tests/data/siconos")
        .join(name)
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("cli-solve-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run a solve that must succeed; returns the data line as column → value.
fn solve_ok(args: &[&str]) -> Vec<(String, String)> {
    let out = kneader(args);
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2, "one header and one data line: {stdout}");
    assert_eq!(lines[0], HEADER);
    let vals: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(vals.len(), HEADER.split(',').count(), "{}", lines[1]);
    HEADER
        .split(',')
        .zip(vals)
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn col(row: &[(String, String)], key: &str) -> String {
    row.iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.clone())
        .unwrap_or_else(|| panic!("no column {key}"))
}

fn num(row: &[(String, String)], key: &str) -> f64 {
    col(row, key)
        .parse()
        .unwrap_or_else(|_| panic!("{key} not a number"))
}

/// The solution CSV as (contact, row, r, u).
fn solution(path: &Path) -> Vec<(usize, usize, f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("contact,row,r,u"));
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[0].parse().unwrap(),
                v[1].parse().unwrap(),
                v[2].parse().unwrap(),
                v[3].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn siconos_stack_is_solved_by_every_solver_to_the_analytic_answer() {
    let dir = scratch("stack");
    let file = data("stack10_sbm.dat");
    let (m, g, h) = (std::f64::consts::PI * 0.25, 9.81, 0.01);
    for solver in ["nsgs", "clarabel", "clarabel-relaxed"] {
        let sol = dir.join(format!("{solver}.csv"));
        let row = solve_ok(&[
            "solve",
            "--problem",
            file.to_str().unwrap(),
            "--solver",
            solver,
            "--tol",
            "1e-10",
            "--solution",
            sol.to_str().unwrap(),
        ]);
        assert_eq!(col(&row, "solver"), solver);
        assert_eq!(col(&row, "status"), "converged");
        assert_eq!(
            (col(&row, "contacts"), col(&row, "rows")),
            ("10".into(), "20".into())
        );
        assert!(num(&row, "siconos_error") < 1e-9, "{row:?}");
        assert!(num(&row, "residual_exact") < 1e-9, "{row:?}");
        let s = solution(&sol);
        assert_eq!(s.len(), 20, "two rows per contact");
        for (a, k, r, _u) in s {
            let want = if k == 0 {
                (10 - a) as f64 * m * g * h
            } else {
                0.0
            };
            assert!(
                (r - want).abs() < 1e-7 * m * g * h,
                "{solver}: contact {a} row {k}: {r} vs {want}"
            );
        }
    }
}

#[test]
fn native_and_exported_siconos_files_give_the_same_answer() {
    let dir = scratch("native");
    let p = random_ccp(
        3,
        RandomCcpOptions {
            mixed_rows: true,
            cohesion: 0.02,
            ..RandomCcpOptions::packing(5, 4)
        },
    );
    let native = dir.join("step.ccp");
    let sic = dir.join("step.dat");
    write_native_file(
        &native,
        &p,
        &Meta {
            step: Some(7),
            ..Meta::default()
        },
    )
    .unwrap();
    write_siconos_file(&sic, &p, Storage::SparseBlock).unwrap();
    let mut errors = Vec::new();
    let mut sols = Vec::new();
    for (file, format) in [(&native, "native"), (&sic, "siconos")] {
        let sol = dir.join(format!("{format}.csv"));
        let row = solve_ok(&[
            "solve",
            "--problem",
            file.to_str().unwrap(),
            "--format",
            format,
            "--solver",
            "nsgs",
            "--tol",
            "1e-11",
            "--max-iter",
            "100000",
            "--solution",
            sol.to_str().unwrap(),
        ]);
        assert_eq!(col(&row, "status"), "converged", "{row:?}");
        assert_eq!(col(&row, "contacts"), p.len().to_string());
        if format == "native" {
            assert_eq!(col(&row, "rows"), p.row_count().to_string());
        }
        assert!(num(&row, "residual_exact") < 1e-9, "{row:?}");
        errors.push(num(&row, "siconos_error"));
        // Present rows only for native files; every Siconos row for the padded file.
        let s = solution(&sol);
        let expect = if format == "native" {
            p.row_count()
        } else {
            p.len()
                * if p.laws.iter().any(|l| l.rows.has_r()) {
                    3
                } else {
                    2
                }
        };
        assert_eq!(s.len(), expect);
        sols.push(s);
    }
    // The same NSGS iteration on the two operator forms (matrix-free vs assembled W) reaches the
    // same impulses and velocities; the Siconos file's padding rows stay zero.
    let scale = sols[0]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.2.abs()).max(x.3.abs()));
    let padded: std::collections::BTreeMap<(usize, usize), (f64, f64)> =
        sols[1].iter().map(|x| ((x.0, x.1), (x.2, x.3))).collect();
    for &(a, k, r, u) in &sols[0] {
        let (rs, us) = padded[&(a, k)];
        assert!(
            (r - rs).abs() <= 1e-6 * scale && (u - us).abs() <= 1e-6 * scale,
            "contact {a} row {k}: ({r}, {u}) vs ({rs}, {us})"
        );
    }
    for (&(a, k), &(rs, us)) in &padded {
        if !p.laws[a].rows.has(k) {
            assert!(rs == 0.0 && us == 0.0, "padding row {a}/{k}: {rs} {us}");
        }
    }
    // Clarabel (exact law; primal form on the Jacobian problem) agrees on the residual.
    let row = solve_ok(&[
        "solve",
        "--problem",
        native.to_str().unwrap(),
        "--solver",
        "clarabel",
        "--tol",
        "1e-9",
    ]);
    assert_eq!(col(&row, "status"), "converged", "{row:?}");
    assert!(num(&row, "residual_exact") < 1e-8, "{row:?}");
    assert!(errors.iter().all(|&e| e < 1e-9), "{errors:?}");
}

/// Run a solve that must fail: exit code 1 and one error line naming `needles`.
fn solve_err(args: &[&str], needles: &[&str]) {
    let out = kneader(args);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "no CSV on failure");
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "'{stderr}' lacks '{n}'");
    }
}

#[test]
fn bad_files_and_settings_give_one_line_errors() {
    let dir = scratch("bad");
    let good = std::fs::read_to_string(data("tiny_fc2d_dense.dat")).unwrap();
    let nan = dir.join("nan.dat");
    std::fs::write(&nan, good.replacen("-0.4", "nan", 1)).unwrap();
    solve_err(
        &["solve", "--problem", nan.to_str().unwrap()],
        &["nan.dat", "line 11", "q[2]", "not a finite number"],
    );
    let neg = dir.join("neg.dat");
    std::fs::write(&neg, good.replacen("0.3 0.5", "0.3 -0.5", 1)).unwrap();
    solve_err(
        &["solve", "--problem", neg.to_str().unwrap()],
        &["neg.dat", "mu[1] = -0.5 is negative"],
    );
    let trunc = dir.join("trunc.dat");
    std::fs::write(&trunc, &good[..good.len() / 2]).unwrap();
    solve_err(
        &["solve", "--problem", trunc.to_str().unwrap()],
        &["trunc.dat", "unexpected end of file"],
    );
    let junk = dir.join("junk.txt");
    std::fs::write(&junk, "hello world\n").unwrap();
    solve_err(
        &["solve", "--problem", junk.to_str().unwrap()],
        &["unknown problem file format", "hello"],
    );
    solve_err(
        &[
            "solve",
            "--problem",
            dir.join("missing.dat").to_str().unwrap(),
        ],
        &["missing.dat"],
    );
    let f = data("tiny_fc2d_dense.dat");
    let f = f.to_str().unwrap();
    solve_err(
        &["solve", "--problem", f, "--format", "native"],
        &["expected 'kneader-ccp 1'"],
    );
    solve_err(&["solve", "--problem", f, "--tol", "-1"], &["tol = -1"]);
    solve_err(
        &[
            "solve",
            "--problem",
            f,
            "--solver",
            "clarabel",
            "--form",
            "primal",
        ],
        &["primal form needs a Jacobian"],
    );
    // Unknown solver names are refused by the argument parser (clap: exit code 2).
    let out = kneader(&["solve", "--problem", f, "--solver", "gauss"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown solver 'gauss'"));
}
