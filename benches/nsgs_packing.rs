//! NSGS throughput on a dense packing of about 2000 contacts (issue 2, item 6).
//!
//! The problem is the first step of `kneader::scene::dense_packing(1000, 1)`: 1000 discs
//! deposited under gravity (Visscher–Bolsterli), μ = 0.3, μ_R = 0.2, F_c = 1, d = 1e-4 between
//! discs (3 rows per contact), frictionless walls: 1981 contacts. Two benchmarks:
//! - `sweeps100`: 100 NSGS sweeps from zero impulses (tolerance unreachable, so exactly 100
//!   sweeps); throughput in contact updates = sweeps × contacts (a contact update is one local
//!   solve plus its velocity update, including the residual evaluation NSGS does per visit);
//! - `solve_tol1e-4`: one full cold solve to the max-norm residual 1e-4 (time to solution).
//!
//! Run: `cargo bench --bench nsgs_packing` (results in notes/formulation.md).

use ccp_solvers::Solver;
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let world = kneader::scene::dense_packing(1000, 1);
    let (ccp, _) = world.next_problem();
    let nc = ccp.len();
    eprintln!(
        "nsgs_packing: {} discs, {nc} contacts, {} rows",
        world.discs.len(),
        ccp.row_count()
    );

    let mut g = c.benchmark_group("nsgs_packing");
    let sweeps = 100usize;
    g.throughput(Throughput::Elements((sweeps * nc) as u64));
    let mut s = Nsgs::new(NsgsSettings {
        tol: 1e-300,
        max_iter: sweeps,
        warm_start: false,
        ..NsgsSettings::default()
    });
    let mut r = vec![[0.0; 3]; nc];
    g.bench_function(format!("sweeps{sweeps}/{nc}"), |b| {
        b.iter(|| {
            let info = s.solve(black_box(&ccp), &mut r).expect("valid problem");
            assert_eq!(info.iterations, sweeps);
            info.iterations
        })
    });

    let mut s = Nsgs::new(NsgsSettings {
        tol: 1e-4,
        max_iter: 100_000,
        warm_start: false,
        ..NsgsSettings::default()
    });
    let info = s.solve(&ccp, &mut r).expect("valid problem");
    eprintln!(
        "nsgs_packing: cold solve to 1e-4: {} sweeps, status {}",
        info.iterations, info.status
    );
    g.throughput(Throughput::Elements((info.iterations * nc) as u64));
    g.sample_size(10);
    g.bench_function(format!("solve_tol1e-4/{nc}"), |b| {
        b.iter(|| {
            s.solve(black_box(&ccp), &mut r)
                .expect("valid problem")
                .iterations
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
