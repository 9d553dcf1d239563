//! The solver torture table of `notes/reliability.md`: `cargo run --release -p ccp-solvers
//! --example torture -- [CASES] [TOL]` (default 40 problems per cell, tol 1e-8). Prints the
//! markdown table, then every violation (a bug), and exits 1 if there was one.

fn main() {
    let mut args = std::env::args().skip(1);
    let cases: u64 = args
        .next()
        .map_or(40, |s| s.parse().expect("CASES: a count"));
    let tol: f64 = args
        .next()
        .map_or(1e-8, |s| s.parse().expect("TOL: a number"));
    let (md, violations) = ccp_solvers::torture::table(cases, tol);
    println!("{md}");
    for v in &violations {
        println!("VIOLATION {v}");
    }
    if !violations.is_empty() {
        std::process::exit(1);
    }
}
