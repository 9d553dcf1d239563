//! Solvers on recorded kneading problems (issue 6 item 5): a solver change is measured without
//! re-running physics.
//!
//! Setup (once, deterministic): `kneader prepare --kind ballistic --n N --nu 0.42 --seed 1`
//! (through the library's CLI entry), then the kneading segment of
//! [`kneader::compare::segment`] (paper material, default I_c and h, A = 0.36) is run for 100 steps
//! and the problem of step 101 is recorded with its warm start, exactly as
//! `kneader record --init DIR --skip 100 --steps 1 --every 1` does. N = 250 always; N = 1000
//! too when `KNEADER_BENCH_LARGE=1`.
//!
//! Bench ids `scene/solver/size` (size = contacts): `knead-ballistic-0.42/<variant>-<tol>/<nc>`
//! for NSGS warm (the engine's start) and cold at 1e-4, NSGS 100 fixed sweeps (per-sweep cost),
//! Clarabel exact at 1e-8 and relaxed at 1e-8 (primal form, qdldl), Newton at 1e-4 and 1e-10.
//!
//! Run: `cargo bench --bench solvers` (numbers in notes/solver-comparison.md).

use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::{Ccp, Solver, SolverSpec};
use clap::Parser;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kneader::cli::{Cli, Command};
use kneader::compare::segment::{Segment, run_segment};
use kneader::knead::{DEFAULT_DT, State};
use std::hint::black_box;

/// The recorded problem and its warm start for N discs.
fn recorded(n: usize) -> (Ccp, Vec<[f64; 3]>) {
    let dir =
        std::env::temp_dir().join(format!("kneader-bench-solvers-{n}-{}", std::process::id()));
    let out = dir.join("prep");
    let cli = Cli::try_parse_from([
        "kneader",
        "prepare",
        "--kind",
        "ballistic",
        "--n",
        &n.to_string(),
        "--nu",
        "0.42",
        "--seed",
        "1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ])
    .expect("prepare arguments");
    let Command::Prepare(a) = cli.command else {
        unreachable!()
    };
    kneader::cli::prepare::run(a).expect("prepare");
    let state = State::read(&out).expect("prepared state");
    let seg = Segment::for_state(&state, None, DEFAULT_DT, None, 100, 1).expect("segment");
    let mut world = seg.world(&state).expect("world");
    let mut solver = SolverSpec::named("nsgs")
        .unwrap()
        .with_tol(kneader::knead::DEFAULT_TOL)
        .build()
        .unwrap();
    let mut got = None;
    run_segment(&mut world, &seg, solver.as_mut(), |w| {
        let (p, c) = w.next_problem();
        got = Some((p, c.iter().map(|c| c.impulse).collect()));
        Ok(())
    })
    .expect("kneading");
    std::fs::remove_dir_all(&dir).ok();
    got.expect("one recorded step")
}

fn bench(c: &mut Criterion) {
    let mut sizes = vec![250];
    if std::env::var("KNEADER_BENCH_LARGE").as_deref() == Ok("1") {
        sizes.push(1000);
    }
    let mut g = c.benchmark_group("knead-ballistic-0.42");
    g.sample_size(10);
    for n in sizes {
        let (p, warm) = recorded(n);
        let nc = p.len();
        eprintln!(
            "solvers bench: {n} discs, {nc} contacts, {} rows",
            p.row_count()
        );
        let mut r = warm.clone();
        // Per-sweep cost: exactly 100 sweeps from the warm start.
        let sweeps = 100;
        let mut s = Nsgs::new(NsgsSettings {
            tol: 1e-300,
            max_iter: sweeps,
            ..NsgsSettings::default()
        });
        g.throughput(Throughput::Elements((sweeps * nc) as u64));
        g.bench_function(format!("nsgs-sweeps{sweeps}/{nc}"), |b| {
            b.iter(|| {
                r.copy_from_slice(&warm);
                s.solve(black_box(&p), &mut r).unwrap().iterations
            })
        });
        g.throughput(Throughput::Elements(nc as u64));
        for (name, tol) in [
            ("nsgs", 1e-4),
            ("nsgs-cold", 1e-4),
            ("clarabel", 1e-8),
            ("clarabel-relaxed", 1e-8),
            ("newton", 1e-4),
            ("newton", 1e-10),
        ] {
            let cfg = kneader::compare::variants::parse_variant(name, tol).unwrap();
            let mut s = cfg.build().unwrap();
            r.copy_from_slice(&warm);
            let info = s.solve(&p, &mut r).unwrap();
            eprintln!(
                "solvers bench: {name} tol {tol:e}: {} iterations ({} inner), {}",
                info.iterations, info.inner_iterations, info.status
            );
            g.bench_function(format!("{name}-{tol:e}/{nc}"), |b| {
                b.iter(|| {
                    r.copy_from_slice(&warm);
                    s.solve(black_box(&p), &mut r).unwrap().iterations
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
