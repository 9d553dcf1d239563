//! # Periodic kneading at constant volume (paper §3)
//!
//! A prepared sample (discs in a box) is sheared at constant area with `ε̇_x = −ε̇_y = ±1`,
//! switching at `ε_x = ±A` (natural strain w.r.t. the square of the same area), period `T = 4A`:
//!
//! - [`signal`]: the triangle-wave strain signal and the strain measures;
//! - [`physics`]: the paper's material, the rate number `I_c = ε̇ √(m r/F_c)` and the mapping of
//!   the paper's `F_c = 1e22` to a resolvable rate number;
//! - [`run`]: the time grid, the wall kinematics (exact positions, consistent velocities) and
//!   the stepping loops of kneading and compaction;
//! - [`drive`]: the one wall-driven step they (and kneading segments) share, and its counters;
//! - [`observe`]: block-averaged observables (wall stresses, Love–Weber tensor, coordination,
//!   fabric, solver statistics) and the `series.csv` format;
//! - [`state`]: `state.csv` / `box.csv` reading and writing.
//!
//! Stresses are reported reduced, `σ·r/F_c` (compressive positive).

pub mod drive;
pub mod frame;
pub mod guard;
pub mod observe;
pub mod physics;
pub mod run;
pub mod signal;
pub mod state;
pub mod strut;

/// Default NSGS tolerance of kneading runs (max-norm exact residual; tolerance study and plateau
/// study in `notes/kneading.md` §2).
pub const DEFAULT_TOL: f64 = 1e-4;
/// Default time step (units 1/|ε̇|, i.e. strain per step).
pub const DEFAULT_DT: f64 = 4e-4;
/// Default steps per sample row.
pub const DEFAULT_EVERY: usize = 10;
/// Deepest disc overlap / wall protrusion `kneader knead` accepts in an initial state by default
/// (units of r; `--max-overlap`): states written after contact-dynamics steps carry overlaps of
/// the order of the solver tolerance.
pub const DEFAULT_START_OVERLAP: f64 = 1e-2;
/// Default NSGS focus sweeps per full sweep (`ccp_solvers::nsgs` module docs): same stopping
/// criterion, about 2× less CPU per kneading step at N = 1000 (`notes/nsgs.md`).
pub const DEFAULT_FOCUS: usize = 3;

/// The paper's amplitude for a volume fraction near 0.42 (0.36) or 0.63 (0.16), within 0.02.
pub fn paper_amplitude_near(nu: f64) -> Option<f64> {
    [(0.42, 0.36), (0.63, 0.16)]
        .into_iter()
        .find(|(n, _)| (nu - n).abs() <= 0.02)
        .map(|(_, a)| a)
}

pub use observe::{COLUMNS, SampleRow};
pub use physics::{CohesionMapping, DEFAULT_IC, KneadPhysics, map_cohesion};
pub use run::{
    Compacted, Compaction, CompactionOutput, CompactionSettings, GuardSettings, KneadError,
    KneadOutput, KneadProgress, KneadSettings, compact, compact_sample, knead, knead_observed,
    knead_resumable, steps_per_period,
};
pub use signal::{KneadSignal, SignalError, StrainMeasure};
pub use state::State;
