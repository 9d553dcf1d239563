//! `ExactMaxCheck`, NSGS's stopping test, against `residuals` (outside the crate: the check's
//! test drives NSGS, and inside the crate that would make `residual` import `nsgs`).

use ccp_solvers::Solver;
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::residual::{ExactMaxCheck, residuals};
use ccp_solvers::testing::{RandomCcpOptions, random_ccp};

/// The check must give `residuals`' decision and, when it accepts, its very bits: NSGS
/// trajectories (and so every committed run) depend on both. Iterates along a real solve
/// sit on both sides of each tolerance, so every sweep count of a short solve is tried.
#[test]
fn exact_max_check_decides_as_residuals_bit_for_bit() {
    let (mut accepted, mut rejected) = (0, 0);
    for seed in 0..6u64 {
        let opts = RandomCcpOptions {
            mixed_rows: seed % 2 == 1,
            cohesion: if seed % 3 == 0 { 0.0 } else { 0.05 },
            ..RandomCcpOptions::packing(8, 6)
        };
        let p = random_ccp(seed, opts);
        let mut check = ExactMaxCheck::default();
        for sweeps in 1..40 {
            let mut r = vec![[0.0; 3]; p.len()];
            let mut s = Nsgs::new(NsgsSettings {
                tol: 1e-300,
                max_iter: sweeps,
                ..NsgsSettings::default()
            });
            s.solve(&p, &mut r).unwrap();
            let want = residuals(&p, &r).exact_max;
            for tol in [want * 0.5, want, want * 2.0, 1e-3, 1e-6] {
                match check.within(&p, &r, tol) {
                    Ok(got) => {
                        assert!(want <= tol, "seed {seed}: accepted {want:e} > {tol:e}");
                        assert_eq!(got.to_bits(), want.to_bits(), "seed {seed}");
                        accepted += 1;
                    }
                    Err(lower) => {
                        assert!(want > tol, "seed {seed}: rejected {want:e} <= {tol:e}");
                        assert!(lower > tol && lower <= want, "seed {seed}: bound {lower:e}");
                        rejected += 1;
                    }
                }
            }
        }
    }
    assert!(
        accepted > 100 && rejected > 100,
        "{accepted} accepted, {rejected} rejected"
    );
}
