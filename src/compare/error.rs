//! What can go wrong comparing solvers: reading and writing recorded problems and warm starts,
//! naming solver variants, kneading a segment, calling Siconos, plotting.
//!
//! Every message is the one the binary prints (the cause chain joined with ": ", `src/main.rs`):
//! a variant that adds context wraps the underlying error as its source; errors passed through
//! unchanged are `transparent`.

use crate::engine::world::StepError;
use crate::knead::SignalError;
use crate::knead::run::KneadError;
use crate::knead::state::StateError;
use crate::limits::LimitError;
use crate::output::OutputError;
use ccp_solvers::io::IoError;
use ccp_solvers::{SettingsError, SolveError, UnknownSolver};
use std::io;
use std::path::PathBuf;
use thiserror::Error;

/// An error of [`crate::compare`].
#[derive(Debug, Error)]
pub enum CompareError {
    // ---- recording and loading problems ([`super::record`]) ----
    /// `--every 0`.
    #[error("--every must be at least 1 step")]
    Every,
    /// A problem file or its warm-start sidecar could not be read or written (the solver
    /// crate's reader / writer; the message names the file).
    #[error(transparent)]
    Problem(#[from] IoError),
    /// An output file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A file could not be read.
    #[error("cannot read {}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// A directory could not be listed.
    #[error("cannot list {}", .path.display())]
    List {
        /// The directory.
        path: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// `--problems` is not a directory.
    #[error("--problems {}: not a directory", .path.display())]
    NotADirectory {
        /// The path given.
        path: PathBuf,
    },
    /// An `index.csv` without its header.
    #[error("{}: first line is not a header starting with 'file,'", .path.display())]
    IndexHeader {
        /// The index file.
        path: PathBuf,
    },
    /// A problem directory with no problem in it.
    #[error("--problems {}: no problem files (index.csv, *.ccp or *.dat)", .path.display())]
    NoProblems {
        /// The directory.
        path: PathBuf,
    },

    // ---- solver variants ([`super::variants`]) ----
    /// A solver name that is not in the registry.
    #[error(transparent)]
    UnknownSolver(#[from] UnknownSolver),
    /// A variant with an invalid setting (the reason is part of the message, as before).
    #[error("solver variant '{name}': {reason}")]
    Variant {
        /// The variant name (trimmed).
        name: String,
        /// The invalid setting.
        reason: SettingsError,
    },
    /// `--solvers` names nothing.
    #[error("--solvers: empty list")]
    EmptyList,
    /// A solver could not be built from its settings.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// In `--solvers`.
    #[error("--solvers")]
    Solvers(#[source] Box<CompareError>),

    // ---- the kneading study ([`super::kneading`]) ----
    /// A `VARIANT:TOL` option (`--reference`, `--scaling-solvers`) without a `:`.
    #[error("{option}: '{given}' is not VARIANT:TOL (e.g. clarabel:1e-9)")]
    ReferenceFormat {
        /// The option.
        option: &'static str,
        /// The value given.
        given: String,
    },
    /// A `VARIANT:TOL` option with a bad tolerance.
    #[error("{option}: tolerance '{given}' is not a positive number")]
    ReferenceTol {
        /// The option.
        option: &'static str,
        /// The tolerance as given.
        given: String,
    },
    /// In a `VARIANT:TOL` option: the variant.
    #[error("{0}")]
    Reference(&'static str, #[source] Box<CompareError>),
    /// `--scaling-solvers` is empty.
    #[error("--scaling-solvers: empty list")]
    ScalingSolversEmpty,
    /// The prepared state of `--kneading` could not be read.
    #[error("--kneading {}", .path.display())]
    KneadingState {
        /// The state directory.
        path: PathBuf,
        /// The reason.
        #[source]
        source: StateError,
    },
    /// The prepared state of `--init` could not be read.
    #[error("--init {}", .path.display())]
    InitState {
        /// The state directory.
        path: PathBuf,
        /// The reason.
        #[source]
        source: StateError,
    },
    /// `--wall-stiffness` makes the physics invalid.
    #[error("--wall-stiffness: {0}")]
    WallStiffness(crate::knead::physics::PhysicsError),
    /// A world without a box (volume fraction undefined).
    #[error("the world has no box")]
    WorldNoBox,

    // ---- the kneading segment ([`super::segment`]) ----
    /// No amplitude given and none in the paper for this volume fraction.
    #[error(
        "no paper amplitude for volume fraction {nu:.4} (paper: 0.42 -> 0.36, 0.63 -> 0.16); give --amplitude"
    )]
    NoAmplitude {
        /// The state's volume fraction.
        nu: f64,
    },
    /// `--ic` makes the physics invalid.
    #[error("--ic: {0}")]
    Ic(crate::knead::physics::PhysicsError),
    /// `--steps 0`.
    #[error("--steps must be at least 1")]
    Steps,
    /// A size limit.
    #[error(transparent)]
    Limit(#[from] LimitError),
    /// An invalid amplitude.
    #[error("--amplitude")]
    Amplitude(#[source] SignalError),
    /// A time step off the kneading grid.
    #[error("--dt: {0}")]
    Dt(crate::knead::run::StepsPerPeriodError),
    /// The state to knead has no box.
    #[error("the initial state has no box")]
    StateNoBox,
    /// The box does not fit the kneading signal.
    #[error(transparent)]
    Knead(#[from] KneadError),
    /// `--skip` + `--steps` overflows the step counter.
    #[error("--skip {skip} + --steps {steps}: too many steps")]
    TooManySteps {
        /// `--skip`.
        skip: u64,
        /// `--steps`.
        steps: u64,
    },
    /// A step failed.
    #[error(transparent)]
    Step(#[from] StepError),
    /// No box stress (the world lost its box).
    #[error("box")]
    BoxStress,

    // ---- whole periods ([`super::periods`]) ----
    /// `--periods 0`.
    #[error("--periods must be at least 1")]
    Periods,
    /// A bad `--overlap-budget`.
    #[error("--overlap-budget {0} must be finite and > 0 (units of r)")]
    OverlapBudget(f64),
    /// `--wall-stiffness`, `--wall-yield` or `--cohesion-rule` make the physics invalid.
    #[error("--wall-stiffness/--wall-yield: {0}")]
    PeriodsPhysics(crate::knead::physics::PhysicsError),
    /// The prepared state of `--kneading` is not a world to knead (overlaps beyond knead's
    /// start tolerance).
    #[error("--kneading {}", .path.display())]
    PeriodsWorld {
        /// The state directory.
        path: PathBuf,
        /// The reason.
        #[source]
        source: crate::engine::world::WorldError,
    },
    /// The output directory cannot take this study.
    #[error("--out {}: {what}", .path.display())]
    PeriodsOut {
        /// The directory.
        path: PathBuf,
        /// Why not.
        what: &'static str,
    },
    /// A `periods.csv` of an earlier run that does not read.
    #[error("{}: {what}", .path.display())]
    PeriodsFile {
        /// The file.
        path: PathBuf,
        /// What is wrong (row, column).
        what: String,
    },

    // ---- scaling ([`super::scaling`]) ----
    /// Lines of a child's scaling rows that do not parse.
    #[error("scaling rows")]
    ScalingRows(#[source] csv::Error),
    /// A solve failed.
    #[error(transparent)]
    Solve(#[from] SolveError),

    // ---- Siconos ([`super::siconos`]) ----
    /// A program could not be started.
    #[error("cannot run {}", .program.display())]
    Run {
        /// The program.
        program: PathBuf,
        /// The reason.
        #[source]
        source: io::Error,
    },
    /// `siconos_solve.py` exited with an error (its last stderr line).
    #[error("siconos_solve.py {} failed: {reason}", .file.display())]
    SiconosFailed {
        /// The problem file.
        file: PathBuf,
        /// The last line of its stderr.
        reason: String,
    },
    /// `siconos_solve.py` printed no data line.
    #[error("siconos_solve.py {}: no data line", .file.display())]
    SiconosNoData {
        /// The problem file.
        file: PathBuf,
    },
    /// `siconos_solve.py` printed a data line that does not read (a column missing or not a
    /// number).
    #[error("siconos_solve.py {}: unexpected line '{line}'", .file.display())]
    SiconosLine {
        /// The problem file.
        file: PathBuf,
        /// The line.
        line: String,
        /// Which column and why.
        #[source]
        source: csv::Error,
    },
    /// A line of a Siconos solution file that does not parse.
    #[error("{}: bad line '{line}'", .path.display())]
    SolutionLine {
        /// The solution file.
        path: PathBuf,
        /// The line.
        line: String,
        /// Which column and why.
        #[source]
        source: csv::Error,
    },
    /// A Siconos solution row outside the problem.
    #[error("{}: contact {contact} row {row} out of range", .path.display())]
    SolutionRange {
        /// The solution file.
        path: PathBuf,
        /// Contact index.
        contact: usize,
        /// Row index.
        row: usize,
    },
    /// A Siconos solution with another number of rows than the problem.
    #[error("{}: {seen} rows, expected {expected}", .path.display())]
    SolutionRows {
        /// The solution file.
        path: PathBuf,
        /// Rows read.
        seen: usize,
        /// Rows expected.
        expected: usize,
    },

    // ---- plots ([`super::plot`]) ----
    /// A work–precision plot without a point to draw.
    #[error("work-precision plot {}: no finite points", .stem.display())]
    NoPoints {
        /// The file stem.
        stem: PathBuf,
    },
    /// A figure could not be drawn (the plotting backend's message).
    #[error("{}: {message}", .path.display())]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// The backend's message (part of the message, not a source).
        message: crate::plot::DrawError,
    },
}

/// Result of [`crate::compare`].
pub type Result<T, E = CompareError> = std::result::Result<T, E>;

pub use crate::errors::chain;
