//! Solve one recorded problem from its warm start with any registry variant and print the
//! status, sweeps, time and shared residuals (a diagnostic for the accelerations of issue 36):
//!
//! ```text
//! cargo run --release -p ccp-solvers --example coarse_probe -- STEP.ccp STEP.warm.csv nsgs-c5 1e-4 3000
//! ```
//!
//! Malformed input panics with the reason.
use ccp_solvers::io::read_native_file;
use ccp_solvers::{SolverSpec, residuals};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let (p, _m) = read_native_file(&a[1]).expect("problem file");
    let mut r = ccp_solvers::io::read_warm(std::path::Path::new(&a[2]), p.len()).unwrap();
    let spec: SolverSpec = a[3].parse().unwrap();
    let tol: f64 = a[4].parse().unwrap();
    let mut s = spec
        .with_tol(tol)
        .with_max_iter(a[5].parse().unwrap())
        .build()
        .unwrap();
    let info = s.solve(&p, &mut r).unwrap();
    let res = residuals(&p, &r);
    println!(
        "{} it {} inner {} t {:.3e} exact_max {:.3e} exact {:.3e} {}",
        info.status,
        info.iterations,
        info.inner_iterations,
        info.time_s,
        res.exact_max,
        res.exact,
        info.detail
    );
}
