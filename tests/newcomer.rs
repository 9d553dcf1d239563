//! A newcomer's first hour (issue 39), each mistake with its exact command: no command writes
//! over, into or above its own input (the input byte-identical afterwards); an option that does
//! not apply is refused; untrusted results end with their own exit code; `solve` and `compare`
//! mean the same by `nsgs`; `hardcases` works from any folder; messages name the way out.

mod common;

use common::{kneader, scratch};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every file below `dir` (relative path -> bytes).
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(
                    p.strip_prefix(root).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut m = BTreeMap::new();
    walk(dir, dir, &mut m);
    m
}

/// `kneader ARGS` must fail with exit code 1 and one line containing every needle.
fn refused(args: &[&str], needles: &[&str]) {
    let o = kneader(args);
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "kneader {args:?}: {e}");
    assert_eq!(
        e.trim().lines().count(),
        1,
        "kneader {args:?}: one line: {e}"
    );
    for n in needles {
        assert!(e.contains(n), "kneader {args:?}: '{n}' not in: {e}");
    }
}

/// A small prepared sample (seconds).
fn prepared(root: &Path) -> PathBuf {
    let p = root.join("P");
    common::kneader_ok(&[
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
        p.to_str().unwrap(),
    ]);
    p
}

#[test]
fn no_command_writes_over_into_or_above_its_input() {
    let root = scratch("newcomer-apart");
    let p = prepared(&root);
    let ps = p.to_str().unwrap();
    let before = tree(&p);
    assert!(
        before.contains_key(Path::new("compaction.csv")),
        "{before:?}"
    );
    let sub = p.join("sub");
    let parent = root.to_str().unwrap();
    // The command, then the same input spelled otherwise, then inside and above.
    refused(
        &["knead", "--init", ps, "--out", ps, "--periods", "2"],
        &["--out", "is the input --init"],
    );
    let dotted = format!("{ps}/../P/.");
    refused(
        &["knead", "--init", ps, "--out", &dotted, "--periods", "2"],
        &["is the input --init"],
    );
    refused(
        &["knead", "--init", ps, "--out", sub.to_str().unwrap()],
        &["is inside the input --init"],
    );
    refused(
        &["knead", "--init", ps, "--out", parent],
        &["contains the input --init"],
    );
    refused(&["vtk", "--state", ps, "--out", ps], &["--state"]);
    refused(
        &[
            "record", "--init", ps, "--steps", "2", "--every", "1", "--out", ps,
        ],
        &["--init"],
    );
    refused(
        &["compare", "--kneading", ps, "--steps", "2", "--out", ps],
        &["--kneading"],
    );
    refused(
        &["aggregate", ps, "--out", sub.to_str().unwrap()],
        &["inside"],
    );
    assert_eq!(tree(&p), before, "the prepared sample is untouched");
    assert!(!sub.exists());

    // File inputs: a scene above its output, a solution written over its problem.
    let scenes = root.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let scene = scenes.join("disc.toml");
    std::fs::copy(repo().join("scenes/disc_on_floor.toml"), &scene).unwrap();
    refused(
        &[
            "run",
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            scenes.to_str().unwrap(),
        ],
        &["contains the input --scene"],
    );
    let problem = root.join("step.ccp");
    std::fs::copy(
        repo().join("solvers/tests/data/kneading/step_00000340.ccp"),
        &problem,
    )
    .unwrap();
    let bytes = std::fs::read(&problem).unwrap();
    let pr = problem.to_str().unwrap();
    refused(
        &[
            "solve",
            "--problem",
            pr,
            "--solution",
            pr,
            "--warm-start",
            "zero",
        ],
        &["--solution", "--problem"],
    );
    assert_eq!(std::fs::read(&problem).unwrap(), bytes);
    assert!(scene.exists());

    // Hard cases: the output over the case folder.
    let cases = root.join("cases");
    std::fs::create_dir_all(&cases).unwrap();
    std::fs::copy(
        repo().join("hardcases/far_pile.toml"),
        cases.join("far_pile.toml"),
    )
    .unwrap();
    refused(
        &[
            "hardcases",
            "--size",
            "small",
            "--cases",
            cases.to_str().unwrap(),
            "--out",
            cases.to_str().unwrap(),
        ],
        &["--cases"],
    );
    assert!(cases.join("far_pile.toml").exists());
}

#[test]
fn options_that_do_not_apply_are_refused_naming_what_they_apply_to() {
    let root = scratch("newcomer-options");
    let p = prepared(&root);
    let ps = p.to_str().unwrap();
    let out = root.join("K");
    let o = out.to_str().unwrap();
    refused(
        &[
            "knead",
            "--init",
            ps,
            "--out",
            o,
            "--solver",
            "newton",
            "--relaxation",
            "1.3",
        ],
        &["--relaxation applies to nsgs"],
    );
    refused(
        &[
            "knead", "--init", ps, "--out", o, "--solver", "clarabel", "--focus", "2",
        ],
        &["--focus applies to nsgs"],
    );
    let step = repo().join("solvers/tests/data/kneading/step_00000340.ccp");
    let st = step.to_str().unwrap();
    refused(
        &[
            "solve",
            "--problem",
            st,
            "--solver",
            "nsgs",
            "--form",
            "dual",
            "--linear-solver",
            "faer",
        ],
        &["--form applies to clarabel"],
    );
    let problems = repo().join("solvers/tests/data/kneading");
    refused(
        &[
            "compare",
            "--problems",
            problems.to_str().unwrap(),
            "--steps",
            "5",
            "--out",
            o,
        ],
        &["--steps applies to --kneading only"],
    );
    refused(
        &[
            "compare",
            "--problems",
            problems.to_str().unwrap(),
            "--siconos-max-iter",
            "5",
            "--out",
            o,
        ],
        &["--siconos-max-iter applies to --siconos only"],
    );
    let scene = repo().join("scenes/disc_on_floor.toml");
    refused(
        &[
            "record",
            "--scene",
            scene.to_str().unwrap(),
            "--every",
            "10",
            "--dt",
            "1e-3",
            "--out",
            o,
        ],
        &["--dt applies to --init only"],
    );
    assert!(!out.exists(), "nothing written");
}

#[test]
fn nonsense_is_said_and_untrusted_results_have_their_own_exit_code() {
    let root = scratch("newcomer-untrusted");
    let p = prepared(&root);
    let out = root.join("K");
    let o = kneader(&[
        "knead",
        "--init",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--dt",
        "0.5",
        "--periods",
        "1",
        "--quiet",
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("dt 5e-1 rounded to"), "{e}");
    let last = e.trim().lines().last().unwrap();
    assert!(
        last.contains("results written") && last.contains("do not trust"),
        "{last}"
    );
    // Most of the 40 steps do not converge at this step (measured: 21 of 40), exit code 3; a
    // run that converges but leaves an overlap would be 7.
    assert!(matches!(o.status.code(), Some(3) | Some(7)), "{e}");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("rounded to"), "{md}");
    assert!(md.contains("cannot be trusted"), "{md}");
    assert!(out.join("series.csv").is_file(), "the results stay written");

    // solve: the line is printed, the status decides the exit code.
    let step = repo().join("solvers/tests/data/kneading/step_00000340.ccp");
    let o = kneader(&[
        "solve",
        "--problem",
        step.to_str().unwrap(),
        "--solver",
        "nsgs-cold",
        "--tol",
        "1e-12",
        "--max-iter",
        "2",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.lines().nth(1).unwrap().contains(",max_iter,"),
        "{stdout}"
    );
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let help = String::from_utf8_lossy(&kneader(&["solve", "--help"]).stdout).into_owned();
    assert!(
        help.contains("Exit codes") && help.contains("4 solve: stalled"),
        "{help}"
    );
}

/// The data line of `kneader solve` as column -> value.
fn solve_row(args: &[&str]) -> BTreeMap<String, String> {
    let o = common::kneader_ok(args);
    let s = String::from_utf8(o.stdout).unwrap();
    let mut l = s.lines();
    let h: Vec<&str> = l.next().unwrap().split(',').collect();
    let v: Vec<&str> = l.next().unwrap().split(',').collect();
    h.iter()
        .zip(v)
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

#[test]
fn solve_and_compare_mean_the_same_by_nsgs() {
    let root = scratch("newcomer-names");
    let data = repo().join("solvers/tests/data/kneading");
    let step = data.join("step_00000340.ccp");
    let st = step.to_str().unwrap();
    let run = |solver: &str, warm: &str| {
        solve_row(&[
            "solve",
            "--problem",
            st,
            "--solver",
            solver,
            "--tol",
            "1e-4",
            "--warm-start",
            warm,
        ])
    };
    let warm = run("nsgs", "recorded");
    let cold = run("nsgs-cold", "recorded");
    let zero = run("nsgs", "zero");
    assert_eq!(warm["warm_start"], "recorded");
    assert_eq!(zero["warm_start"], "zero");
    let it = |r: &BTreeMap<String, String>| r["iterations"].parse::<usize>().unwrap();
    assert!(
        it(&warm) < it(&cold),
        "warm {} vs cold {}",
        it(&warm),
        it(&cold)
    );
    // nsgs from zero is the cold iteration.
    assert_eq!(it(&zero), it(&cold));
    assert_eq!(zero["residual_exact"], cold["residual_exact"]);
    // compare's `nsgs` on the same problem: the same iterations and residual.
    let out = root.join("cmp");
    common::kneader_ok(&[
        "compare",
        "--problems",
        data.to_str().unwrap(),
        "--solvers",
        "nsgs,nsgs-cold",
        "--variants",
        "none",
        "--tols",
        "1e-4",
        "--repeats",
        "1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut rdr = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let mut seen = 0;
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let row = match &rec[col("solver")] {
            "nsgs" => &warm,
            "nsgs-cold" => &cold,
            _ => continue,
        };
        seen += 1;
        assert_eq!(&rec[col("iterations")], row["iterations"].as_str());
        let (a, b): (f64, f64) = (
            rec[col("residual_exact")].parse().unwrap(),
            row["residual_exact"].parse().unwrap(),
        );
        assert_eq!(a, b, "{}", &rec[col("solver")]);
    }
    assert_eq!(seen, 2);
}

#[test]
fn hardcases_run_from_any_folder_and_unknown_names_list_the_valid_ones() {
    let root = scratch("newcomer-hardcases");
    let out = root.join("hc");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_kneader"))
        .current_dir(&root)
        .args([
            "hardcases",
            "--size",
            "small",
            "--solvers",
            "nsgs",
            "--only",
            "far_pile",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("hardcases.csv").is_file());
    refused(
        &[
            "hardcases",
            "--only",
            "pyramd",
            "--out",
            out.to_str().unwrap(),
        ],
        &["no case 'pyramd'", "far_pile"],
    );
}

#[test]
fn messages_name_the_way_out() {
    let root = scratch("newcomer-messages");
    let x = root.join("X");
    refused(
        &["record", "--every", "10", "--out", x.to_str().unwrap()],
        &["--scene", "--init"],
    );
    let p = prepared(&root);
    let k = root.join("K");
    // A knead folder (whether this small run can be trusted does not matter here).
    kneader(&[
        "knead",
        "--init",
        p.to_str().unwrap(),
        "--out",
        k.to_str().unwrap(),
        "--periods",
        "1",
        "--dt",
        "0.01",
        "--quiet",
    ]);
    assert!(k.join("series.csv").is_file());
    refused(
        &[
            "aggregate",
            k.to_str().unwrap(),
            "--out",
            x.to_str().unwrap(),
        ],
        &["not an experiment"],
    );
}

/// The README's commands, run as a newcomer would from a folder outside the checkout, with
/// `kneader` on the PATH: each command of its code blocks either runs here or is skipped with
/// the reason printed (cluster submission, the test command itself, hour-long studies).
#[test]
fn the_readme_commands_run_from_outside_the_checkout() {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let cmds: Vec<String> = readme
        .lines()
        .filter_map(|l| l.strip_prefix("    "))
        .map(|l| l.split("  #").next().unwrap().trim().to_string())
        .filter(|l| l.starts_with("cargo ") || l.starts_with("kneader ") || l.contains("submit.sh"))
        .collect();
    let main_job = "cargo run --release -- experiment --preset quick --out out/quick";
    assert!(
        cmds.iter().any(|c| c == main_job),
        "the README's main job is not `{main_job}`: update this test with it ({cmds:?})"
    );
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_kneader"));
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let dir = scratch("newcomer-readme");
    let skip = |c: &str| -> Option<&str> {
        if c.starts_with("cargo test") {
            Some("the test command itself")
        } else if c.contains("submit.sh") {
            Some("needs a Slurm cluster (tests/slurm_cluster.rs submits to one)")
        } else if c.contains("--preset paper") && !c.contains("--slurm") {
            Some("hours of computing")
        } else if c.contains("hardcases --size full") {
            Some("tens of minutes")
        } else if c.starts_with("kneader prepare")
            || c.starts_with("kneader record")
            || c.starts_with("kneader compare")
        {
            Some("the work-precision study of the README's figure (minutes)")
        } else {
            None
        }
    };
    let mut ran = 0;
    for c in &cmds {
        if let Some(why) = skip(c) {
            println!("skipped `{c}`: {why}");
            continue;
        }
        let line = c.replace("cargo run --release -- ", "kneader ");
        let t = std::time::Instant::now();
        let o = std::process::Command::new("sh")
            .arg("-c")
            .arg(&line)
            .current_dir(&dir)
            .env("PATH", &path)
            .output()
            .unwrap();
        println!("ran `{line}` in {:.1} s", t.elapsed().as_secs_f64());
        assert!(
            o.status.success(),
            "`{line}` from {}: {}",
            dir.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        ran += 1;
    }
    assert!(
        ran >= 2,
        "the main job and the job-set writer run: {cmds:?}"
    );
    // The main job's report: both volume fractions run, so every claim, (d) included, has a
    // statistic and a verdict (holds, does not hold, or not resolved with the runs needed).
    let md = std::fs::read_to_string(dir.join("out/quick/summary.md")).unwrap();
    let rows: Vec<&str> = md
        .split("| claim | statistic | numerical error | verdict |")
        .nth(1)
        .expect("verdict table")
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .collect();
    assert_eq!(rows.len(), 7, "(a)-(c) at two nu and (d): {md}");
    for r in &rows {
        assert!(
            r.ends_with("| **holds** |")
                || r.ends_with("| **does not hold** |")
                || r.contains("| **not resolved at N = 100, R = "),
            "{r}"
        );
    }
    assert!(dir.join("jobs/paper/submit.sh").is_file());
}
