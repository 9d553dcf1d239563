//! `--guard-fallback VARIANT:TOL` of `kneader experiment` and `kneader knead`: refused with one
//! line when malformed or without the guard; recorded in `experiment.toml` only when given
//! (older files stay as they were), forwarded to Slurm jobs, and reported in `summary.md`.
//! The guard's use of the fallback is tested in `knead::guard`'s unit tests.

mod common;
use common::{kneader_err, kneader_ok, scratch};

/// `kneader experiment --preset tiny` with the guard on (one level) and `fallback`, then `rest`.
fn tiny_with(fallback: &str, rest: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = ["experiment", "--preset", "tiny", "--guard-levels", "1"]
        .map(String::from)
        .to_vec();
    v.extend(["--guard-fallback".into(), fallback.into()]);
    v.extend(rest.iter().map(|a| a.to_string()));
    v
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn bad_fallbacks_are_refused_with_one_line() {
    let d = scratch("guard-fallback-bad");
    let out = d.join("out");
    for (fallback, expect) in [
        ("newton", "expected VARIANT:TOL"),
        ("newton:-1", "positive number"),
        ("newton:x", "positive number"),
        ("bogus:1e-6", "--guard-fallback bogus:1e-6"),
    ] {
        let err = kneader_err(&strs(&tiny_with(
            fallback,
            &["--out", out.to_str().unwrap()],
        )));
        assert!(err.contains(expect), "{fallback}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    // The tiny preset has no guard: a fallback alone is refused.
    let err = kneader_err(&[
        "experiment",
        "--preset",
        "tiny",
        "--guard-fallback",
        "newton:1e-6",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("--guard-levels must be at least 1"), "{err}");
    assert!(!out.exists(), "nothing written for refused input");
}

#[test]
fn the_fallback_is_recorded_reported_and_forwarded() {
    let d = scratch("guard-fallback-run");
    let (plain, with) = (d.join("plain"), d.join("with"));
    kneader_ok(&[
        "experiment",
        "--preset",
        "tiny",
        "--threads",
        "1",
        "--quiet",
        "--out",
        plain.to_str().unwrap(),
    ]);
    let toml = std::fs::read_to_string(plain.join("experiment.toml")).unwrap();
    assert!(!toml.contains("guard_fallback"), "{toml}");
    kneader_ok(&strs(&tiny_with(
        "newton:1e-6",
        &["--threads", "1", "--quiet", "--out", with.to_str().unwrap()],
    )));
    let toml = std::fs::read_to_string(with.join("experiment.toml")).unwrap();
    assert!(toml.contains("guard_fallback = \"newton:1e-6\""), "{toml}");
    let summary = std::fs::read_to_string(with.join("summary.md")).unwrap();
    assert!(
        summary.contains("- overlap guard fallback newton:1e-6: its solution kept on "),
        "{summary}"
    );
    // Resuming with another fallback names the field.
    let err = kneader_err(&strs(&tiny_with(
        "clarabel:1e-8",
        &["--out", with.to_str().unwrap()],
    )));
    assert!(err.contains("guard_fallback"), "{err}");
    // A Slurm job set passes it on to every task.
    let jobs = d.join("jobs");
    let slurm_out = d.join("slurm_out");
    kneader_ok(&strs(&tiny_with(
        "newton:1e-6",
        &[
            "--slurm",
            jobs.to_str().unwrap(),
            "--out",
            slurm_out.to_str().unwrap(),
        ],
    )));
    let job = std::fs::read_to_string(jobs.join("job.sh")).unwrap();
    assert!(job.contains("--guard-fallback newton:1e-6"), "{job}");
}
