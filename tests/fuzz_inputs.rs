//! Property tests of the simulator's readers (issue 18): scene TOML files, the warm-start CSV
//! sidecar of `kneader record`, the state/box CSV of `kneader prepare`, and `experiment.toml`.
//!
//! Each valid base file is mutated (see `solvers/tests/mutate/mod.rs`: truncation, flipped
//! bytes, numbers replaced by NaN/inf/huge/negative, integers shifted, lines duplicated,
//! dropped, swapped, inserted) and read as the CLI reads it. Property: an `Err` whose message
//! (the cause chain joined with ": ", as `kneader` prints it) is one line naming the file, or a
//! value that validates and can be used without panic (a scene or state steps once; a
//! configuration gives its run list). A panic or an abort fails the test.
//!
//! Seeded runners: the same cases every run. `-- --ignored` runs 100× more.

#[path = "../solvers/tests/mutate/mod.rs"]
mod mutate;

use anyhow::Context;
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use kneader::compare::record::{read_warm, write_warm};
use kneader::experiment::{Config, Preset};
use kneader::knead::{KneadPhysics, State};
use kneader::prepare::Radii;
use kneader::prepare::ballistic::{BallisticParams, DepositWidth, deposit};
use kneader::scene::Scene;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Mutants per base file in the normal run.
const CASES: u32 = 300;

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("fuzz-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

static CASE: AtomicUsize = AtomicUsize::new(0);

fn fresh(dir: &Path) -> PathBuf {
    let d = dir.join(format!("c{}", CASE.fetch_add(1, Ordering::Relaxed)));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The message `kneader` prints for an error (main.rs joins the chain with ": ").
fn message(e: &anyhow::Error) -> String {
    e.chain()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(": ")
}

/// One NSGS step of a world with a small budget: must not panic; an error is fine.
fn step_once(mut w: kneader::engine::world::World) {
    let mut s = Nsgs::new(NsgsSettings {
        max_iter: 50,
        ..Default::default()
    });
    let _ = w.step(&mut s);
}

// ------------------------------------------------------------------------------------------
// Scenes
// ------------------------------------------------------------------------------------------

fn scene_bases() -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

fn scene_property(dir: &Path, bytes: &[u8]) -> Result<(), String> {
    let path = fresh(dir).join("scene.toml");
    std::fs::write(&path, bytes).unwrap();
    // As `kneader run --scene` reads it.
    let name = path.display().to_string();
    match Scene::load(&path).with_context(|| name.clone()) {
        Err(e) => mutate::one_line_naming(&message(&e), &name),
        Ok(scene) => {
            scene
                .world
                .validate()
                .map_err(|e| format!("accepted but invalid: {e}"))?;
            scene
                .solver
                .build()
                .map_err(|e| format!("accepted solver does not build: {e}"))?;
            step_once(scene.world);
            Ok(())
        }
    }
}

#[test]
fn scene_files_mutated() {
    let dir = scratch("scene");
    let bases = scene_bases();
    for b in &bases {
        scene_property(&dir, b).expect("base scene is accepted");
    }
    mutate::fuzz("scene", &bases, CASES * bases.len() as u32, 21, |b| {
        scene_property(&dir, b)
    });
    std::fs::remove_dir_all(&dir).ok();
}

// ------------------------------------------------------------------------------------------
// Warm-start sidecar
// ------------------------------------------------------------------------------------------

const WARM_N: usize = 6;

fn warm_base(dir: &Path) -> Vec<u8> {
    let p = dir.join("base.warm.csv");
    let r: Vec<[f64; 3]> = (0..WARM_N)
        .map(|a| {
            let x = a as f64;
            [0.1 + x, -0.3 * x, 1e-7 * (x - 2.0)]
        })
        .collect();
    write_warm(&p, &r).unwrap();
    std::fs::read(&p).unwrap()
}

fn warm_property(dir: &Path, bytes: &[u8]) -> Result<(), String> {
    let path = fresh(dir).join("step.warm.csv");
    std::fs::write(&path, bytes).unwrap();
    match read_warm(&path, WARM_N) {
        Err(e) => mutate::one_line_naming(&message(&e.into()), &path.display().to_string()),
        Ok(r) => {
            if r.len() != WARM_N || !r.iter().flatten().all(|x| x.is_finite()) {
                return Err(format!("accepted a bad warm start: {r:?}"));
            }
            Ok(())
        }
    }
}

#[test]
fn warm_start_files_mutated() {
    let dir = scratch("warm");
    let bases = vec![warm_base(&dir)];
    warm_property(&dir, &bases[0]).expect("base accepted");
    mutate::fuzz("warm", &bases, 4 * CASES, 22, |b| warm_property(&dir, b));
    std::fs::remove_dir_all(&dir).ok();
}

// ------------------------------------------------------------------------------------------
// Prepared state (state.csv, box.csv)
// ------------------------------------------------------------------------------------------

fn state_base() -> State {
    let s = deposit(
        &BallisticParams {
            n: 12,
            radii: Radii::Uniform { min: 0.9, max: 1.1 },
            width: DepositWidth::Fixed(8.0),
        },
        5,
    )
    .unwrap();
    State::at_rest(&s)
}

fn state_property(dir: &Path, state_csv: &[u8], box_csv: &[u8]) -> Result<(), String> {
    let d = fresh(dir);
    std::fs::write(d.join("state.csv"), state_csv).unwrap();
    std::fs::write(d.join("box.csv"), box_csv).unwrap();
    // As `kneader knead --init DIR` reads it.
    match State::read(&d).with_context(|| format!("--init {}", d.display())) {
        Err(e) => {
            let m = message(&e);
            let s = d.join("state.csv").display().to_string();
            let b = d.join("box.csv").display().to_string();
            mutate::one_line_naming(&m, &s).or_else(|_| mutate::one_line_naming(&m, &b))
        }
        Ok(st) => {
            let ok = st.discs.len() >= 2
                && st.discs.iter().all(|x| {
                    [x.x, x.y, x.theta, x.vx, x.vy, x.omega, x.r]
                        .iter()
                        .all(|v| v.is_finite())
                        && x.r > 0.0
                })
                && st.bbox.width() > 0.0
                && st.bbox.height() > 0.0;
            if !ok {
                return Err(format!("accepted an invalid state: {st:?}"));
            }
            let ph = KneadPhysics::default();
            if let Ok(w) = st.to_world_tolerant(1e-3, ph.disc_material(), ph.wall_material(), 1e-3)
            {
                step_once(w);
            }
            Ok(())
        }
    }
}

#[test]
fn state_files_mutated() {
    let dir = scratch("state");
    let st = state_base();
    let (s, b) = (st.state_csv().into_bytes(), st.box_csv().into_bytes());
    state_property(&dir, &s, &b).expect("base accepted");
    mutate::fuzz("state.csv", std::slice::from_ref(&s), 4 * CASES, 23, |m| {
        state_property(&dir, m, &b)
    });
    mutate::fuzz("box.csv", std::slice::from_ref(&b), 2 * CASES, 24, |m| {
        state_property(&dir, &s, m)
    });
    std::fs::remove_dir_all(&dir).ok();
}

// ------------------------------------------------------------------------------------------
// experiment.toml
// ------------------------------------------------------------------------------------------

fn config_bases() -> Vec<Vec<u8>> {
    [Preset::Tiny, Preset::Quick, Preset::Paper]
        .into_iter()
        .map(|p| Config::preset(p).to_toml().into_bytes())
        .collect()
}

fn config_property(dir: &Path, bytes: &[u8]) -> Result<(), String> {
    let d = fresh(dir);
    let path = d.join("experiment.toml");
    std::fs::write(&path, bytes).unwrap();
    match Config::read(&d) {
        Err(e) => mutate::one_line_naming(&message(&e.into()), &path.display().to_string()),
        Ok(c) => {
            c.validate()
                .map_err(|e| format!("accepted an invalid configuration: {e:#}"))?;
            let list = c.run_list();
            let _steps: u64 = list.iter().map(|s| c.knead_steps(s)).sum();
            Ok(())
        }
    }
}

#[test]
fn experiment_configs_mutated() {
    let dir = scratch("config");
    let bases = config_bases();
    for b in &bases {
        config_property(&dir, b).expect("base accepted");
    }
    mutate::fuzz(
        "experiment.toml",
        &bases,
        CASES * bases.len() as u32,
        25,
        |b| config_property(&dir, b),
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
#[ignore = "long run (100x the cases, minutes): cargo test --release --test fuzz_inputs -- --ignored"]
fn long_run_all_inputs() {
    let dir = scratch("long");
    let bases = scene_bases();
    mutate::fuzz("scene-long", &bases, 100 * CASES, 31, |b| {
        scene_property(&dir, b)
    });
    let w = vec![warm_base(&dir)];
    mutate::fuzz("warm-long", &w, 100 * CASES, 32, |b| warm_property(&dir, b));
    let st = state_base();
    let (s, b) = (st.state_csv().into_bytes(), st.box_csv().into_bytes());
    mutate::fuzz(
        "state-long",
        std::slice::from_ref(&s),
        100 * CASES,
        33,
        |m| state_property(&dir, m, &b),
    );
    mutate::fuzz("box-long", std::slice::from_ref(&b), 50 * CASES, 34, |m| {
        state_property(&dir, &s, m)
    });
    let c = config_bases();
    mutate::fuzz("config-long", &c, 100 * CASES, 35, |b| {
        config_property(&dir, b)
    });
    std::fs::remove_dir_all(&dir).ok();
}

// ------------------------------------------------------------------------------------------
// Regressions: every failing case the runs found, with its bytes
// ------------------------------------------------------------------------------------------

/// Found by `state_files_mutated`: a disc at x = 1e11 made the overlap grid of
/// `prepare::max_overlap` (called by `State::to_world_tolerant`) allocate by the area
/// (64 GB, abort). The grid is now capped at ~4N cells.
#[test]
fn regression_far_disc_does_not_allocate_by_area() {
    let dir = scratch("reg-far");
    let state = "id,x,y,theta,vx,vy,omega,r\n0,1,1,0,0,0,0,1\n1,99999999999,1,0,0,0,0,1\n";
    let bbox = "xmin,xmax,ymin,ymax\n0,100000000000,0,3\n";
    state_property(&dir, state.as_bytes(), bbox.as_bytes()).unwrap();
    std::fs::remove_dir_all(&dir).ok();
}

/// Found by `experiment_configs_mutated`: a TOML error in `experiment.toml` was printed on
/// several lines (toml's caret diagram). Now one line with the line number.
#[test]
fn regression_experiment_toml_error_is_one_line() {
    let dir = scratch("reg-config");
    for bytes in [&b""[..], b"preset = \"tiny\"\nn = \n"] {
        config_property(&dir, bytes).unwrap();
    }
    std::fs::remove_dir_all(&dir).ok();
}
