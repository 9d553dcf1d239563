//! # Run checkpoints: an interrupted run continues where it stopped
//!
//! A run is written atomically when it is finished ([`super::compute_run`]); without
//! checkpoints, a run killed before its end (a session that stops, a Slurm task past its limit,
//! a reboot) loses everything it had computed. At N = 200 and dt = 4e-5 a run takes 2–3 h, on
//! the paper preset with Newton more than a day.
//!
//! So a run in progress saves its whole state, at the end of a sample block, whenever
//! [`CheckpointPolicy::every_s`] seconds of wall time have passed since the run started or
//! since the last save (default [`DEFAULT_EVERY_S`]), and once before its first kneading step
//! when the preparation took that long, to `DIR/checkpoints/<run id>.cbor` (written atomically:
//! the file is complete or absent). Computing the run again (the same command) finds the file
//! and continues from it; the finished run is **the same bits** as one computed without
//! interruption (`tests/checkpoint_resume.rs` kills a run and compares every file). The file
//! is removed once the run is written.
//!
//! **What is saved**: the world with everything a step reads (discs, walls, contacts with
//! their impulses — the next step's warm start — and wall dents, the clock), the kneading's
//! progress ([`crate::knead::KneadProgress`]: next step, the sample block's sums, the strut
//! window, the rows and snapshots so far, wall time so far) and what the run record needs of the
//! preparation (compaction rows and counters, the compacted state, the initial ν, the preparation
//! time). Not saved: the step's problem and buffers, which every step rebuilds, and the solver,
//! which keeps nothing between solves that changes its result. CBOR (`ciborium`) stores every
//! float with its exact bits.
//!
//! **Identity**: a checkpoint records the experiment's configuration (`experiment.toml`), the
//! run id, a format number and the kneader version, and is refused unless all four match, with
//! an error naming the file (delete it to compute the run from the start). Like finished runs,
//! it is continued by whichever binary reads it.
//!
//! **Views**: a run that writes VTK frames or the movie ([`crate::views`]) writes its frames
//! into `DIR/checkpoints/<run id>.vtk/` while it is in progress (not into the run's temporary
//! directory, which is per process) and keeps in the checkpoint the list of frames written and
//! the movie's frames recorded so far ([`crate::views::ViewsProgress`]); continued, it goes on
//! with them, rewriting the files of frames after the checkpoint, and at its end the folder
//! becomes the run's `vtk/`. A run started afresh (no checkpoint) clears that folder first.

use super::error::{ExperimentError, Result};
use crate::engine::world::World;
use crate::knead::drive::StepCounts;
use crate::knead::frame::Frame;
use crate::knead::{KneadProgress, SampleRow};
use crate::output::write_atomic;
use crate::views::ViewsProgress;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// Version of the checkpoint layout; a file of another version is refused.
pub const FORMAT: u32 = 1;

/// Default wall time between two checkpoints of a run (s).
pub const DEFAULT_EVERY_S: f64 = 600.0;

/// When a run saves its state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckpointPolicy {
    /// Wall time between two checkpoints (s; 0: after every sample block); `None`: never (and
    /// an existing checkpoint is not read either).
    pub every_s: Option<f64>,
    /// For tests: stop the run with [`ExperimentError::Interrupted`] right after writing this
    /// many checkpoints, as a kill at that moment would (`None` in normal use).
    pub interrupt_after: Option<usize>,
}

impl Default for CheckpointPolicy {
    fn default() -> Self {
        CheckpointPolicy {
            every_s: Some(DEFAULT_EVERY_S),
            interrupt_after: None,
        }
    }
}

impl CheckpointPolicy {
    /// Never save (nor resume).
    pub const NEVER: CheckpointPolicy = CheckpointPolicy {
        every_s: None,
        interrupt_after: None,
    };
}

/// What the run record needs of the preparation and compaction.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Prepared {
    /// ν of the raw sample (before compaction).
    pub nu_initial: f64,
    /// Compaction sample rows.
    pub compaction_rows: Vec<SampleRow>,
    /// Compaction duration t_c (units 1/|ε̇|).
    pub compaction_time: f64,
    /// Compaction steps and solver counters.
    pub compaction_counts: StepCounts,
    /// The compacted packing (the run's `compacted/` files).
    pub compacted: Frame,
    /// Wall time of preparation and compaction (s).
    pub prepare_s: f64,
}

/// One run's saved state (borrowed when written, owned when read).
#[derive(Serialize, Deserialize)]
pub struct RunCheckpoint<'a> {
    /// [`FORMAT`].
    pub format: u32,
    /// The kneader version that wrote it.
    pub version: Cow<'a, str>,
    /// The experiment's configuration (TOML text of `experiment.toml`).
    pub config: Cow<'a, str>,
    /// The run id.
    pub id: Cow<'a, str>,
    /// Preparation and compaction.
    pub prepared: Cow<'a, Prepared>,
    /// The world between two kneading steps.
    pub world: Cow<'a, World>,
    /// The kneading's progress.
    pub knead: Cow<'a, KneadProgress>,
    /// What the run's views have recorded (empty without views; absent from checkpoints of
    /// runs without views written before views were checkpointed, hence the default).
    #[serde(default)]
    pub views: Cow<'a, ViewsProgress>,
}

/// Where run `id` of experiment `dir` keeps its checkpoint.
pub fn path(dir: &Path, id: &str) -> PathBuf {
    dir.join("checkpoints").join(format!("{id}.cbor"))
}

/// Where run `id` of experiment `dir` writes its VTK frames while it is in progress (module
/// docs, "Views").
pub fn vtk_dir(dir: &Path, id: &str) -> PathBuf {
    dir.join("checkpoints").join(format!("{id}.vtk"))
}

fn bad(path: &Path, reason: impl Into<String>) -> ExperimentError {
    ExperimentError::Checkpoint {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Write `ck` to `path` atomically.
pub fn write(path: &Path, ck: &RunCheckpoint<'_>) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| bad(path, format!("cannot create: {e}")))?;
    }
    let mut bytes = Vec::new();
    ciborium::into_writer(ck, &mut bytes).map_err(|e| bad(path, format!("cannot encode: {e}")))?;
    write_atomic(path, &bytes)?;
    Ok(())
}

/// Read the checkpoint at `path`, if there is one, checked against the configuration text
/// `config` and run `id`.
pub fn read(path: &Path, config: &str, id: &str) -> Result<Option<RunCheckpoint<'static>>> {
    let bad = |path: &Path, reason: String| {
        bad(
            path,
            format!("{reason}; delete it to compute the run from the start"),
        )
    };
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(bad(path, format!("cannot read: {e}"))),
    };
    let ck: RunCheckpoint<'static> = ciborium::from_reader(bytes.as_slice())
        .map_err(|e| bad(path, format!("not a kneader checkpoint ({e})")))?;
    if ck.format != FORMAT {
        return Err(bad(
            path,
            format!("format {} (this kneader reads {FORMAT})", ck.format),
        ));
    }
    let version = env!("CARGO_PKG_VERSION");
    if ck.version != version {
        return Err(bad(
            path,
            format!("written by kneader {} (this is {version})", ck.version),
        ));
    }
    if ck.id != id {
        return Err(bad(path, format!("it is run {}, not {id}", ck.id)));
    }
    if ck.config != config {
        return Err(bad(
            path,
            "written for another configuration than experiment.toml's".into(),
        ));
    }
    Ok(Some(ck))
}

/// Remove the checkpoint of a finished run (a missing file is fine), and the `checkpoints/`
/// folder once it is empty.
pub fn remove(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(bad(path, format!("cannot remove: {e}"))),
    }
    if let Some(parent) = path.parent() {
        // Fails while other runs keep checkpoints there: that is the point.
        std::fs::remove_dir(parent).ok();
    }
    Ok(())
}
