//! NSGS throughput on a disc-packing-like CCP of about 2000 contacts.
//!
//! Each iteration runs a fixed number of sweeps from zero (tolerance unreachable), so the
//! reported throughput (criterion "elements") is contact updates per second: one update is a
//! local solve, its natural-map evaluation and the velocity update. Run with
//! `cargo bench -p ccp-solvers --bench nsgs`.

use std::hint::black_box;

use ccp_solvers::nsgs::{Nsgs, NsgsSettings, Order};
use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
use ccp_solvers::{Ccp, Solver};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const SWEEPS: usize = 100;

fn bench_problem(c: &mut Criterion, name: &str, p: &Ccp, order: Order) {
    let mut group = c.benchmark_group("nsgs");
    group.throughput(Throughput::Elements((p.len() * SWEEPS) as u64));
    let settings = NsgsSettings {
        tol: 1e-300,
        max_iter: SWEEPS,
        order,
        warm_start: false,
        ..Default::default()
    };
    let mut solver = Nsgs::new(settings);
    let mut r = vec![[0.0; 3]; p.len()];
    group.bench_function(name, |b| {
        b.iter(|| {
            let info = solver.solve(black_box(p), &mut r).expect("valid problem");
            assert_eq!(info.iterations, SWEEPS);
            black_box(&r);
        })
    });
    group.finish();
}

fn nsgs(c: &mut Criterion) {
    let ntr = random_ccp(1, RandomCcpOptions::packing(26, 26));
    let nt = random_ccp(
        1,
        RandomCcpOptions {
            mu_r: 0.0,
            ..RandomCcpOptions::packing(26, 26)
        },
    );
    eprintln!(
        "ntr: {} contacts, {} rows; nt: {} contacts, {} rows",
        ntr.len(),
        ntr.row_count(),
        nt.len(),
        nt.row_count()
    );
    bench_problem(c, "jacobian_ntr_2000", &ntr, Order::Sequential);
    bench_problem(c, "jacobian_nt_2000", &nt, Order::Sequential);
    bench_problem(
        c,
        "jacobian_ntr_2000_random_order",
        &ntr,
        Order::Random { seed: 1 },
    );
    bench_problem(
        c,
        "delassus_ntr_2000",
        &ntr.to_delassus(),
        Order::Sequential,
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = nsgs
}
criterion_main!(benches);
