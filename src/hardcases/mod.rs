//! # Hard cases: a numerical-stability suite every solver runs, with honest verdicts
//!
//! A *case* is a TOML file in `hardcases/` (format: `hardcases/README.md`): a scene written with
//! the keys of [`crate::scene`] (or built by a [`generators`] kind for large scenes), one or
//! more physical *checks* — a measured quantity, a target (a number, the analytic value, or the
//! same quantity on a reference run) and a tolerance — and `[small]` / `[full]` sizes. Each
//! case runs with each solver ([`runner::run_case`]); a failed check, a run that ends early
//! (solver error, NaN, divergence, time budget) or a missing measurement is a failing result,
//! reported as such ([`report`]), never an error of the program.
//!
//! - [`case`]: loading, size and variant merges, check specifications;
//! - [`generators`]: column, pyramid, heavy disc on a bed, confined packing, tilted-floor disc,
//!   hanging cohesive chain, DLA arm (with its statically determinate load limit),
//!   overlapping lattice;
//! - [`runner`]: building the world, stepping, sampling and judging checks, statistics;
//!   [`setup`]: why a run cannot start or a check has no target;
//! - [`report`]: `hardcases.csv` and `hardcases.md`;
//! - [`parts`]: `hardcases.toml`, the results of a suite or of part of it (`--runs a..b`), and
//!   the merge of parts into the whole suite's report (`kneader aggregate`).
//!
//! The suite's run list is every case with every solver, cases outer: run `i` is case `i / S`
//! with solver `i % S` ([`run_one`]); `kneader hardcases` runs a range of it, one run after the
//! other, through the batch driver ([`crate::experiment::batch`]).

pub mod case;
pub mod generators;
pub mod parts;
pub mod report;
pub mod runner;
pub mod setup;

pub use case::{CaseError, CaseInstance, Size, load_case};
pub use runner::{CaseResult, run_case, run_case_recording};

use ccp_solvers::SolverSpec;
use std::path::Path;

/// Whether `--only` (`only`; empty: every case) selects the case `name` (`case` or
/// `case/variant`): by its whole name or, for all its variants, by the case's.
pub fn selects(only: &[String], name: &str) -> bool {
    let base = name.split('/').next().unwrap_or(name);
    only.is_empty() || only.iter().any(|o| o == name || o == base)
}

/// Load every case file of `dir` (sorted by file name) for `size`; `only` keeps the cases
/// whose name (or name before `/`) is listed.
pub fn load_dir(dir: &Path, size: Size, only: &[String]) -> Result<Vec<CaseInstance>, CaseError> {
    let mut out = Vec::new();
    for f in case::case_files(dir)? {
        for c in load_case(&f, size)? {
            if selects(only, &c.name) {
                out.push(c);
            }
        }
    }
    Ok(out)
}

/// Run `i` of the suite's run list (case `i / S` with solver `i % S`, S the number of
/// solvers), with wall-time budget `budget` seconds per run.
pub fn run_one(
    cases: &[CaseInstance],
    solvers: &[SolverSpec],
    budget: Option<f64>,
    i: usize,
) -> CaseResult {
    run_case(
        &cases[i / solvers.len()],
        &solvers[i % solvers.len()],
        budget,
    )
}
