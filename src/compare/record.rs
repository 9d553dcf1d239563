//! Recording the step problems of a run (issue 3 item 3, issue 6).
//!
//! Before step `n` (1-based: `n = steps_done + 1`) with `n mod K = 0`, the recorder asks the
//! world for the CCP that step will solve ([`World::next_problem`]: free velocities, detection
//! with warm start, assembly — the same code path as [`World::step`], on a clone) and writes
//!
//! - `step_NNNNNNNN.ccp`: the problem in the native `kneader-ccp` format with `meta step n`,
//!   `meta t` (time at the start of the step), `meta dt`, `meta source`, and
//!   `meta warm_start step_NNNNNNNN.warm.csv` naming the sidecar;
//! - `step_NNNNNNNN.warm.csv`: `contact,r_n,r_t,r_r`, the impulses the engine hands the solver
//!   as its starting point (last step's solved impulses of persisting contacts, 0 for new ones),
//!   at full precision (shortest round-trip form), one line per contact in CCP order;
//! - `index.csv` (on [`Recorder::finish`]): `file,step,t,dt,contacts,rows,warm_file,source`.
//!
//! With the warm start on file, a solver's warm and cold behaviour can be compared on exactly
//! the problems the engine solved, without re-running physics.

use super::error::{CompareError, Result};
use crate::engine::world::World;
use ccp_solvers::Ccp;
use ccp_solvers::io::{Meta, read_problem_file, write_native_file};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Header of `index.csv`.
pub const INDEX_HEADER: &str = "file,step,t,dt,contacts,rows,warm_file,source";

/// One recorded problem (a row of `index.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct IndexRow {
    /// Problem file name (relative to the directory).
    pub file: String,
    /// Step index.
    pub step: u64,
    /// Time at the start of the step.
    pub t: f64,
    /// Time step.
    pub dt: f64,
    /// Contacts.
    pub contacts: usize,
    /// Rows (unknowns).
    pub rows: usize,
    /// Warm-start sidecar file name.
    pub warm_file: String,
}

/// Writes every K-th step problem of a run into a directory.
pub struct Recorder {
    dir: PathBuf,
    every: u64,
    source: String,
    rows: Vec<IndexRow>,
}

impl Recorder {
    /// Record into `dir` (must exist) every `every`-th step; `source` names the run (one line).
    pub fn new(dir: &Path, every: u64, source: &str) -> Result<Recorder> {
        if every == 0 {
            return Err(CompareError::Every);
        }
        Ok(Recorder {
            dir: dir.to_path_buf(),
            every,
            source: source.replace(['\n', '\r', ','], " "),
            rows: Vec::new(),
        })
    }

    /// Call before each `world.step(..)`: records the coming step's problem when its index is a
    /// multiple of `every` and it has at least one contact. Returns the recorded problem and
    /// its warm start (for checks), or `None`.
    pub fn before_step(&mut self, world: &World) -> Result<Option<(Ccp, Vec<[f64; 3]>)>> {
        if !(world.steps_done + 1).is_multiple_of(self.every) {
            return Ok(None);
        }
        match capture(world) {
            Some(c) => self.write(c).map(Some),
            None => Ok(None),
        }
    }

    /// Write a captured problem (whatever `every` says): `step_NNNNNNNN.ccp` and its warm
    /// start. Returns the problem and the warm start.
    pub fn write(&mut self, c: Captured) -> Result<(Ccp, Vec<[f64; 3]>)> {
        let n = c.step;
        let stem = format!("step_{n:08}");
        let file = format!("{stem}.ccp");
        let warm_file = format!("{stem}.warm.csv");
        let meta = Meta {
            step: Some(n),
            t: Some(c.t),
            dt: Some(c.dt),
            source: Some(self.source.clone()),
            extra: vec![("warm_start".into(), warm_file.clone())],
        };
        write_native_file(self.dir.join(&file), &c.ccp, &meta)?;
        write_warm(&self.dir.join(&warm_file), &c.warm)?;
        self.rows.push(IndexRow {
            file,
            step: n,
            t: c.t,
            dt: c.dt,
            contacts: c.ccp.len(),
            rows: c.ccp.row_count(),
            warm_file,
        });
        Ok((c.ccp, c.warm))
    }

    /// Problems recorded so far.
    pub fn rows(&self) -> &[IndexRow] {
        &self.rows
    }

    /// Write `index.csv`; returns the rows.
    pub fn finish(self) -> Result<Vec<IndexRow>> {
        let mut s = format!("{INDEX_HEADER}\n");
        for r in &self.rows {
            let _ = writeln!(
                s,
                "{},{},{:e},{:e},{},{},{},{}",
                r.file, r.step, r.t, r.dt, r.contacts, r.rows, r.warm_file, self.source
            );
        }
        crate::output::write_atomic(&self.dir.join("index.csv"), s.as_bytes())?;
        Ok(self.rows)
    }
}

/// The problem the coming step of a world will solve first, with its warm start.
#[derive(Clone, Debug)]
pub struct Captured {
    /// Index of that step (1-based).
    pub step: u64,
    /// Time at its start.
    pub t: f64,
    /// Time step.
    pub dt: f64,
    /// The problem.
    pub ccp: Ccp,
    /// The impulses the engine hands the solver as its start, per contact.
    pub warm: Vec<[f64; 3]>,
}

/// Capture the coming step's problem ([`World::next_problem`]); `None` without contacts.
pub fn capture(world: &World) -> Option<Captured> {
    let (ccp, contacts) = world.next_problem();
    if ccp.is_empty() {
        return None;
    }
    Some(Captured {
        step: world.steps_done + 1,
        t: world.time,
        dt: world.dt,
        ccp,
        warm: contacts.iter().map(|c| c.impulse).collect(),
    })
}

/// Write a warm-start sidecar `contact,r_n,r_t,r_r` (format: [`ccp_solvers::io::warm`]),
/// atomically.
pub fn write_warm(path: &Path, r: &[[f64; 3]]) -> Result<()> {
    crate::output::write_atomic(path, ccp_solvers::io::format_warm(r).as_bytes())?;
    Ok(())
}

/// Read a warm-start sidecar written by [`write_warm`]; `n` is the number of contacts expected.
pub fn read_warm(path: &Path, n: usize) -> Result<Vec<[f64; 3]>> {
    Ok(ccp_solvers::io::read_warm(path, n)?)
}

/// The warm start that the problem file at `problem` names (`meta warm_start FILE`, a sidecar
/// beside it), read for `n` contacts; `None` if it names none.
pub fn recorded_warm(problem: &Path, meta: &Meta, n: usize) -> Result<Option<Vec<[f64; 3]>>> {
    match meta.extra.iter().find(|(k, _)| k == "warm_start") {
        Some((_, f)) => {
            let dir = problem.parent().unwrap_or(Path::new("."));
            Ok(Some(read_warm(&dir.join(f), n)?))
        }
        None => Ok(None),
    }
}

/// A problem loaded for comparison.
#[derive(Clone, Debug)]
pub struct Recorded {
    /// Name (file stem).
    pub name: String,
    /// Path of the problem file.
    pub path: PathBuf,
    /// The problem.
    pub ccp: Ccp,
    /// Its metadata.
    pub meta: Meta,
    /// The engine's warm start, if recorded.
    pub warm: Option<Vec<[f64; 3]>>,
}

/// Load the problems of a directory: the files listed in `index.csv` if there is one, else
/// every `*.ccp` and `*.dat` file, in name order. A `meta warm_start FILE` entry loads that
/// sidecar. An empty directory is an error.
pub fn load_dir(dir: &Path) -> Result<Vec<Recorded>> {
    if !dir.is_dir() {
        return Err(CompareError::NotADirectory {
            path: dir.to_path_buf(),
        });
    }
    let index = dir.join("index.csv");
    let files: Vec<PathBuf> = if index.is_file() {
        let text = std::fs::read_to_string(&index).map_err(|source| CompareError::Read {
            path: index.clone(),
            source,
        })?;
        let mut lines = text.lines();
        match lines.next() {
            Some(h) if h.starts_with("file,") => {}
            _ => return Err(CompareError::IndexHeader { path: index }),
        }
        lines
            .filter(|l| !l.trim().is_empty())
            .map(|l| dir.join(l.split(',').next().unwrap_or("")))
            .collect()
    } else {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|source| CompareError::List {
                path: dir.to_path_buf(),
                source,
            })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                matches!(
                    p.extension().and_then(|e| e.to_str()),
                    Some("ccp") | Some("dat")
                )
            })
            .collect();
        v.sort();
        v
    };
    if files.is_empty() {
        return Err(CompareError::NoProblems {
            path: dir.to_path_buf(),
        });
    }
    let mut out = Vec::with_capacity(files.len());
    for path in files {
        let (ccp, meta, _) = read_problem_file(&path, None)?;
        let warm = recorded_warm(&path, &meta, ccp.len())?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        out.push(Recorded {
            name,
            path,
            ccp,
            meta,
            warm,
        });
    }
    Ok(out)
}
