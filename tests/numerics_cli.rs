//! `kneader numerics` end to end on the tiny preset: references that knead the base's
//! compacted states with a tighter tolerance and a finer step (`--knead-tol`, `--knead-dt`)
//! pair with the base run by run; the measured errors enter the base's verdicts; a base that
//! kneads at a finer step than it compacts with is measured against a finer one still; a
//! reference that changes anything else, or nothing, is a one-line error.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kneader"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kneader-numerics-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_ok(args: &[&str]) -> String {
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "kneader {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn run_err(args: &[&str]) -> String {
    let out = bin().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "kneader {args:?} should fail");
    let e = String::from_utf8_lossy(&out.stderr).trim().to_string();
    assert_eq!(e.lines().count(), 1, "not one line: {e}");
    assert!(e.starts_with("kneader: error: "), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    e
}

/// The tiny preset with 3 runs per preparation (the fewest the errors need). Its coarse steps
/// overlap discs by up to about 2 r, so the overlap budget that makes a run valid is raised to
/// 5 r: this tests the machinery, not the physics.
fn tiny(out: &Path, extra: &[&str]) {
    let mut v = vec![
        "experiment",
        "--preset",
        "tiny",
        "--repetitions",
        "3",
        "--overlap-budget",
        "5",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    v.extend_from_slice(extra);
    run_ok(&v);
}

#[test]
fn references_pair_with_the_base_and_their_errors_enter_its_verdicts() {
    let (base, tol, dt, seed) = (tmp("base"), tmp("tol"), tmp("dt"), tmp("seed"));
    tiny(&base, &[]);
    tiny(&tol, &["--knead-tol", "1e-4"]);
    tiny(&dt, &["--knead-dt", "1e-3"]);
    let before = std::fs::read_to_string(base.join("summary.md")).unwrap();
    assert!(before.contains("Numerical error: not measured"), "{before}");
    // The references compacted exactly as the base did: same compaction samples.
    for d in [&tol, &dt] {
        for id in ["ballistic-nu0.42-r000", "dla-nu0.42-r002"] {
            let c =
                |x: &Path| std::fs::read(x.join("runs").join(id).join("compaction.csv")).unwrap();
            assert_eq!(c(&base), c(d), "{id} in {}", d.display());
        }
    }
    let out = run_ok(&[
        "numerics",
        base.to_str().unwrap(),
        "--reference",
        tol.to_str().unwrap(),
        "--reference",
        dt.to_str().unwrap(),
    ]);
    assert!(out.contains("3 pairs per preparation"), "{out}");
    let f = std::fs::read_to_string(base.join("numerics.toml")).unwrap();
    let md = std::fs::read_to_string(base.join("numerics.md")).unwrap();
    assert!(
        md.contains("kneaded with nsgs-f3 at tol 1e-4, dt 2e-3"),
        "{md}"
    );
    assert!(
        md.contains("kneaded with nsgs-f3 at tol 1e-3, dt 1e-3"),
        "{md}"
    );
    assert!(base.join("figures/numerics_nu0.42.png").is_file());
    let file: kneader::experiment::analysis::NumericsFile = toml::from_str(&f).unwrap();
    assert_eq!(file.reference.len(), 2);
    let (t, r0, r1) = (
        file.total.at(0.42).unwrap(),
        file.reference[0].at(0.42).unwrap(),
        file.reference[1].at(0.42).unwrap(),
    );
    // Chaotic runs under other numerics differ: each error is measured and positive, and the
    // verdicts use their sum.
    for (x, y, s) in [(r0.a, r1.a, t.a), (r0.c, r1.c, t.c)] {
        let (x, y, s) = (x.unwrap(), y.unwrap(), s.unwrap());
        assert!(x > 0.0 && y > 0.0, "{f}");
        assert!((s - (x + y)).abs() <= 1e-12 * s, "{f}");
    }
    // The base's summary was rewritten with them.
    let after = std::fs::read_to_string(base.join("summary.md")).unwrap();
    assert!(
        after
            .contains("Numerical error: measured by `kneader numerics` (3 pairs per preparation; "),
        "{after}"
    );
    let pct = format!("{:.1} % of the amplitude", 100.0 * t.c.unwrap());
    assert!(after.contains(&pct), "{pct} not in {after}");
    // A reference with another seed kneads other compacted states; one with the base's
    // settings measures nothing.
    tiny(&seed, &["--seed", "2", "--knead-tol", "1e-4"]);
    let e = run_err(&[
        "numerics",
        base.to_str().unwrap(),
        "--reference",
        seed.to_str().unwrap(),
    ]);
    assert!(
        e.contains("more than the kneading's numerics (seed: 1 vs 2)"),
        "{e}"
    );
    let e = run_err(&[
        "numerics",
        base.to_str().unwrap(),
        "--reference",
        base.to_str().unwrap(),
    ]);
    assert!(e.contains("it would measure nothing"), "{e}");
    let e = run_err(&[
        "experiment",
        "--preset",
        "tiny",
        "--knead-dt",
        "3e-3",
        "--out",
        seed.to_str().unwrap(),
    ]);
    assert!(
        e.contains("--knead-dt 3e-3: must be positive, at most dt"),
        "{e}"
    );
    // A base that kneads at a finer step than it compacts with (a production `--knead-dt`)
    // is measured against a reference that refines that step again.
    let (dt2, out2) = (tmp("dt2"), tmp("dt-numerics"));
    tiny(&dt2, &["--knead-dt", "5e-4"]);
    let out = run_ok(&[
        "numerics",
        dt.to_str().unwrap(),
        "--reference",
        dt2.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(out.contains("3 pairs per preparation"), "{out}");
    let md = std::fs::read_to_string(out2.join("numerics.md")).unwrap();
    assert!(
        md.contains("kneaded with nsgs-f3 at tol 1e-3, dt 5e-4"),
        "{md}"
    );
    let e = run_err(&[
        "numerics",
        dt.to_str().unwrap(),
        "--reference",
        dt.to_str().unwrap(),
    ]);
    assert!(e.contains("it would measure nothing"), "{e}");
    for d in [base, tol, dt, seed, dt2, out2] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// A reference may knead fewer periods than the base: the base is cut where the reference ends.
/// A reference whose kneading is the base's own (the base's tolerance given as --knead-tol)
/// over its first 3 of 4 periods then measures exactly zero error, which holds only if the
/// cut base and the reference lie on the same block grid. `--partial` pairs the runs finished
/// so far; without it an unfinished reference is an error.
#[test]
fn a_shorter_reference_pairs_with_the_base_cut_to_its_periods() {
    let (base, same, dt, part, long) = (
        tmp("sbase"),
        tmp("ssame"),
        tmp("sdt"),
        tmp("spart"),
        tmp("slong"),
    );
    tiny(&base, &["--periods", "4"]);
    tiny(&same, &["--periods", "3", "--knead-tol", "1e-3"]);
    tiny(&dt, &["--periods", "3", "--knead-dt", "1e-3"]);
    let b = base.to_str().unwrap();
    let out = tmp("sout");
    let o = out.to_str().unwrap();
    run_ok(&[
        "numerics",
        b,
        "--reference",
        same.to_str().unwrap(),
        "--out",
        o,
    ]);
    let f: kneader::experiment::analysis::NumericsFile =
        toml::from_str(&std::fs::read_to_string(out.join("numerics.toml")).unwrap()).unwrap();
    let e = f.total.at(0.42).unwrap();
    assert_eq!((e.a, e.b, e.c), (Some(0.0), Some(0.0), Some(0.0)), "{f:?}");
    let md = std::fs::read_to_string(out.join("numerics.md")).unwrap();
    assert!(
        md.contains("at tol 1e-3, dt 2e-3, over its first 3 of the base's 4 periods"),
        "{md}"
    );
    // The period averages are compared over the reference's 3 periods only, and each of their
    // changes is zero (a clamped bound alone would not show that).
    assert!(md.contains("| 0.42 | ballistic | 3 | 3 |"), "{md}");
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| 0.42 |")).collect();
    assert_eq!(rows.len(), 6, "{md}");
    for r in rows {
        assert_eq!(r.matches("+0.0000 +- 0.0000").count(), 2, "{r}");
    }
    assert!(!md.contains("| 0.42 | ballistic | 4 | 3 |"), "{md}");
    // A finer step over 3 periods measures a positive error.
    run_ok(&[
        "numerics",
        b,
        "--reference",
        dt.to_str().unwrap(),
        "--out",
        o,
    ]);
    let f: kneader::experiment::analysis::NumericsFile =
        toml::from_str(&std::fs::read_to_string(out.join("numerics.toml")).unwrap()).unwrap();
    let e = f.total.at(0.42).unwrap();
    assert!(e.a.unwrap() > 0.0 && e.c.unwrap() > 0.0, "{f:?}");
    // Two runs per preparation of a reference: an error without --partial; with it, paired
    // and too few for the errors, which are then not measured. Before the reference has a
    // DLA run, its ballistic pairs are used and the DLA has none.
    let p = part.to_str().unwrap();
    let partial = ["--periods", "3", "--knead-dt", "1e-3", "--runs"];
    tiny(&part, &[&partial[..], &["0..2"]].concat());
    let text = run_ok(&["numerics", b, "--reference", p, "--out", o, "--partial"]);
    assert!(text.contains("0 pairs per preparation"), "{text}");
    let md = std::fs::read_to_string(out.join("numerics.md")).unwrap();
    assert!(md.contains("| 0.42 | ballistic | 3 | 2 |"), "{md}");
    assert!(md.contains("| 0.42 | dla | - | 0 |"), "{md}");
    tiny(&part, &[&partial[..], &["3..5"]].concat());
    let e = run_err(&["numerics", b, "--reference", p, "--out", o]);
    assert!(e.contains("runs"), "{e}");
    let text = run_ok(&["numerics", b, "--reference", p, "--out", o, "--partial"]);
    assert!(text.contains("2 pairs per preparation"), "{text}");
    let f: kneader::experiment::analysis::NumericsFile =
        toml::from_str(&std::fs::read_to_string(out.join("numerics.toml")).unwrap()).unwrap();
    assert_eq!(f.total.at(0.42).unwrap().a, None, "{f:?}");
    // Longer than the base, or too short for a pattern: one-line errors.
    tiny(&long, &["--periods", "5", "--knead-dt", "1e-3"]);
    let e = run_err(&["numerics", b, "--reference", long.to_str().unwrap()]);
    assert!(e.contains("kneads 5 periods and the base 4"), "{e}");
    let short = tmp("sshort");
    tiny(&short, &["--periods", "2", "--knead-dt", "1e-3"]);
    let e = run_err(&["numerics", b, "--reference", short.to_str().unwrap()]);
    assert!(e.contains("needs at least 3 periods"), "{e}");
    for d in [base, same, dt, part, long, short, out] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// A partial reference of an experiment at both ν, with pairs at ν = 0.63 only (the order in
/// which the paper preset's reference accumulates): the errors at 0.63 are measured, those at
/// 0.42 and the (d) errors, which need both ν, are not.
#[test]
fn a_partial_reference_at_one_nu_measures_that_nu_only() {
    let (base, part, out) = (tmp("nbase"), tmp("npart"), tmp("nout"));
    let both = ["--nu", "0.42,0.63", "--periods", "3"];
    tiny(&base, &both);
    // Runs 6..12: ν = 0.63, both preparations (3 runs each).
    tiny(
        &part,
        &[&both[..], &["--knead-dt", "1e-3", "--runs", "6..12"]].concat(),
    );
    let text = run_ok(&[
        "numerics",
        base.to_str().unwrap(),
        "--reference",
        part.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--partial",
    ]);
    let f: kneader::experiment::analysis::NumericsFile =
        toml::from_str(&std::fs::read_to_string(out.join("numerics.toml")).unwrap()).unwrap();
    assert!(
        text.contains("(pairs per preparation: 0 at nu = 0.42, 3 at nu = 0.63)"),
        "{text}"
    );
    let (lo, hi) = (f.total.at(0.42).unwrap(), f.total.at(0.63).unwrap());
    assert_eq!((lo.a, lo.b, lo.c), (None, None, None), "{text}\n{f:?}");
    assert!(hi.a.is_some() && hi.b.is_some() && hi.c.is_some(), "{f:?}");
    assert_eq!(
        (f.total.d_amplitude, f.total.d_shape),
        (None, None),
        "{f:?}"
    );
    let md = std::fs::read_to_string(out.join("numerics.md")).unwrap();
    assert!(
        md.contains("| 0.42 | dla | - | 0 | no reference run yet |"),
        "{md}"
    );
    assert!(md.contains("| 0.63 | dla | 3 | 3 |"), "{md}");
    for d in [base, part, out] {
        let _ = std::fs::remove_dir_all(d);
    }
}
