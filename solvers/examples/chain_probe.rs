//! Solve one recorded problem from its warm start with a chain of registry variants, each
//! starting from the previous one's answer, and print each link's status, iterations, time
//! and the shared residual (a diagnostic for issue 36's presolve-then-polish candidates):
//!
//! ```text
//! cargo run --release -p ccp-solvers --example chain_probe -- STEP.ccp STEP.warm.csv apgd:1e-5 newton-hybrid:1e-8
//! ```
//!
//! Malformed input panics with the reason.
use ccp_solvers::io::read_native_file;
use ccp_solvers::{SolverSpec, residuals};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let (p, _m) = read_native_file(&a[1]).expect("problem file");
    let mut r = ccp_solvers::io::read_warm(std::path::Path::new(&a[2]), p.len()).unwrap();
    let mut total = 0.0;
    for link in &a[3..] {
        let (name, tol) = link.split_once(':').expect("VARIANT:TOL");
        let spec: SolverSpec = name.parse().unwrap();
        let mut s = spec.with_tol(tol.parse().unwrap()).build().unwrap();
        let info = s.solve(&p, &mut r).unwrap();
        total += info.time_s;
        println!(
            "{link} {} it {} inner {} t {:.3e} total {:.3e} exact_max {:.3e} | {}",
            info.status,
            info.iterations,
            info.inner_iterations,
            info.time_s,
            total,
            residuals(&p, &r).exact_max,
            info.detail
        );
    }
}
