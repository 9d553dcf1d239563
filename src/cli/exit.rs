//! Exit codes beyond success and error, so that scripts can tell a result that was written but
//! cannot be trusted from a good one and from bad input.
//!
//! | code | meaning |
//! |---|---|
//! | 0 | done; every solve converged (`solve`), or the run is trustworthy (`knead`, `run`) |
//! | 1 | error: bad input, unwritable output (one line on stderr, nothing computed or written) |
//! | 2 | usage error (unknown option, missing value), from the argument parser |
//! | 3 | `solve`: `max_iter`; `knead`/`run`: most steps did not converge (results written) |
//! | 4 | `solve`: `stalled` |
//! | 5 | `solve`: `numerical_failure` |
//! | 6 | `solve`: `infeasible` |
//! | 7 | `knead`/`run`: a disc overlap above the overlap budget was left (results written) |

use ccp_solvers::Status;
use thiserror::Error;

/// `solve`: the iteration cap was hit; `knead`/`run`: more than half the steps did not converge.
pub const NOT_CONVERGED: i32 = 3;
/// `solve`: the solver stopped for lack of progress.
pub const STALLED: i32 = 4;
/// `solve`: NaN/Inf, or a failed factorisation.
pub const NUMERICAL_FAILURE: i32 = 5;
/// `solve`: the solver declared the problem infeasible.
pub const INFEASIBLE: i32 = 6;
/// `knead`/`run`: a disc overlap above the overlap budget.
pub const OVERLAP: i32 = 7;

/// The help text of the exit codes, for `--help` of the commands that use them.
pub const HELP: &str = "Exit codes: 0 done and trustworthy; 1 error (bad input, nothing written); 2 usage error; \
3 not converged (solve: max_iter; knead/run: most steps not converged; results written); \
4 solve: stalled; 5 solve: numerical_failure; 6 solve: infeasible; \
7 knead/run: a disc overlap above the overlap budget was left (results written).";

/// A finished command whose result is written but cannot be trusted: `main` prints the message
/// as the last line and exits with `code`.
#[derive(Debug, Error)]
#[error("{message}")]
pub struct Untrusted {
    /// The exit code (one of this module's constants).
    pub code: i32,
    /// The last line to print (without the `kneader:` prefix).
    pub message: String,
}

/// The exit code of a solve's status (0 for converged).
pub fn of_status(s: Status) -> i32 {
    match s {
        Status::Converged => 0,
        Status::MaxIterations => NOT_CONVERGED,
        Status::Stalled => STALLED,
        Status::NumericalFailure => NUMERICAL_FAILURE,
        Status::Infeasible => INFEASIBLE,
    }
}

/// The verdict on a run of `steps` steps of which `nonconverged` did not converge and whose
/// largest disc overlap was `overlap` against `budget` (both units of r): `Ok` when it can be
/// trusted, else the [`Untrusted`] error that names why.
pub fn run_verdict(
    command: &str,
    steps: u64,
    nonconverged: u64,
    overlap: f64,
    budget: f64,
) -> Result<(), Untrusted> {
    if steps > 0 && 2 * nonconverged > steps {
        return Err(Untrusted {
            code: NOT_CONVERGED,
            message: format!(
                "{command}: results written, but {nonconverged} of {steps} steps did not converge: do not trust them (exit code {NOT_CONVERGED})"
            ),
        });
    }
    if overlap > budget {
        return Err(Untrusted {
            code: OVERLAP,
            message: format!(
                "{command}: results written, but a disc overlap of {overlap:.3e} r was left, above the overlap budget {budget:e} r: do not trust them (exit code {OVERLAP})"
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_is_untrusted_when_most_steps_fail_or_an_overlap_exceeds_the_budget() {
        assert!(run_verdict("knead", 80, 40, 0.0, 1e-3).is_ok());
        assert_eq!(
            run_verdict("knead", 80, 41, 0.0, 1e-3).unwrap_err().code,
            NOT_CONVERGED
        );
        assert_eq!(
            run_verdict("knead", 80, 0, 2e-3, 1e-3).unwrap_err().code,
            OVERLAP
        );
        assert!(run_verdict("knead", 80, 0, 1e-3, 1e-3).is_ok());
    }

    #[test]
    fn every_status_has_its_own_code() {
        let all = [
            Status::Converged,
            Status::MaxIterations,
            Status::Stalled,
            Status::NumericalFailure,
            Status::Infeasible,
        ];
        let mut codes: Vec<i32> = all.iter().map(|&s| of_status(s)).collect();
        codes.sort();
        codes.dedup();
        assert_eq!(codes.len(), all.len());
        assert!(!codes.contains(&1) && !codes.contains(&2));
    }
}
