//! `kneader record` end to end: scene and kneading runs write readable problem files with
//! their warm starts and an index; the recorded problem is the one the step solves; bad input
//! is a one-line error.

use kneader::compare::record::{Recorder, load_dir, read_warm};
use kneader::scene::Scene;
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
        .join(format!("cli-record-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scene(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .display()
        .to_string()
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn one_line_error(args: &[&str], needle: &str) {
    let out = kneader(args);
    assert!(!out.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: one line expected, got: {err}"
    );
    assert!(err.contains(needle), "{args:?}: '{needle}' not in: {err}");
}

#[test]
fn scene_recording_is_indexed_and_solvable() {
    let d = scratch("scene");
    let out = d.join("rec");
    ok(&kneader(&[
        "record",
        "--scene",
        &scene("box_compaction.toml"),
        "--every",
        "300",
        "--steps",
        "1200",
        "--out",
        out.to_str().unwrap(),
    ]));
    let index = std::fs::read_to_string(out.join("index.csv")).unwrap();
    let lines: Vec<&str> = index.lines().collect();
    assert_eq!(lines[0], "file,step,t,dt,contacts,rows,warm_file,source");
    // Steps 300, 600, 900, 1200 (if they have contacts; the compacting box has by then).
    let steps: Vec<u64> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(
        !steps.is_empty() && steps.iter().all(|s| s % 300 == 0),
        "{steps:?}"
    );
    let probs = load_dir(&out).unwrap();
    assert_eq!(probs.len(), steps.len());
    for p in &probs {
        assert!(p.meta.step.unwrap() % 300 == 0);
        assert_eq!(p.meta.dt, Some(2e-3));
        assert!(
            p.meta
                .source
                .as_deref()
                .unwrap()
                .ends_with("box_compaction.toml")
        );
        let warm = p.warm.as_ref().expect("warm start recorded");
        assert_eq!(warm.len(), p.ccp.len());
        // Readable by `kneader solve`, which solves it.
        let s = kneader(&[
            "solve",
            "--problem",
            p.path.to_str().unwrap(),
            "--solver",
            "nsgs",
            "--tol",
            "1e-8",
        ]);
        ok(&s);
        let text = String::from_utf8(s.stdout).unwrap();
        assert!(
            text.lines().nth(1).unwrap().split(',').nth(2) == Some("converged"),
            "{text}"
        );
    }
    // Later problems persist contacts: their warm start is not all zero.
    assert!(
        probs
            .last()
            .unwrap()
            .warm
            .as_ref()
            .unwrap()
            .iter()
            .any(|r| r[0] != 0.0)
    );
}

#[test]
fn recorded_problem_is_the_one_the_step_solves() {
    let mut sc = Scene::load(Path::new(&scene("box_compaction.toml"))).unwrap();
    let mut solver = sc.solver.build().unwrap();
    let d = scratch("lib");
    let mut rec = Recorder::new(&d, 50, "test").unwrap();
    let mut checked = 0;
    for _ in 0..800 {
        let got = rec.before_step(&sc.world).unwrap();
        sc.world.step(solver.as_mut()).unwrap();
        if let Some((ccp, warm)) = got {
            assert_eq!(
                sc.world.last_problem(),
                &ccp,
                "step {}",
                sc.world.steps_done
            );
            assert_eq!(warm.len(), ccp.len());
            checked += 1;
        }
    }
    let rows = rec.finish().unwrap();
    assert_eq!(rows.len(), checked);
    assert!(checked >= 5, "{checked}");
    // Files read back to the same bits.
    let probs = load_dir(&d).unwrap();
    assert_eq!(probs.len(), rows.len());
    let w = read_warm(&d.join(&rows[0].warm_file), rows[0].contacts).unwrap();
    assert_eq!(Some(&w), probs[0].warm.as_ref());
}

/// A tiny touching lattice in a square box (ν ≈ 0.79) as a prepared state.
fn tiny_state(dir: &Path) {
    let mut s = String::from("id,x,y,theta,vx,vy,omega,r\n");
    let mut k = 0;
    for j in 0..5 {
        for i in 0..5 {
            s.push_str(&format!(
                "{k},{},{},0,0,0,0,1\n",
                1.0 + 2.0 * i as f64,
                1.0 + 2.0 * j as f64
            ));
            k += 1;
        }
    }
    std::fs::write(dir.join("state.csv"), s).unwrap();
    std::fs::write(dir.join("box.csv"), "xmin,xmax,ymin,ymax\n0,10,0,10\n").unwrap();
}

#[test]
fn kneading_recording() {
    // The state in its own folder: an output inside the input folder is refused.
    let d = scratch("knead").join("state");
    std::fs::create_dir_all(&d).unwrap();
    tiny_state(&d);
    let out = scratch("knead").join("rec");
    ok(&kneader(&[
        "record",
        "--init",
        d.to_str().unwrap(),
        "--amplitude",
        "0.2",
        "--steps",
        "40",
        "--every",
        "10",
        "--out",
        out.to_str().unwrap(),
    ]));
    let probs = load_dir(&out).unwrap();
    assert_eq!(probs.len(), 4);
    for p in &probs {
        assert!(
            p.ccp.len() >= 40,
            "touching lattice in a box: {} contacts",
            p.ccp.len()
        );
        assert!(p.meta.source.as_deref().unwrap().starts_with("knead "));
        // The paper's law: friction and rolling rows.
        assert!(p.ccp.laws.iter().any(|l| l.rows.has_r()));
    }
    // Second and later problems start from the previous impulses.
    assert!(probs[1].warm.as_ref().unwrap().iter().any(|r| r[0] > 0.0));
}

#[test]
fn bad_input_is_one_line() {
    let d = scratch("bad");
    let out = scratch("bad-out").join("x");
    let o = out.to_str().unwrap();
    one_line_error(
        &[
            "record",
            "--scene",
            &scene("column20.toml"),
            "--every",
            "0",
            "--out",
            o,
        ],
        "--every",
    );
    one_line_error(
        &[
            "record",
            "--scene",
            "/nonexistent.toml",
            "--every",
            "1",
            "--out",
            o,
        ],
        "nonexistent",
    );
    one_line_error(
        &[
            "record",
            "--init",
            d.to_str().unwrap(),
            "--every",
            "1",
            "--out",
            o,
        ],
        "--steps",
    );
    one_line_error(
        &[
            "record",
            "--init",
            "/nonexistent-dir",
            "--steps",
            "5",
            "--every",
            "1",
            "--out",
            o,
        ],
        "nonexistent",
    );
    // Nothing to record when no step index is a multiple of --every.
    one_line_error(
        &[
            "record",
            "--scene",
            &scene("column20.toml"),
            "--every",
            "1000",
            "--steps",
            "10",
            "--out",
            o,
        ],
        "nothing written",
    );
    assert!(!out.exists(), "failed runs leave no output");
}
