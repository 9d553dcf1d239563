//! What every solver's settings type gives the registry ([`SolverSettings`]), the macro that
//! writes its common methods ([`settings_basics!`]), and the constants shared by solvers and
//! registry. A leaf: it knows no solver, so each solver and the registry ([`crate::registry`],
//! the one module that knows every solver) can use it without a circle.

use crate::{SettingsError, Solver};

/// Seed of the random NSGS order of the `random` modifier (fixed: runs are reproducible).
pub const RANDOM_ORDER_SEED: u64 = 1;

/// The [`SolverSettings`] methods every settings type writes alike, for use inside its
/// `impl SolverSettings` block: `tol`/`set_tol` on its field `tol`, `validate` by the type's
/// own (inherent) `validate`, and `build` by `$solver::new(self.clone())`. (Without an inherent
/// `validate` the call would be the trait method itself: rustc's `unconditional_recursion`
/// lint catches that.)
macro_rules! settings_basics {
    ($solver:ty) => {
        fn tol(&self) -> f64 {
            self.tol
        }
        fn set_tol(&mut self, tol: f64) {
            self.tol = tol;
        }
        fn validate(&self) -> Result<(), $crate::SettingsError> {
            Self::validate(self)
        }
        fn build(&self) -> Box<dyn $crate::Solver + Send> {
            Box::new(<$solver>::new(self.clone()))
        }
    };
}
pub(crate) use settings_basics;

/// The `Err` of [`SolverSettings::apply_modifier`] for a modifier `solver` does not know,
/// naming the ones it does (`choices`).
pub fn unknown_modifier(modifier: &str, solver: &str, choices: &str) -> String {
    format!("unknown modifier '{modifier}' for {solver} (choose from: {choices})")
}

/// Whether `modifier` is `prefix` followed by a (numeric) suffix: `w1.3` for `w`, `aa5` for `aa`.
pub fn has_suffix(modifier: &str, prefix: &str) -> bool {
    modifier.len() > prefix.len() && modifier.starts_with(prefix)
}

/// The number after `prefix` in a numeric-suffix modifier (`w1.3` → 1.3), or the `Err` of
/// [`SolverSettings::apply_modifier`] naming `what` the number is and the `form` it should take
/// (`"relaxation"`, `"wNUMBER"`).
pub fn suffix_number<T: std::str::FromStr>(
    modifier: &str,
    prefix: &str,
    what: &str,
    form: &str,
) -> Result<T, String> {
    modifier
        .strip_prefix(prefix)
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("{what} '{modifier}' is not {form}"))
}

/// What the registry needs from a solver's settings type.
pub trait SolverSettings {
    /// The registry name of the solver these settings configure (`"nsgs"`, ...).
    fn name(&self) -> &'static str;
    /// The stopping tolerance.
    fn tol(&self) -> f64;
    /// Override the stopping tolerance.
    fn set_tol(&mut self, tol: f64);
    /// Override the iteration cap (`[solver] max_iter` of scene files, `--max-iter`): the
    /// solver's own `max_iter` (NSGS sweeps, Clarabel interior-point iterations per QP).
    fn set_max_iter(&mut self, max_iter: usize);
    /// Check the settings.
    fn validate(&self) -> Result<(), SettingsError>;
    /// The solver (settings assumed valid; [`crate::registry::SolverSpec::build`] validates first).
    fn build(&self) -> Box<dyn Solver + Send>;
    /// Apply one modifier of a variant name (`cold`, `w1.3`, `dual`); `Err` says what the
    /// modifier should have been.
    fn apply_modifier(&mut self, modifier: &str) -> Result<(), String>;
    /// The modifiers that name how these settings differ from the defaults, in label order
    /// (each accepted by [`SolverSettings::apply_modifier`]).
    fn modifiers(&self) -> Vec<String>;
}
