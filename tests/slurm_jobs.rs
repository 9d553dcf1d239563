//! `--slurm DIR` without a scheduler (a few seconds): the job set's scripts run by hand (each
//! array task with its `SLURM_ARRAY_TASK_ID`, then the merge job) give the single-machine
//! result, for the tiny experiment and for a small hard-case suite; the limit study's job set
//! covers its global run list; bad input is a one-line error and writes nothing. The same
//! scripts on a real Slurm are tested in `slurm_cluster.rs`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn kneader() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kneader"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kneader-slurm-jobs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Run the array's tasks one after the other, then the merge job, as Slurm would.
fn run_by_hand(jobs: &Path, tasks: usize) {
    for k in 0..tasks {
        ok(Command::new("bash")
            .arg(jobs.join("job.sh"))
            .env("SLURM_ARRAY_TASK_ID", k.to_string())
            .output()
            .unwrap());
    }
    ok(Command::new("bash")
        .arg(jobs.join("merge.sh"))
        .output()
        .unwrap());
}

fn same_files(a: &Path, b: &Path) {
    let mut names: Vec<_> = std::fs::read_dir(a)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert!(!names.is_empty(), "{} is empty", a.display());
    for n in names {
        let (x, y) = (a.join(&n), b.join(&n));
        assert_eq!(
            std::fs::read(&x).unwrap(),
            std::fs::read(&y).unwrap_or_default(),
            "{} differs from {}",
            x.display(),
            y.display()
        );
    }
}

#[test]
fn the_tiny_experiments_job_set_run_by_hand_equals_the_single_run() {
    let (single, jobs, out) = (tmp("tiny-single"), tmp("tiny-jobs"), tmp("tiny-out"));
    let preset = ["experiment", "--preset", "tiny", "--quiet"];
    ok(kneader()
        .args(preset)
        .arg("--out")
        .arg(&single)
        .output()
        .unwrap());
    // summary.md counts the strut steps per preparation and gives the claims without them
    // (notes/decisions/0003-strut-steps.md).
    let summary = std::fs::read_to_string(single.join("summary.md")).unwrap();
    let section = summary
        .split("## Strut steps")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("summary.md has a strut-step section");
    for prep in ["ballistic", "dla"] {
        assert!(
            section.contains(&format!("| 0.42 | {prep} | ")),
            "no strut-step count for {prep}:\n{section}"
        );
    }
    assert!(
        section.contains("No strut step") || section.contains("| without strut steps |"),
        "{section}"
    );
    let o = ok(kneader()
        .args(preset)
        .arg("--out")
        .arg(&out)
        .arg("--slurm")
        .arg(&jobs)
        .args([
            "--runs-per-task",
            "3",
            "--mem",
            "200M",
            "--slurm-opt",
            "--partition=x",
        ])
        .output()
        .unwrap());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("4 runs in 2 array tasks of up to 3"), "{e}");
    // Nothing was computed; the job set is complete.
    assert!(!out.exists());
    for f in ["job.sh", "merge.sh", "submit.sh", "README"] {
        assert!(jobs.join(f).is_file(), "{f}");
    }
    let job = std::fs::read_to_string(jobs.join("job.sh")).unwrap();
    for l in [
        "#SBATCH --array=0-1",
        "#SBATCH --mem=200M",
        "#SBATCH --partition=x",
        "#SBATCH --cpus-per-task=1",
        "  0..3 3..4",
    ] {
        assert!(job.lines().any(|x| x == l), "{l} missing:\n{job}");
    }
    let readme = std::fs::read_to_string(jobs.join("README")).unwrap();
    assert_eq!(readme.lines().count(), 1, "{readme}");

    run_by_hand(&jobs, 2);
    assert_eq!(
        std::fs::read(out.join("summary.md")).unwrap(),
        std::fs::read(single.join("summary.md")).unwrap()
    );
    same_files(&out.join("curves"), &single.join("curves"));

    // The scripts refuse what is not a task: no task id, an index beyond the array, a task
    // list that is not one (submit.sh stops before calling sbatch).
    let o = Command::new("bash")
        .arg(jobs.join("job.sh"))
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("submit it with submit.sh"));
    let o = Command::new("bash")
        .arg(jobs.join("job.sh"))
        .env("SLURM_ARRAY_TASK_ID", "2")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("there is no task 2 (tasks 0-1)"));
    let o = Command::new("bash")
        .arg(jobs.join("submit.sh"))
        .arg("1;rm")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a list of task indices"));
    for d in [&single, &jobs, &out] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// `hardcases.csv` without the wall-time column, `hardcases.md` without the time cells.
fn without_times(dir: &Path) -> (String, String) {
    let csv = std::fs::read_to_string(dir.join("hardcases.csv")).unwrap();
    let col = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "time_s")
        .unwrap();
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let rows: Vec<String> = r
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            rec.iter()
                .enumerate()
                .filter(|(i, _)| *i != col)
                .map(|(_, f)| f)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let md = std::fs::read_to_string(dir.join("hardcases.md")).unwrap();
    // Rows of the "All runs" table have 11 cells; the 10th is the time.
    let md: Vec<String> = md
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(" | ").collect();
            if l.starts_with("| ") && cells.len() == 11 {
                let mut c = cells.clone();
                c[9] = "-";
                c.join(" | ")
            } else {
                l.to_string()
            }
        })
        .collect();
    (rows.join("\n"), md.join("\n"))
}

#[test]
fn a_hard_case_suite_in_tasks_merges_to_the_single_run() {
    let (single, jobs, out) = (tmp("hc-single"), tmp("hc-jobs"), tmp("hc-out"));
    let cases = Path::new(env!("CARGO_MANIFEST_DIR")).join("hardcases");
    let suite = |c: &mut Command| {
        c.args(["hardcases", "--size", "small", "--solvers", "nsgs,clarabel"])
            .args(["--only", "chain_hold,far_roll", "--quiet", "--cases"])
            .arg(&cases);
    };
    let mut c = kneader();
    suite(&mut c);
    ok(c.arg("--out").arg(&single).output().unwrap());
    let mut c = kneader();
    suite(&mut c);
    let o = ok(c
        .arg("--out")
        .arg(&out)
        .args(["--slurm"])
        .arg(&jobs)
        .args(["--runs-per-task", "3"])
        .output()
        .unwrap());
    // chain_hold + 3 far_roll variants, two solvers: 8 runs in 3 tasks.
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("8 runs in 3 array tasks of up to 3"), "{e}");
    run_by_hand(&jobs, 3);
    // Each task folder holds its part only.
    let part = std::fs::read_to_string(jobs.join("tasks/task-002/hardcases.md")).unwrap();
    assert!(part.contains("Runs 6..8 of the 8 of the suite"), "{part}");
    let (a, b) = (without_times(&out), without_times(&single));
    assert!(a.0.lines().count() == 8, "{}", a.0);
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    // A part missing is refused, naming the runs.
    let o = kneader()
        .arg("aggregate")
        .arg(jobs.join("tasks/task-000"))
        .arg(jobs.join("tasks/task-002"))
        .arg("--out")
        .arg(tmp("hc-gap"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("runs 3..6 of the suite are in none of the folders"),
        "{e}"
    );
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    for d in [&single, &jobs, &out] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn the_limit_studys_job_set_covers_its_global_run_list() {
    let (jobs, out) = (tmp("limit-jobs"), tmp("limit-out"));
    let o = ok(kneader()
        .args([
            "experiment",
            "--preset",
            "limit",
            "--n",
            "12",
            "--repetitions",
            "1",
        ])
        .args(["--periods", "2", "--threads", "2", "--runs-per-task", "5"])
        .arg("--out")
        .arg(&out)
        .arg("--slurm")
        .arg(&jobs)
        .output()
        .unwrap());
    // 8 variant folders (the default once) x 2 runs = 16 runs: tasks 0..5 5..10 10..15 15..16.
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("16 runs in 4 array tasks of up to 5"), "{e}");
    let job = std::fs::read_to_string(jobs.join("job.sh")).unwrap();
    assert!(
        job.lines().any(|l| l == "  0..5 5..10 10..15 15..16"),
        "{job}"
    );
    assert!(
        job.lines().any(|l| l == "#SBATCH --cpus-per-task=2"),
        "{job}"
    );
    // The study's own options only (it refuses --dt, --tol, ...: the solver, the contact law and
    // the walls are its inputs), with the threads.
    assert!(
        job.contains(
            "experiment --preset limit --n 12 --repetitions 1 --periods 2 --nu 0.42 --focus 3 --seed 1 --solver nsgs --cohesion-rule energy --wall-stiffness 1000000 --threads 2 --quiet --runs"
        ),
        "{job}"
    );
    let merge = std::fs::read_to_string(jobs.join("merge.sh")).unwrap();
    assert!(merge.contains("tasks/task-003 \\"), "{merge}");
    let _ = std::fs::remove_dir_all(&jobs);
}

/// A command that must fail with one line containing `says`, writing no job set.
fn refused(args: &[&str], jobs: &Path, says: &str) {
    let o = kneader().args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{args:?}");
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(e.trim().lines().count(), 1, "{args:?}: {e}");
    assert!(e.contains(says), "{args:?}: {e}");
    assert!(!jobs.join("job.sh").exists(), "{args:?} wrote a job set");
}

#[test]
fn bad_scheduler_options_are_one_line_errors() {
    let jobs = tmp("bad");
    let j = jobs.to_str().unwrap();
    let out = tmp("bad-out");
    let o = out.to_str().unwrap();
    let tiny = |extra: &[&str]| -> Vec<String> {
        ["experiment", "--preset", "tiny", "--out", o, "--slurm", j]
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .collect()
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (tiny(&["--runs-per-task", "0"]), "--runs-per-task 0"),
        (tiny(&["--runs", "0..2"]), "--runs and --slurm"),
        (tiny(&["--time", "1h"]), "--time '1h'"),
        (tiny(&["--time", "0"]), "--time '0'"),
        (tiny(&["--mem", "2GB"]), "--mem '2GB'"),
        (tiny(&["--threads", "0"]), "--threads 0"),
        (
            tiny(&["--slurm-opt", "--time=5"]),
            "--time is set by --time",
        ),
        (tiny(&["--slurm-opt", "--array=0-3"]), "--runs-per-task"),
        (
            tiny(&["--slurm-opt", "partition=x"]),
            "expected one sbatch option",
        ),
        (
            tiny(&["--slurm-logs", "/tmp/my logs"]),
            "cannot name a path with white space",
        ),
        (
            ["experiment", "--preset", "tiny", "--out", o, "--time", "30"]
                .map(String::from)
                .to_vec(),
            "--time is an option of the job set",
        ),
        (
            ["hardcases", "--size", "small", "--out", o, "--slurm", j]
                .iter()
                .chain(&["--runs", "0..2"])
                .map(|s| s.to_string())
                .collect(),
            "--runs and --slurm",
        ),
    ];
    for (args, says) in &cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&a, &jobs, says);
    }
    // A folder that exists and is not empty.
    std::fs::create_dir_all(&jobs).unwrap();
    std::fs::write(jobs.join("notes.txt"), "mine").unwrap();
    let a = tiny(&[]);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    refused(&a, &jobs, "exists and is not empty");
    assert_eq!(
        std::fs::read_to_string(jobs.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&jobs);
}
