//! Kill and resume (issue 18): `kneader experiment`, `kneader hardcases` and `kneader record`
//! are started as child processes and killed with SIGKILL at several moments (during
//! preparation, during a run, while a run directory or the analysis is being written, while
//! the output directory is being filled); after each kill the output must contain nothing
//! that looks finished but is not, and rerunning the same command must give results
//! byte-identical to an uninterrupted run (for `hardcases`, every column but the wall time).
//!
//! Moments are found by polling the output (every millisecond) for the state to kill in, so
//! they do not depend on the machine's speed; a child that finishes before the moment is
//! reached counts as "not killed" and is reported (the test then still checks the result).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kneader"));
    c.stdout(Stdio::null()).stderr(Stdio::null());
    c
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("kill-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_ok(args: &[&str]) {
    let st = bin().args(args).status().expect("spawn kneader");
    assert!(st.success(), "kneader {args:?} failed: {st}");
}

/// Start `kneader args`, SIGKILL it as soon as `moment()` holds. Returns whether it was killed
/// (false: it finished first, successfully).
fn kill_when(args: &[&str], moment: impl Fn() -> bool) -> bool {
    let mut child = bin().args(args).spawn().expect("spawn kneader");
    let t0 = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            assert!(
                st.success(),
                "kneader {args:?} failed before the kill: {st}"
            );
            return false;
        }
        if moment() {
            child.kill().unwrap(); // SIGKILL on Unix
            child.wait().unwrap();
            return true;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "kneader {args:?} hangs"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Every file under `dir` (relative path → bytes), hidden entries (partial directories)
/// excluded, filtered by `keep`.
fn tree(dir: &Path, keep: &dyn Fn(&str) -> bool) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(d) else { return };
        for e in rd {
            let p = e.unwrap().path();
            if p.file_name().unwrap().to_string_lossy().starts_with('.') {
                continue;
            }
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.push(p.strip_prefix(base).unwrap().to_path_buf());
            }
        }
    }
    let mut files = Vec::new();
    walk(dir, dir, &mut files);
    files
        .into_iter()
        .map(|p| p.to_string_lossy().into_owned())
        .filter(|p| keep(p))
        .map(|p| {
            let b = std::fs::read(dir.join(&p)).unwrap();
            (p, b)
        })
        .collect()
}

/// Panics with the names of the files that differ (missing, extra, or different bytes) instead
/// of printing the whole trees.
fn assert_same_tree(got: &BTreeMap<String, Vec<u8>>, want: &BTreeMap<String, Vec<u8>>, what: &str) {
    let mut diffs = Vec::new();
    for (k, v) in want {
        match got.get(k) {
            None => diffs.push(format!("{k}: missing")),
            Some(g) if g != v => diffs.push(format!("{k}: {} bytes, want {}", g.len(), v.len())),
            _ => {}
        }
    }
    diffs.extend(
        got.keys()
            .filter(|k| !want.contains_key(*k))
            .map(|k| format!("{k}: extra")),
    );
    assert!(diffs.is_empty(), "{what}: {}", diffs.join("; "));
}

fn hidden_entries(dir: &Path) -> usize {
    std::fs::read_dir(dir).map_or(0, |rd| {
        rd.filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.file_name().to_string_lossy().starts_with('.'))
        })
        .count()
    })
}

// ------------------------------------------------------------------------------------------
// kneader experiment
// ------------------------------------------------------------------------------------------

/// The deterministic results of an experiment: summary, curves, and every run's series.
fn experiment_results(p: &str) -> bool {
    p == "summary.md"
        || p.starts_with("curves/")
        || (p.starts_with("runs/") && (p.ends_with("series.csv") || p.ends_with("compaction.csv")))
}

/// After a kill: a run directory that exists is complete (its series equal the reference's),
/// and a summary that exists is the reference's.
fn check_experiment_after_kill(out: &Path, reference: &BTreeMap<String, Vec<u8>>) {
    if let Ok(rd) = std::fs::read_dir(out.join("runs")) {
        for e in rd {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                continue; // a partial directory: never taken for a run (run_done)
            }
            for f in ["run.toml", "series.csv", "compaction.csv"] {
                assert!(
                    e.path().join(f).is_file(),
                    "runs/{name} exists without {f} after a kill"
                );
            }
            for f in ["series.csv", "compaction.csv"] {
                let key = format!("runs/{name}/{f}");
                assert_eq!(
                    std::fs::read(e.path().join(f)).unwrap(),
                    reference[&key],
                    "{key} differs from the uninterrupted run after a kill"
                );
            }
        }
    }
    if out.join("summary.md").exists() {
        assert_eq!(
            std::fs::read(out.join("summary.md")).unwrap(),
            reference["summary.md"]
        );
    }
}

#[test]
fn experiment_killed_at_several_moments_resumes_to_identical_results() {
    let dir = scratch("experiment");
    let reference_dir = dir.join("reference");
    let args = |out: &Path| -> Vec<String> {
        [
            "experiment",
            "--preset",
            "tiny",
            "--threads",
            "1",
            "--quiet",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect()
    };
    let a = args(&reference_dir);
    let t0 = Instant::now();
    run_ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let full = t0.elapsed();
    let reference = tree(&reference_dir, &experiment_results);
    assert!(reference.contains_key("summary.md") && reference.len() > 8);

    // (name, moment(out dir, start of the child)).
    type Moment = Box<dyn Fn(&Path, Instant) -> bool>;
    let moments: Vec<(&str, Moment)> = vec![
        // The configuration is written, no run is done: preparing the first sample.
        (
            "preparation",
            Box::new(|o: &Path, _| o.join("experiment.toml").is_file()),
        ),
        // Some time into the runs (2/5 of an uninterrupted run).
        (
            "during a run",
            Box::new(move |o: &Path, s: Instant| {
                o.join("experiment.toml").is_file() && s.elapsed() > full * 2 / 5
            }),
        ),
        // A run directory is being written (its partial sibling exists).
        (
            "writing a run",
            Box::new(|o: &Path, _| hidden_entries(&o.join("runs")) > 0),
        ),
        // The analysis is being written: curves exist, the summary does not yet.
        (
            "writing the analysis",
            Box::new(|o: &Path, _| o.join("curves").is_dir() && !o.join("summary.md").exists()),
        ),
    ];
    let mut killed = 0;
    for (k, (name, moment)) in moments.iter().enumerate() {
        let out = dir.join(format!("run{k}"));
        let a = args(&out);
        let av: Vec<&str> = a.iter().map(String::as_str).collect();
        let start = Instant::now();
        let was = kill_when(&av, || moment(&out, start));
        eprintln!(
            "experiment: kill {name}: {}",
            if was { "killed" } else { "finished first" }
        );
        killed += was as usize;
        check_experiment_after_kill(&out, &reference);
        run_ok(&av);
        assert_same_tree(
            &tree(&out, &experiment_results),
            &reference,
            &format!("experiment killed {name} and resumed differs from the uninterrupted run"),
        );
        // The killed writer's partial directory is removed by the rerun (its process is dead).
        assert_eq!(
            hidden_entries(&out.join("runs")),
            0,
            "experiment killed {name}: partial directories left in runs/ after the rerun"
        );
    }
    assert!(killed >= 3, "only {killed} of 4 kills happened");
    std::fs::remove_dir_all(&dir).ok();
}

// ------------------------------------------------------------------------------------------
// kneader hardcases
// ------------------------------------------------------------------------------------------

/// hardcases.csv without the wall-time column.
fn without_time(csv: &[u8]) -> String {
    let text = String::from_utf8(csv.to_vec()).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == "time_s").unwrap();
    let mut rdr = csv::ReaderBuilder::new().has_headers(true).from_reader(csv);
    let mut out = String::new();
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let row: Vec<&str> = rec
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, s)| s)
            .collect();
        out.push_str(&row.join("|"));
        out.push('\n');
    }
    out
}

#[test]
fn hardcases_killed_leaves_no_output_and_reruns_identically() {
    let dir = scratch("hardcases");
    let cases = root().join("hardcases");
    let args = |out: &Path| -> Vec<String> {
        vec![
            "hardcases".into(),
            "--size".into(),
            "small".into(),
            "--only".into(),
            "column100,pyramid".into(),
            "--solvers".into(),
            "nsgs,clarabel".into(),
            "--cases".into(),
            cases.display().to_string(),
            "--quiet".into(),
            "--out".into(),
            out.display().to_string(),
        ]
    };
    let reference_dir = dir.join("reference");
    let a = args(&reference_dir);
    run_ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let reference = without_time(&std::fs::read(reference_dir.join("hardcases.csv")).unwrap());
    assert!(reference.lines().count() >= 2);

    let mut killed = 0;
    for (k, name) in ["first row written", "mid-suite"].iter().enumerate() {
        let out = dir.join(format!("run{k}"));
        let a = args(&out);
        let av: Vec<&str> = a.iter().map(String::as_str).collect();
        let rows_needed = if k == 0 { 2 } else { 3 };
        let was = kill_when(&av, || {
            // The suite appends rows to the partial directory's hardcases.csv as runs finish.
            std::fs::read_dir(&dir).unwrap().any(|e| {
                let e = e.unwrap();
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with(&format!(".run{k}.partial"))
                    && std::fs::read_to_string(e.path().join("hardcases.csv"))
                        .is_ok_and(|s| s.lines().count() >= rows_needed)
            })
        });
        eprintln!(
            "hardcases: kill {name}: {}",
            if was { "killed" } else { "finished first" }
        );
        killed += was as usize;
        if was {
            assert!(!out.exists(), "a killed suite left {}", out.display());
        }
        run_ok(&av);
        assert_eq!(
            without_time(&std::fs::read(out.join("hardcases.csv")).unwrap()),
            reference
        );
    }
    assert!(killed >= 1, "no kill happened");
    std::fs::remove_dir_all(&dir).ok();
}

// ------------------------------------------------------------------------------------------
// kneader record
// ------------------------------------------------------------------------------------------

#[test]
fn record_killed_leaves_no_output_and_keeps_the_previous_one() {
    let dir = scratch("record");
    let scene = root().join("scenes/box_compaction.toml");
    let args = |out: &Path, every: &str| -> Vec<String> {
        vec![
            "record".into(),
            "--scene".into(),
            scene.display().to_string(),
            "--every".into(),
            every.into(),
            "--out".into(),
            out.display().to_string(),
        ]
    };
    let reference_dir = dir.join("reference");
    let a = args(&reference_dir, "20");
    run_ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let all = |_: &str| true;
    let reference = tree(&reference_dir, &all);
    assert!(reference.contains_key("index.csv") && reference.len() > 20);

    let mut killed = 0;
    for (k, files_needed) in [1usize, 40].iter().enumerate() {
        let out = dir.join(format!("run{k}"));
        let a = args(&out, "20");
        let av: Vec<&str> = a.iter().map(String::as_str).collect();
        let was = kill_when(&av, || {
            std::fs::read_dir(&dir).unwrap().any(|e| {
                let e = e.unwrap();
                e.file_name()
                    .to_string_lossy()
                    .starts_with(&format!(".run{k}.partial"))
                    && std::fs::read_dir(e.path()).is_ok_and(|d| d.count() >= *files_needed)
            })
        });
        eprintln!(
            "record: kill after {files_needed} files: {}",
            if was { "killed" } else { "finished first" }
        );
        killed += was as usize;
        if was {
            assert!(!out.exists(), "a killed record left {}", out.display());
        }
        run_ok(&av);
        assert_same_tree(
            &tree(&out, &all),
            &reference,
            "record rerun after a kill differs",
        );
    }
    // Killed while replacing an earlier result: the earlier one stays until the new one is
    // complete.
    let out = dir.join("run0");
    let a = args(&out, "10");
    let av: Vec<&str> = a.iter().map(String::as_str).collect();
    let was = kill_when(&av, || {
        std::fs::read_dir(&dir).unwrap().any(|e| {
            let e = e.unwrap();
            e.file_name().to_string_lossy().starts_with(".run0.partial")
                && std::fs::read_dir(e.path()).is_ok_and(|d| d.count() >= 40)
        })
    });
    killed += was as usize;
    if was {
        assert_same_tree(
            &tree(&out, &all),
            &reference,
            "the earlier result was damaged by a kill",
        );
    }
    assert!(killed >= 2, "only {killed} of 3 kills happened");
    std::fs::remove_dir_all(&dir).ok();
}
