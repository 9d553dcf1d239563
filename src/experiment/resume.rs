//! Checkpoint use in one run ([`super::checkpoint`] is the file format): where a run starts
//! (from its checkpoint, or prepared and compacted afresh), and the periodic save during the
//! kneading ([`Saver`]).

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::checkpoint::{self, CheckpointPolicy, Prepared, RunCheckpoint};
use super::config::Config;
use super::error::{ExperimentError, Result};
use super::run_list::RunSpec;
use super::sample::prepare_run;
use crate::engine::world::World;
use crate::knead::physics::KneadPhysics;
use crate::knead::{KneadProgress, KneadSettings};
use crate::views::{RunViews, ViewRequest};

/// Where a run's kneading starts.
pub(super) struct Start {
    /// The world before the next kneading step.
    pub(super) world: World,
    /// Its preparation and compaction.
    pub(super) prepared: Prepared,
    /// The kneading's progress, when continued from a checkpoint.
    pub(super) resume: Option<KneadProgress>,
    /// The run's views, with what they recorded before the checkpoint.
    pub(super) views: RunViews,
}

/// Start run `spec` of the experiment in `dir` (its output folder `run_path`, views `req`):
/// from its checkpoint when the policy saves checkpoints and a matching one exists, otherwise
/// prepared and compacted afresh. A checkpointed run's VTK frames live beside its checkpoint
/// until the run is written; a run started afresh clears what an earlier attempt left there.
#[allow(clippy::too_many_arguments)]
pub(super) fn start(
    cfg: &Config,
    spec: &RunSpec,
    dir: &Path,
    run_path: &Path,
    req: ViewRequest,
    ckpt: &CheckpointPolicy,
    settings: &KneadSettings,
    physics: KneadPhysics,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Start> {
    let ckpt_every = ckpt.every_s;
    let id = spec.id();
    let ckpt_path = checkpoint::path(dir, &id);
    let saved = match ckpt_every {
        Some(_) => checkpoint::read(&ckpt_path, &cfg.to_toml(), &id)?,
        None => None,
    };
    // A checkpointed run's VTK frames live beside its checkpoint until the run is written; a
    // run started afresh clears what an earlier attempt left there before its first checkpoint.
    let vtk_dir = match ckpt_every {
        Some(_) if req.vtk_every.is_some() => checkpoint::vtk_dir(dir, &id),
        _ => run_path.join("vtk"),
    };
    if saved.is_none() && ckpt_every.is_some() && vtk_dir.exists() {
        std::fs::remove_dir_all(&vtk_dir).map_err(|e| ExperimentError::Checkpoint {
            path: vtk_dir.clone(),
            reason: format!("cannot clear the frames of an earlier attempt: {e}"),
        })?;
    }
    let mut views = RunViews::new_in(
        run_path,
        &vtk_dir,
        req,
        settings.periods,
        settings.steps_per_period,
    )?;
    Ok(match saved {
        Some(ck) => {
            let knead = ck.knead.into_owned();
            let prepared = ck.prepared.into_owned();
            views
                .resume(ck.views.into_owned())
                .map_err(|e| ExperimentError::Checkpoint {
                    path: ckpt_path.clone(),
                    reason: format!("{e}; delete it to compute the run from the start"),
                })?;
            eprintln!(
                "kneader experiment: run {id} continues from its checkpoint ({} of its kneading steps done)",
                knead.out.counts.steps
            );
            progress(prepared.compaction_counts.steps + knead.out.counts.steps);
            Start {
                world: ck.world.into_owned(),
                prepared,
                resume: Some(knead),
                views,
            }
        }
        None => {
            let (world, prepared) = prepare_run(cfg, spec, settings, physics, progress)?;
            Start {
                world,
                prepared,
                resume: None,
                views,
            }
        }
    })
}

/// The periodic checkpoint of a run: every `every_s` seconds since the run (or this process's
/// part of it) started.
pub(super) struct Saver {
    policy: CheckpointPolicy,
    path: PathBuf,
    config: String,
    id: String,
    last_save: Instant,
    saves: usize,
}

impl Saver {
    /// The saver of run `id` of the experiment `cfg` in `dir`, its clock started at `t0`.
    pub(super) fn new(
        policy: CheckpointPolicy,
        cfg: &Config,
        dir: &Path,
        id: &str,
        t0: Instant,
    ) -> Saver {
        Saver {
            policy,
            path: checkpoint::path(dir, id),
            config: cfg.to_toml(),
            id: id.to_string(),
            last_save: t0,
            saves: 0,
        }
    }

    /// The checkpoint file.
    pub(super) fn path(&self) -> &Path {
        &self.path
    }

    /// Save the state between two kneading steps if the time has come (never without a
    /// period). With the test policy `interrupt_after`, stop the run once that many are saved.
    pub(super) fn maybe_save(
        &mut self,
        prepared: &Prepared,
        w: &World,
        k: &KneadProgress,
        views: &RunViews,
    ) -> Result<()> {
        let Some(every) = self.policy.every_s else {
            return Ok(());
        };
        if self.last_save.elapsed().as_secs_f64() < every {
            return Ok(());
        }
        let ck = RunCheckpoint {
            format: checkpoint::FORMAT,
            version: env!("CARGO_PKG_VERSION").into(),
            config: self.config.as_str().into(),
            id: self.id.as_str().into(),
            prepared: Cow::Borrowed(prepared),
            world: Cow::Borrowed(w),
            knead: Cow::Borrowed(k),
            views: Cow::Owned(views.progress()),
        };
        checkpoint::write(&self.path, &ck)?;
        self.last_save = Instant::now();
        self.saves += 1;
        if self.policy.interrupt_after.is_some_and(|m| self.saves >= m) {
            return Err(ExperimentError::Interrupted {
                id: self.id.clone(),
                count: self.saves,
            });
        }
        Ok(())
    }
}
