//! The Rust side of the Python package's call-overhead measurement
//! (`solvers/python/README.md`, "Call overhead"): solve one problem `N` times with one solver
//! (workspace kept, each solve from zero impulses), as `kneader.Solver.solve` does from
//! Python, and print the median over `ROUNDS` rounds of the time per solve, alone and with the
//! residuals and velocities the Python call also computes.
//!
//! `PROBLEM` is a problem file or `torture:CLASS:SEED` (a generated problem with a planted
//! solution, `ccp_solvers::torture`; `torture:mixed:25` has 10 contacts).
//!
//! ```text
//! cargo run --release -p ccp-solvers --example call_overhead -- torture:mixed:25 nsgs 1e-8 10000 5
//! ```

use std::time::Instant;

use ccp_solvers::io::read_problem_file;
use ccp_solvers::torture::{Class, generate};
use ccp_solvers::{Ccp, SolverSpec, residuals};

/// A problem file, or `torture:CLASS:SEED`.
fn problem(arg: &str) -> Result<Ccp, Box<dyn std::error::Error>> {
    let Some(rest) = arg.strip_prefix("torture:") else {
        return Ok(read_problem_file(arg, None)?.0);
    };
    let (class, seed) = rest.split_once(':').ok_or("torture:CLASS:SEED")?;
    let class = Class::ALL
        .into_iter()
        .find(|c| c.as_str() == class)
        .ok_or_else(|| format!("unknown torture class '{class}'"))?;
    Ok(generate(class, seed.parse()?).ccp)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() != 5 {
        return Err("usage: call_overhead PROBLEM SOLVER TOL N ROUNDS".into());
    }
    let p = problem(&a[0])?;
    let spec: SolverSpec = a[1].parse()?;
    let spec = spec.with_tol(a[2].parse()?);
    let n: usize = a[3].parse()?;
    let rounds: usize = a[4].parse()?;
    let mut solver = spec.build()?;
    let mut r = vec![[0.0; 3]; p.len()];
    let (mut alone, mut full) = (Vec::new(), Vec::new());
    let mut check = 0.0;
    for _ in 0..rounds {
        let t = Instant::now();
        for _ in 0..n {
            r.fill([0.0; 3]);
            solver.solve(&p, &mut r)?;
        }
        alone.push(t.elapsed().as_secs_f64() / n as f64);
        let t = Instant::now();
        for _ in 0..n {
            r.fill([0.0; 3]);
            let info = solver.solve(&p, &mut r)?;
            let res = residuals(&p, &r);
            let u = p.velocities(&r);
            check += res.exact + u[0][0] + info.iterations as f64;
        }
        full.push(t.elapsed().as_secs_f64() / n as f64);
    }
    println!("problem,contacts,solver,tol,n,rounds,solve_s,solve_residuals_velocities_s,checksum");
    println!(
        "{},{},{},{:e},{n},{rounds},{:e},{:e},{:e}",
        a[0],
        p.len(),
        spec.label(),
        spec.tol(),
        median(alone),
        median(full),
        check
    );
    Ok(())
}
