//! Statistics, verdicts, curves, figures and `summary.md` of a finished experiment.
//!
//! Everything here is computed from the run files only (see the module docs of
//! [`crate::experiment`]), in a fixed order, so the results are bit-identical however the runs
//! were computed. The formulas are in the module docs of each part:
//!
//! - `load.rs`: the run files (`run.toml`, `series.csv`, `compaction.csv`) into [`Group`]s on a
//!   common block grid ([`load()`]);
//! - `group.rs`: the grid, smoothing, ensemble, period patterns and the removal of strut-step
//!   samples ([`Group`], [`RunData`]);
//! - `stats.rs`: running mean, mean and standard error, RMS, periodic resampling ([`smooth`],
//!   [`mean_se`]);
//! - `decision.rs`: how a verdict is decided — a statistic, its jackknife standard error and a
//!   margin, read as holds / does not hold / not resolved with the runs that would resolve it
//!   ([`Test`], [`Decision`], [`K_SE`], [`SAME_MARGIN`]);
//! - `verdict.rs`: the verdicts on the paper's claims (a)–(d) ([`Verdict`], [`MIN_RUNS`]);
//! - `numerics.rs`: the numerical error of the verdicts, measured on paired ensembles
//!   against tighter numerics ([`measure`], `kneader numerics`);
//! - `curves.rs`, `figures.rs`: `curves/*.csv` and `figures/*`;
//! - `report.rs`: `summary.md`, `timing.md` and [`analyze`], which writes them all.

mod curves;
mod decision;
mod figures;
mod group;
mod load;
mod numerics;
mod report;
mod stats;
mod verdict;

pub use decision::{Claim, Decision, K_SE, SAME_MARGIN, Scale, Test, all_of, k_against};
pub use group::{Group, RunData};
pub use load::{load, load_with, read_series_text};
pub use numerics::{
    ClaimErrors, NUMERICS_FILE, NumericalErrors, NumericsFile, errors_between, measure,
};
pub use report::{analyze, analyze_with, paper_records_dir, write_paper_quote};
pub use stats::{mean_se, smooth};
pub use verdict::{MIN_RUNS, Verdict, verdicts_of, verdicts_with};

/// ν as written in file names and tags (two decimals).
fn fmt_nu(nu: f64) -> String {
    format!("{nu:.2}")
}
