//! Solver torture (issue 18): random CCPs with planted solutions in every class of
//! `ccp_solvers::torture`, both operator forms, every solver of `torture::solvers()`.
//! Property: a verified `Converged` or an honest non-converged status with finite impulses;
//! never a panic, an error on a valid problem, NaN impulses, or a false `Converged`.
//!
//! The normal run solves 3 problems per class, form and solver; the table of
//! `notes/reliability.md` comes from `cargo run --release -p ccp-solvers --example torture -- 40`.

use ccp_solvers::torture::{self, Class};

#[test]
fn every_solver_is_honest_on_planted_problems() {
    let (md, violations) = torture::table(3, 1e-8);
    println!("{md}");
    assert!(
        violations.is_empty(),
        "violations:\n{}",
        violations.join("\n")
    );
}

/// The harness can fail: a solver that claims convergence without solving is caught.
#[test]
fn a_lying_solver_is_caught() {
    struct Liar;
    impl ccp_solvers::Solver for Liar {
        fn name(&self) -> String {
            "liar".into()
        }
        fn tol(&self) -> f64 {
            1e-8
        }
        fn set_tol(&mut self, _tol: f64) {}
        fn solve(
            &mut self,
            _p: &ccp_solvers::Ccp,
            _r: &mut [[f64; 3]],
        ) -> Result<ccp_solvers::SolveInfo, ccp_solvers::SolveError> {
            Ok(ccp_solvers::SolveInfo {
                status: ccp_solvers::Status::Converged,
                iterations: 0,
                inner_iterations: 0,
                solver_residual: 0.0,
                time_s: 0.0,
                failed_contact: None,
                tightened_to: None,
                fallback: false,
                detail: String::new(),
            })
        }
    }
    let e = torture::Entry {
        name: "liar",
        claim: torture::Claim::Exact,
        make: |_| Box::new(Liar),
    };
    let t = torture::tally(&e, Class::Sliding, false, 3, 1e-8);
    assert_eq!(t.violations.len(), 3, "{t:?}");
}

#[test]
#[ignore = "long run: cargo test --release -p ccp-solvers --test torture -- --ignored --nocapture"]
fn long_run_forty_problems_per_cell() {
    let (md, violations) = torture::table(40, 1e-8);
    println!("{md}");
    assert!(
        violations.is_empty(),
        "violations:\n{}",
        violations.join("\n")
    );
}
