//! The part of a run before kneading: the raw sample (ballistic deposit or DLA cluster, seeded)
//! and its compaction to the run's volume fraction.

use super::checkpoint::Prepared;
use super::config::Config;
use super::error::{ExperimentError, Result};
use super::run_list::Prep;
use super::run_list::RunSpec;
use crate::engine::world::World;
use crate::knead::frame::Frame;
use crate::knead::physics::KneadPhysics;
use crate::knead::{Compacted, Compaction, CompactionSettings, KneadSettings, compact_sample};
use crate::prepare::Sample;
use crate::prepare::ballistic::{BallisticParams, DepositWidth, deposit};
use crate::prepare::dla::{DlaParams, grow};

/// Prepare the raw sample of a run (no compaction).
pub fn raw_sample(cfg: &Config, spec: &RunSpec) -> Result<Sample> {
    let amp = cfg.signal(spec.nu)?.amplitude;
    Ok(match spec.prep {
        Prep::Ballistic => {
            // Deposit width such that the compacted box is the kneading rectangle at full
            // amplitude (natural amplitude; see prepare::kneading_rectangle).
            let p = BallisticParams {
                n: cfg.n,
                radii: cfg.radii(),
                width: DepositWidth::Kneading {
                    nu: spec.nu,
                    amplitude: amp,
                },
            };
            deposit(&p, spec.seed)?
        }
        Prep::Dla => grow(
            &DlaParams {
                radii: cfg.radii(),
                ..DlaParams::new(cfg.n)
            },
            spec.seed,
        )?,
    })
}

/// Prepare the sample of run `spec` and compact it (the part of a run before kneading).
pub(super) fn prepare_run(
    cfg: &Config,
    spec: &RunSpec,
    settings: &KneadSettings,
    physics: KneadPhysics,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(World, Prepared)> {
    let t0 = std::time::Instant::now();
    let sample = raw_sample(cfg, spec).map_err(|e| ExperimentError::Preparation {
        id: spec.id(),
        source: Box::new(e),
    })?;
    let compaction = CompactionSettings {
        mode: match spec.prep {
            Prep::Ballistic => Compaction::Uniaxial,
            Prep::Dla => Compaction::Biaxial,
        },
        nu: spec.nu,
        // The compaction's own step and solver: a numerical-error reference kneads with others
        // (`knead_dt`, `knead_solver`, `knead_tol`) from the same compacted state.
        dt: cfg.dt,
        every: cfg.every,
        solver: cfg.solver_spec()?,
        physics,
        period: settings.signal.period(),
    };
    let mut last = 0u64;
    let Compacted { world, output, .. } = compact_sample(&sample, &compaction, |s| {
        progress(s - last);
        last = s;
    })
    .map_err(|source| ExperimentError::Compaction {
        id: spec.id(),
        source,
    })?;
    let prepared = Prepared {
        nu_initial: sample.volume_fraction(),
        compaction_rows: output.rows,
        compaction_time: output.duration,
        compaction_counts: output.counts,
        compacted: Frame::of_world(&world),
        prepare_s: t0.elapsed().as_secs_f64(),
    };
    Ok((world, prepared))
}
