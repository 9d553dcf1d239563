//! What can go wrong in an experiment: an invalid configuration, a run that fails, an
//! experiment directory that does not match, a run file that cannot be read, a limit study
//! that is incomplete.
//!
//! Every message is the one the binary prints (the cause chain joined with ": ", `src/main.rs`):
//! a variant that adds context wraps the underlying error as its source; errors passed through
//! unchanged are `transparent`; where the cause was always part of the message it stays there
//! (and is not a source, so it is not printed twice).

use super::batch::BatchError;
use crate::knead::SignalError;
use crate::knead::run::KneadError;
use crate::limits::LimitError;
use crate::output::OutputError;
use crate::plot::PlotError;
use crate::prepare::PrepareError;
use crate::views::ViewError;
use ccp_solvers::SettingsError;
use std::io;
use std::path::PathBuf;
use thiserror::Error;

/// An error of [`crate::experiment`].
#[derive(Debug, Error)]
pub enum ExperimentError {
    /// A bad `guard_fallback` (`--guard-fallback`).
    #[error(transparent)]
    Fallback(crate::knead::guard::FallbackError),
    /// A fallback without the guard.
    #[error("--guard-fallback needs the guard: --guard-levels must be at least 1")]
    FallbackWithoutGuard,
    /// A numerical-error measurement that cannot be made (why).
    #[error("kneader numerics: {0}")]
    Numerics(String),
    /// The kneading solver does not parse.
    #[error("--knead-solver {name}: {reason}")]
    KneadSolver {
        /// The name given.
        name: String,
        /// Why it does not parse.
        reason: String,
    },
    /// A kneading step that does not divide the sample block.
    #[error(
        "--knead-dt {knead_dt:e}: must be positive, at most dt = {dt:e}, and divide a sample block of {every} steps of dt into whole steps (every * dt / knead-dt an integer)"
    )]
    KneadDt {
        /// Kneading step requested.
        knead_dt: f64,
        /// Compaction step.
        dt: f64,
        /// Steps of dt per sample row.
        every: usize,
    },
    // ---- the configuration ([`super::Config`]) ----
    /// Fewer than 2 discs.
    #[error("n = {n} discs: need at least 2")]
    TooFewDiscs {
        /// Discs per sample.
        n: usize,
    },
    /// No volume fraction.
    #[error("no volume fraction given")]
    NoVolumeFraction,
    /// A volume fraction outside (0, 0.9).
    #[error("volume fraction {nu} must be in (0, 0.9)")]
    VolumeFraction {
        /// The volume fraction.
        nu: f64,
    },
    /// A radius spread outside [0, 0.5).
    #[error("radius spread {spread} must be in [0, 0.5)")]
    RadiusSpread {
        /// The spread.
        spread: f64,
    },
    /// A size limit.
    #[error(transparent)]
    Limit(#[from] LimitError),
    /// No run or fewer than 2 periods.
    #[error(
        "need runs >= 1 and periods >= 2 (the first period is the transient), got runs = {runs}, periods = {periods}"
    )]
    RunsPeriods {
        /// Runs per preparation and volume fraction.
        runs: usize,
        /// Periods per run.
        periods: usize,
    },
    /// Invalid physics (the reason).
    #[error("{0}")]
    Physics(crate::knead::physics::PhysicsError),
    /// A time step off the kneading grid (the reason).
    #[error("{0}")]
    StepsPerPeriod(crate::knead::run::StepsPerPeriodError),
    /// A run checkpoint that cannot be written or used ([`super::checkpoint`]).
    #[error("checkpoint {}: {reason}", path.display())]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A run stopped on purpose after writing a checkpoint
    /// ([`super::checkpoint::CheckpointPolicy::interrupt_after`], tests only).
    #[error("run {id} stopped after checkpoint {count} (interrupt_after)")]
    Interrupted {
        /// The run.
        id: String,
        /// Checkpoints written.
        count: usize,
    },
    /// Invalid kneading settings, or a kneading step that failed.
    #[error(transparent)]
    Knead(#[from] KneadError),
    /// No paper amplitude for a volume fraction.
    #[error(
        "no kneading amplitude for volume fraction {nu} (the paper's are 0.36 at 0.42, 0.16 at 0.63)"
    )]
    NoAmplitude {
        /// The volume fraction.
        nu: f64,
    },
    /// An invalid kneading signal.
    #[error(transparent)]
    Signal(#[from] SignalError),
    /// Invalid solver settings (the reason is part of the message).
    #[error("solver: {0}")]
    Solver(SettingsError),
    /// An unknown cohesion rule (the reason is part of the message).
    #[error("cohesion_rule: {0}")]
    CohesionRule(String),

    // ---- experiment directories ([`super::Config::read`], [`super::open_dir`]) ----
    /// A file could not be read.
    #[error("{}: cannot read", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// `experiment.toml` does not parse (the reason, with its line, is part of the message).
    #[error("{}: not an experiment configuration: {reason}", .path.display())]
    ConfigParse {
        /// The file.
        path: PathBuf,
        /// The parser's message with the line.
        reason: String,
    },
    /// `experiment.toml` parses but is not valid.
    #[error("{}: invalid experiment configuration", .path.display())]
    InvalidConfig {
        /// The file.
        path: PathBuf,
        /// The reason.
        #[source]
        source: Box<ExperimentError>,
    },
    /// The output directory holds another experiment.
    #[error("{} holds an experiment with other settings ({differences}); use another --out", .dir.display())]
    OtherSettings {
        /// The directory.
        dir: PathBuf,
        /// The differences, joined with "; ".
        differences: String,
    },
    /// A directory could not be created.
    #[error("cannot create {}", .path.display())]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// `--runs` does not parse or is out of range.
    #[error("--runs '{given}': expected a..b (half-open) or k, with indices below {total}")]
    Runs {
        /// The value given.
        given: String,
        /// Runs in the list.
        total: usize,
    },

    // ---- a run ([`super::compute_run`]) ----
    /// An output file or directory could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A picture, movie or VTK output failed.
    #[error(transparent)]
    View(#[from] ViewError),
    /// A preparation failed.
    #[error(transparent)]
    Prepare(#[from] PrepareError),
    /// The preparation of a run failed.
    #[error("run {id}: preparation")]
    Preparation {
        /// The run.
        id: String,
        /// The reason.
        #[source]
        source: Box<ExperimentError>,
    },
    /// The compaction of a run failed.
    #[error("run {id}: compaction")]
    Compaction {
        /// The run.
        id: String,
        /// The reason.
        #[source]
        source: KneadError,
    },
    /// The kneading of a run failed.
    #[error("run {id}: kneading")]
    Kneading {
        /// The run.
        id: String,
        /// The reason.
        #[source]
        source: KneadError,
    },
    /// The per-step outputs of a run could not be finished.
    #[error("run {id}")]
    RunViews {
        /// The run.
        id: String,
        /// The reason.
        #[source]
        source: ViewError,
    },
    /// The batch could not run.
    #[error(transparent)]
    Batch(#[from] BatchError),
    /// A file operation failed.
    #[error(transparent)]
    Io(#[from] io::Error),

    // ---- aggregation ([`super::aggregate`]) ----
    /// No directory to merge.
    #[error("no experiment directory given")]
    NoExperiment,
    /// Two directories hold different experiments.
    #[error("{} and {} are different experiments ({differences})", .first.display(), .other.display())]
    DifferentExperiments {
        /// The first directory.
        first: PathBuf,
        /// The other one.
        other: PathBuf,
        /// The differences, joined with "; ".
        differences: String,
    },
    /// A run whose files differ between two directories.
    #[error("run {id} differs between {} and {} ({file})", .source_dir.display(), .out.display())]
    RunDiffers {
        /// The run.
        id: String,
        /// The directory merged from.
        source_dir: PathBuf,
        /// The output directory.
        out: PathBuf,
        /// The file that differs.
        file: &'static str,
    },
    /// A directory could not be listed.
    #[error("cannot read {}", .path.display())]
    ReadDir {
        /// The directory.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// A file could not be copied.
    #[error("cannot copy {}", .path.display())]
    Copy {
        /// The file.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },

    // ---- the analysis ([`super::analysis`]) ----
    /// Runs missing in the directory to analyse.
    #[error("{missing} of {total} runs missing in {} (first: {first})", .dir.display())]
    RunsMissing {
        /// Runs missing.
        missing: usize,
        /// Runs in the list.
        total: usize,
        /// The directory.
        dir: PathBuf,
        /// The first run missing.
        first: String,
    },
    /// A partial report needs at least one finished run of every (ν, preparation).
    #[error(
        "{}: no finished run of nu = {nu}, {prep} yet; a partial report needs one of each (compute one with --runs)", .dir.display()
    )]
    GroupMissing {
        /// The volume fraction.
        nu: f64,
        /// The preparation.
        prep: &'static str,
        /// The directory.
        dir: PathBuf,
    },
    /// Runs of one group on different time grids.
    #[error("run {run} has a different time grid than run {first}")]
    TimeGrid {
        /// The run.
        run: String,
        /// The first run of the group.
        first: String,
    },
    /// A series file that does not parse (the reason is part of the message).
    #[error("{}: {reason}", .path.display())]
    Series {
        /// The file.
        path: PathBuf,
        /// The reason (part of the message, not a source, so the message reads the same printed
        /// alone or with its causes).
        reason: crate::knead::observe::SeriesError,
    },
    /// A `run.toml` that does not parse.
    #[error("{}: malformed", .path.display())]
    RunRecord {
        /// The file.
        path: PathBuf,
        /// The reason.
        #[source]
        source: toml::de::Error,
    },
    /// A `series.csv` without rows.
    #[error("{} has no rows", .path.display())]
    NoRows {
        /// The file.
        path: PathBuf,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),

    // ---- the limit study ([`super::limit`]) ----
    /// No study to merge.
    #[error("no limit study given")]
    NoLimitStudy,
    /// Runs of a study still missing after merging.
    #[error(
        "{missing} of {total} runs of the study still missing after merging (first: {first}); compute them with --runs"
    )]
    StudyMissing {
        /// Runs missing.
        missing: usize,
        /// Runs in the study.
        total: usize,
        /// The first missing (`dir/run`).
        first: String,
    },
    /// Runs of a study failed.
    #[error("{count} run(s) failed (rerun to retry): {failures}")]
    RunsFailed {
        /// Runs failed.
        count: usize,
        /// The failures ([`super::batch::Outcome::failures`]).
        failures: String,
    },
}

/// Result of [`crate::experiment`].
pub type Result<T, E = ExperimentError> = std::result::Result<T, E>;

pub use crate::errors::chain;
