//! Errors of the solver crate: inconsistent problems and settings (a failed solve is a
//! [`crate::Status`], not an error).

use thiserror::Error;

/// An inconsistency in a [`crate::Ccp`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ProblemError {
    /// A value that must be finite is NaN or infinite.
    #[error("contact {contact}: {what} is not finite")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// The contact.
        contact: usize,
    },
    /// A coefficient that must be non-negative is negative.
    #[error("contact {contact}: {what} = {value} is negative")]
    Negative {
        /// Which coefficient.
        what: &'static str,
        /// The contact.
        contact: usize,
        /// Its value.
        value: f64,
    },
    /// A normal-impulse bound that is not positive (or NaN).
    #[error("contact {contact}: normal-impulse cap = {value} must be > 0 (infinite for none)")]
    BadCap {
        /// The contact.
        contact: usize,
        /// Its value.
        value: f64,
    },
    /// A positive coefficient without the row it acts on.
    #[error("contact {contact}: {coefficient} > 0 but the contact has no {row} row")]
    MissingRow {
        /// The missing row.
        row: &'static str,
        /// The coefficient that needs it.
        coefficient: &'static str,
        /// The contact.
        contact: usize,
    },
    /// Arrays of inconsistent lengths.
    #[error("{what}: expected length {expected}, found {found}")]
    Length {
        /// Which array.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Found length.
        found: usize,
    },
    /// A negative or non-finite per-dof value.
    #[error("dof {dof}: {what} is negative or not finite")]
    BadDof {
        /// Which array.
        what: &'static str,
        /// The degree of freedom.
        dof: usize,
    },
    /// A body index out of range.
    #[error("contact {contact}: body index out of range (problem has {bodies} bodies)")]
    BodyIndex {
        /// The contact.
        contact: usize,
        /// Number of bodies.
        bodies: usize,
    },
    /// A contact between a body and itself.
    #[error("contact {contact}: both sides are the same body")]
    SelfContact {
        /// The contact.
        contact: usize,
    },
    /// The normal row's diagonal is not positive (no mass on either side).
    #[error("contact {contact}: W_nn is not positive (no movable body)")]
    SingularContact {
        /// The contact.
        contact: usize,
    },
    /// Block columns unsorted, duplicated or out of range.
    #[error("contact {contact}: block columns unsorted, duplicated or out of range")]
    BlockColumns {
        /// The block row.
        contact: usize,
    },
    /// A block row without its diagonal block.
    #[error("contact {contact}: diagonal block missing")]
    MissingDiagonal {
        /// The block row.
        contact: usize,
    },
    /// W is not symmetric where symmetry is required.
    #[error("W is not symmetric: blocks ({a}, {b}) and ({b}, {a}) differ by {diff:e}")]
    NotSymmetric {
        /// Block row.
        a: usize,
        /// Block column.
        b: usize,
        /// Largest difference.
        diff: f64,
    },
}

/// Invalid solver settings.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SettingsError {
    /// A setting outside its admissible range.
    #[error("solver setting {name} = {value} is invalid: {why}")]
    OutOfRange {
        /// Setting name.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// What is admissible.
        why: &'static str,
    },
}

/// Why a solve could not start.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SolveError {
    /// The problem is inconsistent.
    #[error("invalid problem: {0}")]
    Problem(#[from] ProblemError),
    /// The settings are invalid.
    #[error("{0}")]
    Settings(#[from] SettingsError),
    /// The impulse slice does not match the problem.
    #[error("impulse vector has {found} contacts, problem has {expected}")]
    ImpulseLength {
        /// Contacts in the problem.
        expected: usize,
        /// Entries passed.
        found: usize,
    },
    /// This solver cannot handle this operator form (e.g. a primal-form solver on a Delassus-only problem).
    #[error("solver {solver} cannot solve this problem: {why}")]
    Unsupported {
        /// Solver name.
        solver: String,
        /// Why.
        why: &'static str,
    },
}
