//! # The kneading experiment (paper §3, Figs. 2–5)
//!
//! An experiment is a list of independent **runs**: for every volume fraction ν of the
//! configuration, both preparations (type 1: ballistic deposit + uniaxial compaction; type 2:
//! DLA cluster + biaxial compaction), `R` repetitions each with their own seed. One run =
//! prepare (seeded) → compact to ν (recorded) → knead `P` periods at constant volume.
//!
//! **Layout** of an experiment directory `DIR`:
//! - `experiment.toml` — the configuration ([`Config`]); a rerun or an aggregation must match it;
//! - `runs/<prep>-nu<ν>-r<k>/` — one finished run, written atomically (it exists complete or not
//!   at all): `run.toml` (identity, seed, counters), `compaction.csv`, `series.csv` (columns
//!   [`crate::knead::COLUMNS`]), `compacted/` and `cycle1/` (state, `contacts.csv` and the
//!   force-chain picture `snapshot.{svg,png}`), with `--vtk-every` `vtk/` and with `--movie`
//!   (run 0 of each preparation) `movie.png` ([`crate::views`]);
//! - after the analysis ([`analysis`]): `curves/*.csv`, `figures/*.{svg,png}`, `summary.md`
//!   (deterministic: computed only from the run files) and `timing.md` (wall times).
//!
//! **Resume and distribution.** Finished runs are skipped, and a run in progress saves a
//! checkpoint every ten minutes from which the next attempt continues it ([`checkpoint`]), so
//! rerunning an interrupted command continues where it stopped; `--runs a..b` computes a
//! subset of the global run list (see [`Config::run_list`]) into the same layout, and [`aggregate`] merges directories. The
//! analysis reads only the run files, whose numbers are written in shortest round-trip form, so
//! a resumed, a distributed and a single-machine experiment give bit-identical results.
//!
//! **Modules**, by the steps of an experiment: [`config`] (the configuration and presets),
//! [`run_list`] (the runs and their seeds), [`sample`] (a run's preparation and compaction),
//! [`run`] (one run: kneading and its folder), [`resume`] (checkpoint use in a run;
//! [`checkpoint`] the file), [`batch`] (the driver), [`analysis`] (curves, figures, summary).

pub mod analysis;
pub mod batch;
pub mod checkpoint;
pub mod config;
pub mod error;
pub mod limit;
mod resume;
pub mod run;
pub mod run_list;
mod sample;

use crate::output::{AtomicDir, write_atomic};
use crate::views::ViewRequest;
use batch::{BatchOptions, Jobs, Outcome};
pub use checkpoint::CheckpointPolicy;
pub use config::{Config, DEFAULT_RADIUS_SPREAD, Preset, UnknownPreset};
pub use error::ExperimentError;
use error::Result;
pub use run::{RunRecord, compute_run, compute_run_with};
pub use run_list::{Prep, RunSpec, parse_runs, run_done};
pub use sample::raw_sample;
use std::path::{Path, PathBuf};

/// Compute the runs `runs` (default: all) of `cfg`'s run list into `dir` (started or resumed
/// with [`open_dir`]; finished runs skipped) with the batch driver ([`batch`]).
pub fn compute_runs(
    cfg: &Config,
    dir: &Path,
    runs: Option<&str>,
    opts: &BatchOptions,
) -> Result<Outcome<RunRecord>> {
    compute_runs_with(
        cfg,
        dir,
        runs,
        opts,
        ViewRequest::default(),
        CheckpointPolicy::default(),
    )
}

/// [`compute_runs`] with the per-step outputs of [`crate::views`] and a checkpoint policy
/// ([`compute_run_with`]).
pub fn compute_runs_with(
    cfg: &Config,
    dir: &Path,
    runs: Option<&str>,
    opts: &BatchOptions,
    views: ViewRequest,
    ckpt: CheckpointPolicy,
) -> Result<Outcome<RunRecord>> {
    open_dir(cfg, dir)?;
    let list = cfg.run_list();
    let range = match runs {
        Some(s) => parse_runs(s, list.len())?,
        None => 0..list.len(),
    };
    let done = |s: &RunSpec| run_done(dir, s);
    let todo = list[range.clone()].iter().filter(|s| !done(s)).count();
    eprintln!(
        "kneader experiment: preset {}, {} runs in the list, computing {} of runs {}..{} ({} already done) with I_c = {:e}, dt = {:e}, tol = {:e}",
        cfg.preset,
        list.len(),
        todo,
        range.start,
        range.end,
        range.len() - todo,
        cfg.ic,
        cfg.dt,
        cfg.tol
    );
    if cfg.kneads_differently() {
        eprintln!(
            "kneader experiment: kneading with other numerics than the compaction: dt = {:e}, solver {}, tol = {:e}",
            cfg.knead_dt_requested(),
            cfg.knead_solver_spec()
                .map_or_else(|e| e.to_string(), |s| s.label()),
            cfg.knead_tol.unwrap_or(cfg.tol)
        );
    }
    let jobs = Jobs {
        list: &list,
        range,
        done: &done,
        name: &RunSpec::id,
        units: &|s| cfg.knead_steps(s),
        unit_name: "steps",
    };
    Ok(batch::run(&jobs, opts, |spec, p| {
        // The whole cause chain, as the binary prints it.
        compute_run_with(cfg, spec, dir, &|k| p.advance(k), views, ckpt)
            .map_err(|e| error::chain(&e))
    })?)
}

/// Start or resume an experiment in `dir`: write or check `experiment.toml`. An experiment
/// that differs only in having more repetitions (`runs`) extends the one in `dir`: a run's seed
/// depends on its preparation, ν and index alone ([`Config::run_list`]), so the finished runs
/// are runs of the larger experiment too and are kept.
pub fn open_dir(cfg: &Config, dir: &Path) -> Result<()> {
    cfg.validate()?;
    let p = dir.join("experiment.toml");
    if p.exists() {
        let old = Config::read(dir)?;
        let d = old.differences(cfg);
        let extends = cfg.runs > old.runs
            && Config {
                runs: old.runs,
                ..cfg.clone()
            }
            .differences(&old)
            .is_empty();
        if extends {
            eprintln!(
                "kneader experiment: {}: extending from {} to {} repetitions (finished runs kept)",
                dir.display(),
                old.runs,
                cfg.runs
            );
            write_atomic(&p, cfg.to_toml().as_bytes())?;
        } else if !d.is_empty() {
            return Err(ExperimentError::OtherSettings {
                dir: dir.to_path_buf(),
                differences: d.join("; "),
            });
        }
    } else {
        std::fs::create_dir_all(dir).map_err(|source| ExperimentError::CreateDir {
            path: dir.to_path_buf(),
            source,
        })?;
        write_atomic(&p, cfg.to_toml().as_bytes())?;
    }
    Ok(())
}

/// Merge the runs of several experiment directories into `out` (which may be one of them).
/// All must hold the same configuration; a run present in several must have identical
/// `series.csv` and `compaction.csv`. Returns the configuration.
pub fn aggregate(sources: &[PathBuf], out: &Path) -> Result<Config> {
    aggregate_with(sources, out, false)
}

/// [`aggregate`], copying whole run trees, or with `records` only each run's record: the files
/// the report is rebuilt from ([`RECORD_FILES`], the series gzip-compressed) and, for run 0 of
/// each (ν, preparation), the two PNG snapshots of fig. 2. A record folder is an experiment folder
/// that `aggregate` and `experiment` read like any other; it is what a long study commits.
pub fn aggregate_with(sources: &[PathBuf], out: &Path, records: bool) -> Result<Config> {
    if sources.is_empty() {
        return Err(ExperimentError::NoExperiment);
    }
    let cfg = Config::read(&sources[0])?;
    for s in &sources[1..] {
        let c = Config::read(s)?;
        let d = cfg.differences(&c);
        if !d.is_empty() {
            return Err(ExperimentError::DifferentExperiments {
                first: sources[0].clone(),
                other: s.clone(),
                differences: d.join("; "),
            });
        }
    }
    open_dir(&cfg, out)?;
    let out_canon = out.canonicalize().ok();
    for s in sources {
        if s.canonicalize().ok() == out_canon {
            continue;
        }
        for spec in cfg.run_list() {
            if !run_done(s, &spec) {
                continue;
            }
            let src = s.join("runs").join(spec.id());
            let dst = out.join("runs").join(spec.id());
            if run_done(out, &spec) {
                for f in ["series.csv", "compaction.csv"] {
                    let (a, b) = (
                        analysis::read_series_text(&src, f)?.1,
                        analysis::read_series_text(&dst, f)?.1,
                    );
                    if a != b {
                        return Err(ExperimentError::RunDiffers {
                            id: spec.id(),
                            source_dir: s.clone(),
                            out: out.to_path_buf(),
                            file: f,
                        });
                    }
                }
                continue;
            }
            let tmp = AtomicDir::create(&dst)?;
            if records {
                copy_record(&src, tmp.path(), spec.k == 0)?;
            } else {
                copy_tree(&src, tmp.path())?;
            }
            tmp.commit()?;
        }
    }
    Ok(cfg)
}

/// The files of a run record: the run's record and its two series (gzip-compressed).
pub const RECORD_FILES: [&str; 3] = ["run.toml", "series.csv", "compaction.csv"];

/// The snapshots of fig. 2 kept in the record of run 0 (the PNGs: at N = 1000 the SVGs would add
/// another third of a megabyte a run).
const RECORD_SNAPSHOTS: [&str; 2] = ["compacted/snapshot.png", "cycle1/snapshot.png"];

/// Copy the record of the finished run in `src` to `dst`: `run.toml` as it is, the series as
/// `.gz` (compressed here, or copied if `src` is a record itself), with `snapshots` the fig. 2
/// snapshots that exist.
fn copy_record(src: &Path, dst: &Path, snapshots: bool) -> Result<()> {
    let copy = |from: PathBuf, to: PathBuf| -> Result<()> {
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::copy(&from, &to).map_err(|source| ExperimentError::Copy { path: from, source })?;
        Ok(())
    };
    copy(src.join("run.toml"), dst.join("run.toml"))?;
    for f in &RECORD_FILES[1..] {
        let gz = format!("{f}.gz");
        if src.join(&gz).is_file() && !src.join(f).is_file() {
            copy(src.join(&gz), dst.join(&gz))?;
            continue;
        }
        let (_, text) = analysis::read_series_text(src, f)?;
        // Level 9 and gzip's header without a time stamp: the same run gives the same bytes.
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
        std::io::Write::write_all(&mut enc, text.as_bytes())?;
        crate::output::write_atomic(&dst.join(&gz), &enc.finish()?)?;
    }
    if snapshots {
        for f in RECORD_SNAPSHOTS {
            if src.join(f).is_file() {
                copy(src.join(f), dst.join(f))?;
            }
        }
    }
    Ok(())
}

fn copy_tree(src: &Path, dst: &Path) -> Result<()> {
    let mut entries: Vec<_> = std::fs::read_dir(src)
        .map_err(|source| ExperimentError::ReadDir {
            path: src.to_path_buf(),
            source,
        })?
        .collect::<std::result::Result<_, _>>()?;
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let to = dst.join(e.file_name());
        if e.file_type()?.is_dir() {
            std::fs::create_dir_all(&to)?;
            copy_tree(&e.path(), &to)?;
        } else {
            std::fs::copy(e.path(), &to).map_err(|source| ExperimentError::Copy {
                path: e.path(),
                source,
            })?;
        }
    }
    Ok(())
}
