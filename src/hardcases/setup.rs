//! Why a case's run cannot start, or a check has no target. These are results, not errors of
//! the program: the message goes into the report (`failure` = "cannot start: …", or a check's
//! note), printed with `Display` alone, so a wrapped error is part of the message and never a
//! `source` (a cause chain would print it twice).

use super::case::CaseError;
use super::generators::GeneratorError;
use crate::engine::world::WorldError;
use crate::scene::SceneError;
use ccp_solvers::SettingsError;
use thiserror::Error;

/// Why a case's run cannot start, or a check cannot be judged.
#[derive(Debug, Error)]
pub enum SetupError {
    /// The scene keys do not make a scene.
    #[error("scene: {0}")]
    Scene(SceneError),
    /// A bad generator section.
    #[error("{0}")]
    Generator(GeneratorError),
    /// The built world is invalid (overlaps the case does not allow, …).
    #[error("{0}")]
    World(WorldError),
    /// No disc at all.
    #[error("the case has no discs")]
    NoDiscs,
    /// A check names a mark the generator did not set.
    #[error("no {what} mark '{name}' (marks: all, {known})")]
    NoMark {
        /// `disc` or `wall`.
        what: &'static str,
        /// The mark.
        name: String,
        /// The marks there are, comma-separated.
        known: String,
    },
    /// A check names a disc or wall index past the end.
    #[error("{what} {index} does not exist ({n} {what}s)")]
    NoSuch {
        /// `disc` or `wall`.
        what: &'static str,
        /// The index.
        index: usize,
        /// How many there are.
        n: usize,
    },
    /// A quantity of one disc or wall on a selection of another size.
    #[error("{quantity} needs exactly one {what}, the selection has {n}")]
    NotOne {
        /// The quantity.
        quantity: &'static str,
        /// `disc` or `wall`.
        what: &'static str,
        /// Size of the selection.
        n: usize,
    },
    /// A quantity whose precondition the scene does not meet.
    #[error("{quantity} needs {what}")]
    Needs {
        /// The quantity.
        quantity: &'static str,
        /// What it needs.
        what: &'static str,
    },
    /// `kinetic_energy_over_bound`'s clearing expansion is not free of the walls.
    #[error(
        "kinetic_energy_over_bound: disc {disc} overlaps wall {wall} or the clearing expansion runs into it"
    )]
    ExpansionHitsWall {
        /// The disc.
        disc: usize,
        /// The wall.
        wall: usize,
    },
    /// The solver cannot be built.
    #[error("solver: {0}")]
    Solver(SettingsError),
    /// The reference case cannot be made.
    #[error("{0}")]
    Reference(CaseError),
    /// The reference run ended early (its failure).
    #[error("reference run failed: {0}")]
    ReferenceFailed(String),
    /// `acceleration`'s analytic target needs the disc pressed on the wall.
    #[error("acceleration: gravity does not press the disc on the wall")]
    NotPressed,
    /// A quantity without an analytic target was asked for one.
    #[error("{0} has no analytic target")]
    NoAnalytic(&'static str),
}
