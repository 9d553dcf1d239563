//! Reading a finished experiment's run files into [`Group`]s.
//!
//! Per run, `runs/<id>/run.toml` (the [`RunRecord`]), `series.csv` (the kneading samples) and
//! `compaction.csv` (the compaction samples) are read, or their gzip-compressed `.gz` copies in
//! a run record (`kneader aggregate --records`); the CSV files are parsed by
//! [`parse_series`] (by column name, version-checked header). The runs of one (ν, preparation) must
//! share the time grid (same number of samples, same first block).
//!
//! - **Block index of the first sample.** The first row of `series.csv` may be a partial block;
//!   with `t` its centre time and `steps_0` its steps, its end is
//!   `t_end = t + ½ steps_0 · K h / K'` with `K'` the longest block of the series (a full
//!   block), and `j0 = round(t_end / (K h)) − 1`.
//! - **Blocks per period** `M = S / K` (S the steps per period of the ν, K = `every`), block
//!   duration `K h`, period `T` from the kneading signal.
//! - **Smoothing window** `w = max(1, round(0.05 M))`, made odd by adding 1 if even.

use super::group::{Group, RunData};
use crate::experiment::error::{ExperimentError, Result};
use crate::experiment::{Config, Prep, RunRecord, RunSpec, run_done};
use crate::knead::observe::{SampleRow, parse_series};
use std::path::Path;

/// Load every run of the configuration from `dir` (all must be finished).
pub fn load(cfg: &Config, dir: &Path) -> Result<Vec<Group>> {
    load_with(cfg, dir, false)
}

/// Load the runs of the configuration from `dir`: all of them, or with `partial` the finished
/// ones (at least one per ν and preparation; the report says how many of how many).
pub fn load_with(cfg: &Config, dir: &Path, partial: bool) -> Result<Vec<Group>> {
    load_groups(cfg, dir, partial, false)
}

/// The finished runs of the configuration, leaving out a (ν, preparation) that has none (a
/// numerical-error reference accumulating across sittings, `kneader numerics --partial`).
pub fn load_finished(cfg: &Config, dir: &Path) -> Result<Vec<Group>> {
    load_groups(cfg, dir, true, true)
}

fn load_groups(cfg: &Config, dir: &Path, partial: bool, skip_empty: bool) -> Result<Vec<Group>> {
    let specs = cfg.run_list();
    let missing: Vec<String> = specs
        .iter()
        .filter(|s| !run_done(dir, s))
        .map(|s| s.id())
        .collect();
    if !missing.is_empty() && !partial {
        return Err(ExperimentError::RunsMissing {
            missing: missing.len(),
            total: specs.len(),
            dir: dir.to_path_buf(),
            first: missing[0].clone(),
        });
    }
    let mut groups = Vec::new();
    for &nu in &cfg.nus {
        let settings = cfg.knead_settings(nu)?;
        let period = settings.signal.period();
        let h = settings.dt();
        let block = settings.every as f64 * h;
        let m = settings.steps_per_period / settings.every;
        for prep in Prep::ALL {
            let mut runs = Vec::new();
            for spec in specs.iter().filter(|s| s.nu == nu && s.prep == prep) {
                if run_done(dir, spec) {
                    runs.push(load_run(dir, spec, block)?);
                }
            }
            if runs.is_empty() && skip_empty {
                continue;
            }
            if runs.is_empty() {
                return Err(ExperimentError::GroupMissing {
                    nu,
                    prep: prep.as_str(),
                    dir: dir.to_path_buf(),
                });
            }
            let (n0, j0) = (runs[0].rows.len(), runs[0].j0);
            if let Some(r) = runs.iter().find(|r| r.rows.len() != n0 || r.j0 != j0) {
                return Err(ExperimentError::TimeGrid {
                    run: r.record.id.clone(),
                    first: runs[0].record.id.clone(),
                });
            }
            let window = {
                let w = (0.05 * m as f64).round().max(1.0) as usize;
                if w.is_multiple_of(2) { w + 1 } else { w }
            };
            groups.push(Group {
                nu,
                prep,
                runs,
                m,
                period,
                block,
                window,
            });
        }
    }
    Ok(groups)
}

fn load_run(dir: &Path, spec: &RunSpec, block: f64) -> Result<RunData> {
    let d = dir.join("runs").join(spec.id());
    let read = |f: &str| -> Result<Vec<SampleRow>> {
        let (p, s) = read_series_text(&d, f)?;
        parse_series(&s).map_err(|reason| ExperimentError::Series { path: p, reason })
    };
    let rt_path = d.join("run.toml");
    let rt = std::fs::read_to_string(&rt_path).map_err(|source| ExperimentError::Read {
        path: rt_path.clone(),
        source,
    })?;
    let record: RunRecord = toml::from_str(&rt).map_err(|source| ExperimentError::RunRecord {
        path: rt_path.clone(),
        source,
    })?;
    let rows = read("series.csv")?;
    let compaction = read("compaction.csv")?;
    if rows.is_empty() {
        return Err(ExperimentError::NoRows {
            path: d.join("series.csv"),
        });
    }
    let r0 = &rows[0];
    // Block index from the end of the first block.
    let t_end = r0.t + 0.5 * r0.steps as f64 * (block / spec_every(&rows));
    let j0 = (t_end / block).round() as i64 - 1;
    Ok(RunData {
        record,
        rows,
        compaction,
        j0,
    })
}

/// The text of the series file `name` of run folder `d`: `name` itself, or the gzip-compressed
/// `name.gz` of a run record (`kneader aggregate --records`). Returns the path read.
pub fn read_series_text(d: &Path, name: &str) -> Result<(std::path::PathBuf, String)> {
    let plain = d.join(name);
    if plain.is_file() {
        let s = std::fs::read_to_string(&plain).map_err(|source| ExperimentError::Read {
            path: plain.clone(),
            source,
        })?;
        return Ok((plain, s));
    }
    let gz = d.join(format!("{name}.gz"));
    let bytes = std::fs::read(&gz).map_err(|source| ExperimentError::Read {
        path: plain.clone(),
        source,
    })?;
    let mut s = String::new();
    std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(&bytes[..]), &mut s).map_err(
        |source| ExperimentError::Read {
            path: gz.clone(),
            source,
        },
    )?;
    Ok((gz, s))
}

/// Steps of a full block (the most frequent block length).
fn spec_every(rows: &[SampleRow]) -> f64 {
    rows.iter().map(|r| r.steps).max().unwrap_or(1) as f64
}
