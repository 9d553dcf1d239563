//! The Python package `kneader` (solvers/python) against the CLI (issue 40).
//!
//! `python_package_matches_the_cli` builds the package into a fresh virtual environment
//! (`python3 -m venv`, then `pip install solvers/python`: maturin, numpy and scipy from PyPI,
//! the extension compiled with the release profile into the cached `target/python-package`
//! so reruns reuse its dependencies), runs `kneader solve --solution` on a recorded kneading
//! step and two Siconos files with one solver of each family, and hands the outputs to
//! `solvers/python/tests/check_package.py`, which solves the same problems from Python and
//! checks statuses and iteration counts equal, residuals equal to round-off, impulses and
//! velocities bit-identical, bad input raising the right exception with the CLI's one-line
//! message, and more (its docstring). It skips, saying why, only when no venv can be made or
//! PyPI cannot be reached; a build or check failure fails.
//!
//! `python_lock_matches_the_workspace` checks the package's own lock file: every dependency
//! it shares with the workspace is locked to a version the workspace uses (one faer, one
//! clarabel).

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use common::{kneader, scratch};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `name -> {versions}` of a Cargo.lock.
fn lock_versions(path: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut name = None;
    for line in text.lines() {
        if let Some(n) = line.strip_prefix("name = ") {
            name = Some(n.trim_matches('"').to_string());
        } else if let (Some(v), Some(n)) = (line.strip_prefix("version = "), name.take()) {
            out.entry(n)
                .or_default()
                .insert(v.trim_matches('"').to_string());
        }
    }
    out
}

#[test]
fn python_lock_matches_the_workspace() {
    let ws = lock_versions(&root().join("Cargo.lock"));
    let py = lock_versions(&root().join("solvers/python/Cargo.lock"));
    let mut shared = 0;
    for (name, versions) in &py {
        if let Some(w) = ws.get(name) {
            shared += 1;
            // A subset: the package needs fewer crates (bitflags 1 comes in only through
            // the plots), but none in a version the workspace does not use.
            assert!(
                versions.is_subset(w),
                "{name}: solvers/python/Cargo.lock has {versions:?}, Cargo.lock {w:?} \
                 (copy Cargo.lock into solvers/python and rebuild, README there)"
            );
        }
    }
    for must in ["faer", "clarabel", "nalgebra", "ccp-solvers"] {
        assert!(
            py.contains_key(must) && ws.contains_key(must),
            "{must} in both locks"
        );
    }
    assert!(shared > 50, "only {shared} shared packages");
    assert!(py.contains_key("pyo3") && !ws.contains_key("pyo3"));
}

/// Run a command; `(success, stdout, stderr)`.
fn run(cmd: &mut Command) -> (bool, String, String) {
    let o = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The interpreter: Debian's (the one `.ci/run` installs python3-venv for) if present.
fn python() -> Option<PathBuf> {
    ["/usr/bin/python3", "python3"]
        .iter()
        .map(PathBuf::from)
        .find(|p| {
            Command::new(p)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

/// `$PATH` with `dir` first.
fn path_with(dir: &Path) -> std::ffi::OsString {
    let old = std::env::var_os("PATH").unwrap_or_default();
    std::env::join_paths(std::iter::once(dir.to_path_buf()).chain(std::env::split_paths(&old)))
        .expect("PATH entries")
}

/// The CLI's one-line error of `kneader ARGS` (after `kneader: error: `, or clap's first line).
fn cli_error(args: &[&str]) -> String {
    let o = kneader(args);
    assert!(!o.status.success(), "kneader {args:?} should fail");
    let err = String::from_utf8_lossy(&o.stderr);
    let line = err.lines().next().unwrap_or("").to_string();
    line.strip_prefix("kneader: error: ")
        .unwrap_or(&line)
        .to_string()
}

#[test]
fn python_package_matches_the_cli() {
    let t0 = Instant::now();
    let Some(py) = python() else {
        eprintln!("SKIPPED: no python3 interpreter on this machine");
        return;
    };
    let dir = scratch("python_package");
    let venv = dir.join("venv");
    let (ok, _, err) = run(Command::new(&py).args(["-m", "venv"]).arg(&venv));
    if !ok {
        eprintln!(
            "SKIPPED: `{} -m venv` cannot make a virtual environment (install python3-venv; .ci/run does): {}",
            py.display(),
            err.lines().last().unwrap_or("")
        );
        return;
    }
    let pip = |args: &[&str]| {
        let mut c = Command::new(venv.join("bin/python"));
        c.args(["-m", "pip", "--disable-pip-version-check", "--no-input"])
            .args(args)
            // As an activated venv: pip runs the venv's `maturin` by name.
            .env("PATH", path_with(&venv.join("bin")))
            // The extension's build reuses the compiled dependencies of earlier runs.
            .env(
                "CARGO_TARGET_DIR",
                Path::new(env!("CARGO_TARGET_TMPDIR"))
                    .parent()
                    .unwrap()
                    .join("python-package"),
            );
        run(&mut c)
    };
    // The package's build and run requirements first: if PyPI cannot be reached the test
    // cannot be run at all (a skip); after that every failure is the package's.
    let (ok, _, err) = pip(&["install", "--quiet", "maturin>=1.9,<2", "numpy", "scipy"]);
    if !ok {
        eprintln!(
            "SKIPPED: pip cannot install maturin, numpy, scipy (PyPI unreachable?): {}",
            err.lines().last().unwrap_or("")
        );
        return;
    }
    let t_deps = t0.elapsed().as_secs_f64();
    let pkg = root().join("solvers/python");
    let (ok, out, err) = pip(&[
        "install",
        "--quiet",
        "--no-build-isolation",
        pkg.to_str().unwrap(),
    ]);
    assert!(ok, "pip install solvers/python failed:\n{out}\n{err}");
    let t_build = t0.elapsed().as_secs_f64() - t_deps;

    // The CLI's answers.
    let data = root().join("solvers/tests/data");
    let step = data.join("kneading/step_00000340.ccp");
    let problems = [
        step.clone(),
        data.join("siconos/rstack10_sbm.dat"),
        data.join("siconos/stack10_sbm.dat"),
    ];
    let mut cases = String::new();
    let mut k = 0;
    for p in &problems {
        for solver in ["nsgs", "clarabel", "clarabel-relaxed", "newton"] {
            let tol = "1e-8";
            let sol = dir.join(format!("solution{k}.csv"));
            k += 1;
            let o = kneader(&[
                "solve",
                "--problem",
                p.to_str().unwrap(),
                "--solver",
                solver,
                "--tol",
                tol,
                // Python's solve starts from zero unless given r0; the CLI's `nsgs` starts
                // from the recorded warm start unless told otherwise.
                "--warm-start",
                "zero",
                "--solution",
                sol.to_str().unwrap(),
            ]);
            // A solve that does not converge prints its line and exits with its status's
            // code (3-6, src/cli/exit.rs); the status is compared below.
            assert!(
                matches!(o.status.code(), Some(0 | 3 | 4 | 5 | 6)),
                "{}",
                String::from_utf8_lossy(&o.stderr)
            );
            let stdout = String::from_utf8_lossy(&o.stdout);
            let line = stdout.lines().nth(1).expect("a data line");
            cases += &format!(
                "solve\t{}\t{solver}\t{tol}\t{line}\t{}\n",
                p.display(),
                sol.display()
            );
        }
    }
    // Bad input: the CLI's messages, which Python must raise.
    let negative = dir.join("negative_mu.ccp");
    let text = std::fs::read_to_string(&step).unwrap();
    let bad = text.replacen("law 2 NTR 3e-1", "law 2 NTR -3e-1", 1);
    assert_ne!(bad, text);
    std::fs::write(&negative, bad).unwrap();
    let garbage = dir.join("garbage.ccp");
    std::fs::write(&garbage, "kneader-ccp 1\ncontacts two\n").unwrap();
    let missing = dir.join("missing.ccp");
    for (path, exc) in [
        (&negative, "ValueError"),
        (&garbage, "ValueError"),
        (&missing, "OSError"),
    ] {
        let msg = cli_error(&["solve", "--problem", path.to_str().unwrap()]);
        cases += &format!("file\t{}\t{exc}\t{msg}\n", path.display());
    }
    for name in ["gauss", "nsgs-dual", "clarabel-cold"] {
        let msg = cli_error(&[
            "solve",
            "--problem",
            step.to_str().unwrap(),
            "--solver",
            name,
        ]);
        cases += &format!("solver\t{name}\t{msg}\n");
    }
    let msg = cli_error(&["solve", "--problem", step.to_str().unwrap(), "--tol", "-1"]);
    cases += &format!("tol\t-1\t{msg}\n");
    let cases_file = dir.join("cases.tsv");
    std::fs::write(&cases_file, cases).unwrap();

    let t1 = Instant::now();
    let (ok, out, err) = run(Command::new(venv.join("bin/python"))
        .arg(pkg.join("tests/check_package.py"))
        .arg(&cases_file));
    println!("{out}");
    let fails: Vec<&str> = out.lines().filter(|l| l.starts_with("FAIL")).collect();
    assert!(
        ok && fails.is_empty(),
        "check_package.py: {fails:#?}\n{err}"
    );
    let summary = out.lines().last().unwrap_or("");
    let n_ok: usize = summary
        .strip_prefix("checks: ")
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no summary line: {summary}\n{err}"));
    // 12 solves x 12 checks, 7 error cases x 2, and the Python-only checks.
    assert!(n_ok >= 12 * 12 + 7 * 2 + 30, "only {n_ok} checks ran");
    eprintln!(
        "python_package: dependencies {t_deps:.0} s, build {t_build:.0} s, checks {:.0} s, total {:.0} s",
        t1.elapsed().as_secs_f64(),
        t0.elapsed().as_secs_f64()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
