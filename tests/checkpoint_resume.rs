//! Run checkpoints (`src/experiment/checkpoint.rs`): a run stopped in the middle of its
//! kneading continues from its checkpoint to the same bits as a run computed in one go.
//!
//! - In-process: runs stopped right after their 2nd and then 5th checkpoint (a kill at those
//!   moments leaves exactly that on disk), for both preparations and for NSGS and the Newton
//!   hybrid, then finished; every file of the run equals the uninterrupted run's (`run.toml`
//!   but its wall times).
//! - Real kill: `kneader experiment --preset tiny --checkpoint-every 0` killed with SIGKILL in the middle of
//!   its kneading (three checkpoints seen), then the same command again.
//! - With views (VTK frames every few steps and the movie): a run stopped at many points of
//!   its three periods, the movie's window included, and finished equals the run computed in
//!   one go in every file, frames, collection and movie included.
//! - Checkpoints that do not belong to the run are refused with a one-line error naming the file.

use kneader::experiment::{CheckpointPolicy, Config, Preset, RunSpec, compute_run_with, open_dir};
use kneader::views::ViewRequest;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("ckpt-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every file of a run directory (relative path → bytes); `run.toml` without its wall times.
fn run_files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, d: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, out);
                continue;
            }
            let rel = p.strip_prefix(base).unwrap().to_string_lossy().into_owned();
            let mut bytes = std::fs::read(&p).unwrap();
            if rel == "run.toml" {
                let text = String::from_utf8(bytes).unwrap();
                bytes = text
                    .lines()
                    .filter(|l| !l.starts_with("prepare_s") && !l.starts_with("knead_s"))
                    .collect::<Vec<_>>()
                    .join("\n")
                    .into_bytes();
            }
            out.insert(rel, bytes);
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    assert!(
        out.contains_key("series.csv"),
        "{} has no series",
        dir.display()
    );
    out
}

fn assert_same(got: &BTreeMap<String, Vec<u8>>, want: &BTreeMap<String, Vec<u8>>, what: &str) {
    let mut diffs: Vec<String> = want
        .iter()
        .filter(|(k, v)| got.get(*k) != Some(v))
        .map(|(k, _)| format!("{k} differs or is missing"))
        .collect();
    diffs.extend(
        got.keys()
            .filter(|k| !want.contains_key(*k))
            .map(|k| format!("{k}: extra")),
    );
    assert!(diffs.is_empty(), "{what}: {}", diffs.join("; "));
}

fn tiny(solver: &str) -> Config {
    let mut c = Config::preset(Preset::Tiny);
    c.periods = 3;
    c.solver = solver.parse().unwrap();
    c
}

fn compute(cfg: &Config, spec: &RunSpec, dir: &Path, ckpt: CheckpointPolicy) -> String {
    compute_viewed(cfg, spec, dir, ckpt, ViewRequest::default())
}

fn compute_viewed(
    cfg: &Config,
    spec: &RunSpec,
    dir: &Path,
    ckpt: CheckpointPolicy,
    views: ViewRequest,
) -> String {
    match compute_run_with(cfg, spec, dir, &|_| {}, views, ckpt) {
        Ok(_) => "finished".into(),
        Err(e) => e.to_string(),
    }
}

fn stop_after(n: usize) -> CheckpointPolicy {
    CheckpointPolicy {
        every_s: Some(0.0),
        interrupt_after: Some(n),
    }
}

#[test]
fn a_stopped_run_continues_from_its_checkpoint_to_the_same_bits() {
    for solver in ["nsgs", "newton-hybrid"] {
        let cfg = tiny(solver);
        let list = cfg.run_list();
        // One run of each preparation (the DLA run kneads a quarter period more).
        let specs: Vec<&RunSpec> = [
            list.iter()
                .find(|s| s.prep.as_str() == "ballistic")
                .unwrap(),
            list.iter().find(|s| s.prep.as_str() == "dla").unwrap(),
        ]
        .into();
        let whole = scratch(&format!("whole-{solver}"));
        let parts = scratch(&format!("parts-{solver}"));
        open_dir(&cfg, &whole).unwrap();
        open_dir(&cfg, &parts).unwrap();
        for spec in specs {
            let id = spec.id();
            assert_eq!(
                compute(&cfg, spec, &whole, CheckpointPolicy::NEVER),
                "finished"
            );
            let ck = parts.join("checkpoints").join(format!("{id}.cbor"));
            // Stopped after the 2nd checkpoint (the 1st is taken before the first kneading
            // step), then after 5 more: the second part starts from the first's checkpoint.
            for n in [2, 5] {
                let msg = compute(&cfg, spec, &parts, stop_after(n));
                assert!(
                    msg.contains(&format!("run {id} stopped after checkpoint {n}")),
                    "{solver} {id}: {msg}"
                );
                assert!(ck.is_file(), "{solver} {id}: no checkpoint after a stop");
                assert!(
                    !parts.join("runs").join(&id).exists(),
                    "{solver} {id}: a stopped run looks finished"
                );
            }
            assert_eq!(
                compute(&cfg, spec, &parts, stop_after(usize::MAX)),
                "finished"
            );
            assert!(!ck.exists(), "{solver} {id}: checkpoint left after the run");
            assert_same(
                &run_files(&parts.join("runs").join(&id)),
                &run_files(&whole.join("runs").join(&id)),
                &format!("{solver} {id}, stopped twice, against one go"),
            );
        }
        assert!(
            !parts.join("checkpoints").exists(),
            "empty checkpoints/ folder left"
        );
    }
}

#[test]
fn a_stopped_run_with_vtk_frames_and_the_movie_continues_to_the_same_files() {
    let cfg = tiny("nsgs");
    let list = cfg.run_list();
    // Run 0 of its preparation: the one that makes the movie.
    let spec = list.iter().find(|s| s.k == 0).unwrap();
    let id = spec.id();
    let views = ViewRequest {
        vtk_every: Some(7),
        movie: true,
    };
    let settings = cfg.knead_settings(spec.nu).unwrap();
    let blocks = settings.periods * settings.steps_per_period / settings.every;
    let whole = scratch("views-whole");
    let parts = scratch("views-parts");
    open_dir(&cfg, &whole).unwrap();
    open_dir(&cfg, &parts).unwrap();
    assert_eq!(
        compute_viewed(&cfg, spec, &whole, CheckpointPolicy::NEVER, views),
        "finished"
    );
    let want = run_files(&whole.join("runs").join(&id));
    assert!(
        want.contains_key("movie.png") && want.contains_key("vtk/packing.pvd"),
        "the views were not written: {:?}",
        want.keys().collect::<Vec<_>>()
    );
    // About eight stops spread over the three periods, so that some fall in the movie's
    // window (the second period) and between VTK frames.
    let every_stop = (blocks / 8).max(2);
    let mut stops = 0;
    loop {
        let msg = compute_viewed(&cfg, spec, &parts, stop_after(every_stop), views);
        if msg == "finished" {
            break;
        }
        assert!(msg.contains("stopped after checkpoint"), "{msg}");
        assert!(
            parts.join("checkpoints").join(format!("{id}.vtk")).is_dir(),
            "no frames kept beside the checkpoint"
        );
        stops += 1;
        assert!(stops < 100, "the run does not get on");
    }
    assert!(stops >= 6, "only {stops} stops over {blocks} sample blocks");
    assert!(
        !parts.join("checkpoints").exists(),
        "checkpoints/ (frames or file) left after the run"
    );
    assert_same(
        &run_files(&parts.join("runs").join(&id)),
        &want,
        &format!("{id} with views, stopped {stops} times, against one go"),
    );
}

#[test]
fn checkpoints_that_do_not_belong_to_the_run_are_refused() {
    let cfg = tiny("nsgs");
    let list = cfg.run_list();
    let dir = scratch("refused");
    open_dir(&cfg, &dir).unwrap();
    let (a, b) = (&list[0], &list[1]);
    let msg = compute(&cfg, a, &dir, stop_after(2));
    assert!(msg.contains("stopped after checkpoint 2"), "{msg}");
    let ck_a = dir.join("checkpoints").join(format!("{}.cbor", a.id()));
    let ck_b = dir.join("checkpoints").join(format!("{}.cbor", b.id()));
    // Another run's checkpoint under this run's name.
    std::fs::copy(&ck_a, &ck_b).unwrap();
    let msg = compute(&cfg, b, &dir, CheckpointPolicy::default());
    assert!(
        msg.contains(&format!("it is run {}, not {}", a.id(), b.id()))
            && msg.contains(&ck_b.display().to_string())
            && msg.contains("delete it")
            && !msg.contains('\n'),
        "{msg}"
    );
    // The same run under another configuration (a checkpoint copied between experiments).
    let mut other = cfg.clone();
    other.tol = 1e-4;
    let dir2 = scratch("refused-config");
    open_dir(&other, &dir2).unwrap();
    std::fs::create_dir_all(dir2.join("checkpoints")).unwrap();
    std::fs::copy(
        &ck_a,
        dir2.join("checkpoints").join(format!("{}.cbor", a.id())),
    )
    .unwrap();
    let msg = compute(&other, a, &dir2, CheckpointPolicy::default());
    assert!(msg.contains("another configuration"), "{msg}");
    // Not a checkpoint at all.
    std::fs::write(&ck_b, b"not cbor").unwrap();
    let msg = compute(&cfg, b, &dir, CheckpointPolicy::default());
    assert!(msg.contains("not a kneader checkpoint"), "{msg}");
    // Without checkpoints the file is not read, and the run is computed.
    assert_eq!(compute(&cfg, b, &dir, CheckpointPolicy::NEVER), "finished");
}

fn experiment_cmd(out: &Path, every: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kneader"));
    c.args([
        "experiment",
        "--preset",
        "tiny",
        "--periods",
        "3",
        "--runs",
        "0..1",
        "--threads",
        "1",
        "--quiet",
        "--checkpoint-every",
        every,
        "--out",
    ])
    .arg(out)
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    c
}

#[test]
fn a_killed_experiment_continues_its_run_from_the_checkpoint() {
    let dir = scratch("kill");
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    let st = experiment_cmd(&whole, "never").status().unwrap();
    assert!(st.success());
    let id = "ballistic-nu0.42-r000";
    let ck = killed.join("checkpoints").join(format!("{id}.cbor"));
    // Kill in the kneading, whatever the machine's speed: once three checkpoints of different
    // sizes have been seen (a checkpoint grows by a row per sample block; the first is taken
    // before the first kneading step).
    let mut child = experiment_cmd(&killed, "0").spawn().unwrap();
    let t1 = Instant::now();
    let mut sizes = std::collections::BTreeSet::new();
    let killed_it = loop {
        if let Some(st) = child.try_wait().unwrap() {
            assert!(st.success(), "the run failed before the kill: {st}");
            break false;
        }
        if let Ok(m) = std::fs::metadata(&ck) {
            sizes.insert(m.len());
        }
        if sizes.len() >= 3 {
            child.kill().unwrap(); // SIGKILL
            child.wait().unwrap();
            break true;
        }
        assert!(t1.elapsed() < Duration::from_secs(300), "the run hangs");
        std::thread::sleep(Duration::from_millis(1));
    };
    assert!(
        killed_it,
        "the run finished before three checkpoints were seen ({sizes:?})"
    );
    assert!(!killed.join("runs").join(id).exists());
    let out = experiment_cmd(&killed, "0").output().unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("run {id} continues from its checkpoint")),
        "{err}"
    );
    assert!(!ck.exists() && !killed.join("checkpoints").exists());
    assert_same(
        &run_files(&killed.join("runs").join(id)),
        &run_files(&whole.join("runs").join(id)),
        "killed and continued against one go",
    );
}

#[test]
fn a_bad_checkpoint_interval_is_refused_in_one_line() {
    let dir = scratch("bad-every");
    for bad in ["-1", "soon", "inf"] {
        let out = Command::new(env!("CARGO_BIN_EXE_kneader"))
            .args(["experiment", "--preset", "tiny", "--quiet"])
            .arg(format!("--checkpoint-every={bad}"))
            .arg("--out")
            .arg(dir.join("x"))
            .output()
            .unwrap();
        assert!(!out.status.success(), "--checkpoint-every {bad} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--checkpoint-every") && err.contains("not a time"),
            "{err}"
        );
        assert!(!dir.join("x").exists(), "--checkpoint-every {bad} started");
    }
}
