//! One run of the experiment: start or resume it ([`super::resume`]), knead it, and write its
//! folder `runs/<id>/` atomically (series, compaction, states, `run.toml`).

use std::cell::RefCell;
use std::path::Path;

use super::checkpoint::{self, CheckpointPolicy, Prepared};
use super::config::Config;
use super::error::{ExperimentError, Result};
use super::resume::{self, Saver, Start};
use super::run_list::RunSpec;
use crate::engine::world::World;
use crate::knead::run::{KneadError, KneadOutput};
use crate::knead::{KneadProgress, KneadSettings, knead_resumable, observe};
use crate::output::{AtomicDir, write_atomic};
use crate::views::{RunViews, ViewRequest, save_state};
use serde::{Deserialize, Serialize};

fn is_zero(x: &u64) -> bool {
    *x == 0
}

/// Counters of a finished run (`run.toml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run id.
    pub id: String,
    /// Position in the run list.
    pub index: usize,
    /// Preparation name.
    pub prep: String,
    /// Volume fraction.
    pub nu: f64,
    /// Repetition.
    pub k: usize,
    /// Seed.
    pub seed: u64,
    /// Volume fraction of the raw deposit / cluster in its box.
    pub nu_initial: f64,
    /// Compaction duration (1/|ε̇|).
    pub compaction_time: f64,
    /// Compaction steps.
    pub compaction_steps: u64,
    /// Kneading start time t_0.
    pub t_start: f64,
    /// Kneading steps.
    pub knead_steps: u64,
    /// Solver iterations over all steps.
    pub iterations: u64,
    /// Steps whose solve did not converge.
    pub nonconverged: u64,
    /// Steps whose impulses came from the guard's fallback solver (absent when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub guard_fallback_steps: u64,
    /// Wall time of preparation + compaction (s).
    pub prepare_s: f64,
    /// Wall time of kneading (s).
    pub knead_s: f64,
}

/// Compute one run and write it atomically to `dir/runs/<id>/`. `progress(steps)` is called
/// with the number of steps done since the last call. The run saves checkpoints with the
/// default [`CheckpointPolicy`] and continues from one it finds ([`checkpoint`]).
pub fn compute_run(
    cfg: &Config,
    spec: &RunSpec,
    dir: &Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RunRecord> {
    compute_run_with(
        cfg,
        spec,
        dir,
        progress,
        ViewRequest::default(),
        CheckpointPolicy::default(),
    )
}

/// [`compute_run`] with the per-step outputs of [`crate::views`] (VTK frames for every run,
/// the movie for run 0 of each preparation: `runs/<id>/vtk/`, `runs/<id>/movie.png`) and the
/// checkpoint policy `ckpt` (with views too: [`checkpoint`], "Views").
pub fn compute_run_with(
    cfg: &Config,
    spec: &RunSpec,
    dir: &Path,
    progress: &(dyn Fn(u64) + Sync),
    views: ViewRequest,
    ckpt: CheckpointPolicy,
) -> Result<RunRecord> {
    let t0 = std::time::Instant::now();
    let physics = cfg.physics();
    let settings = cfg.knead_settings(spec.nu)?;
    // The run directory first: VTK frames stream into it (an unwritable folder fails here).
    let run_dir = AtomicDir::create(&dir.join("runs").join(spec.id()))?;
    let req = ViewRequest {
        movie: views.movie && spec.k == 0,
        ..views
    };
    let Start {
        mut world,
        prepared,
        resume,
        views,
    } = resume::start(
        cfg,
        spec,
        dir,
        run_dir.path(),
        req,
        &ckpt,
        &settings,
        physics,
        progress,
    )?;
    // The observer writes the views, a checkpoint reads what they recorded.
    let views = RefCell::new(views);
    let mut saver = Saver::new(ckpt, cfg, dir, &spec.id(), t0);
    let out = knead_run(
        &mut world, &settings, spec, resume, &prepared, &views, &mut saver, progress,
    )?;
    let rec = write_run(
        &run_dir,
        spec,
        &settings,
        prepared,
        &out,
        &world,
        views.into_inner(),
    )?;
    run_dir.commit()?;
    checkpoint::remove(saver.path())?;
    Ok(rec)
}

/// Knead the run from `resume` (or its start), with the views observing every step and the
/// saver checkpointing between steps.
#[allow(clippy::too_many_arguments)]
fn knead_run(
    world: &mut World,
    settings: &KneadSettings,
    spec: &RunSpec,
    resume: Option<KneadProgress>,
    prepared: &Prepared,
    views: &RefCell<RunViews>,
    saver: &mut Saver,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<KneadOutput> {
    let mut last = resume.as_ref().map_or(0, |k| k.out.counts.steps);
    knead_resumable(
        world,
        settings,
        resume,
        |s| {
            progress(s - last);
            last = s;
        },
        |w, n| views.borrow_mut().after_step(w, n),
        |w: &World, k: &KneadProgress| -> Result<()> {
            saver.maybe_save(prepared, w, k, &views.borrow())
        },
    )
    .map_err(|source| match source {
        // The checkpoint's own errors, unwrapped (they name the file).
        KneadError::Checkpoint(e) => match e.downcast::<ExperimentError>() {
            Ok(e) => *e,
            Err(e) => ExperimentError::Kneading {
                id: spec.id(),
                source: KneadError::Checkpoint(e),
            },
        },
        source => ExperimentError::Kneading {
            id: spec.id(),
            source,
        },
    })
}

/// Write the finished run into `run_dir` (not yet committed): the views' files, `compaction.csv`,
/// `series.csv`, the states `compacted/` and `cycle1/`, and `run.toml`, whose record it returns.
fn write_run(
    run_dir: &AtomicDir,
    spec: &RunSpec,
    settings: &KneadSettings,
    prepared: Prepared,
    out: &KneadOutput,
    world: &World,
    views: RunViews,
) -> Result<RunRecord> {
    let Prepared {
        nu_initial,
        compaction_rows,
        compaction_time,
        compaction_counts,
        compacted,
        prepare_s,
    } = prepared;
    views
        .finish(
            world,
            (settings.periods * settings.steps_per_period) as i64,
            &out.rows,
            settings.signal.period(),
            &format!("{}, nu = {}", spec.prep.label(), spec.nu),
        )
        .map_err(|source| ExperimentError::RunViews {
            id: spec.id(),
            source,
        })?;

    write_atomic(
        &run_dir.file("compaction.csv"),
        observe::series_csv(&compaction_rows).as_bytes(),
    )?;
    write_atomic(
        &run_dir.file("series.csv"),
        observe::series_csv(&out.rows).as_bytes(),
    )?;
    let cycle1 = out
        .snapshot_frames
        .iter()
        .find(|(k, _)| *k == 1)
        .map(|(_, f)| f)
        .expect("t = T recorded");
    for (name, frame, title) in [
        (
            "compacted",
            &compacted,
            format!("{}, compacted to nu = {}", spec.prep.label(), spec.nu),
        ),
        (
            "cycle1",
            cycle1,
            format!("{}, after one cycle", spec.prep.label()),
        ),
    ] {
        save_state(&run_dir.file(name), frame, &title)?;
    }
    let rec = RunRecord {
        id: spec.id(),
        index: spec.index,
        prep: spec.prep.as_str().into(),
        nu: spec.nu,
        k: spec.k,
        seed: spec.seed,
        nu_initial,
        compaction_time,
        compaction_steps: compaction_counts.steps,
        t_start: out.t_start,
        knead_steps: out.counts.steps,
        iterations: compaction_counts.iterations + out.counts.iterations,
        nonconverged: compaction_counts.nonconverged + out.counts.nonconverged,
        guard_fallback_steps: compaction_counts.fallback + out.counts.fallback,
        prepare_s,
        knead_s: out.wall_s,
    };
    write_atomic(
        &run_dir.file("run.toml"),
        toml::to_string(&rec).expect("record serializes").as_bytes(),
    )?;
    Ok(rec)
}
