//! One recorded N = 1000 kneading step for issue 36's candidates, the coarse-corrected NSGS
//! `nsgs-f3-c10-p0.003`, the accelerated projected gradient `apgd` and `admm`, beside `nsgs-f3`
//! (the kneading default), all at tol 1e-4 from the recorded warm start.
//!
//! **The step** is made in the setup, in-process, with the library's functions and the
//! defaults of the commands (no problem file is committed): the ballistic deposit of
//! `kneader prepare --kind ballistic --n 1000 --nu 0.42 --seed 1` (monodisperse r = 1, deposit
//! width of the kneading rectangle at A = 0.36) compacted uniaxially to ν = 0.42 by
//! [`kneader::knead::compact_sample`] (nsgs-f3 at 1e-4, dt 4e-4, paper material), the compacted
//! state taken as `kneader prepare` writes it ([`State::of_world`]: positions and velocities,
//! no contacts), then kneaded as `kneader record --init P --skip 100 --steps 1 --every 1` does
//! ([`kneader::compare::segment`], nsgs-f3 at 1e-4): 100 steps, and the problem of step 101
//! with the impulses the engine hands the solver ([`kneader::compare::record::capture`]). The
//! setup prints the discs, contacts and rows, and one solve of each variant (iterations,
//! inner iterations, status).
//!
//! **Two timings per variant** (ids `kneading-step-1000/<variant>-1e-4/<fresh|reused>/<nc>`):
//! - `fresh`: a new solver per solve, as on a kneading step whose contact set differs from the
//!   last one: the coarse correction pays its sparse analysis (AMD ordering, symbolic
//!   factorisation) every time (so does `admm`);
//! - `reused`: one solver for all solves of this same problem: the coarse correction keeps the
//!   analysis of its first solve (same contact pattern), so this is its best case.
//!
//! Every solve starts from the recorded warm start: `reused` copies it into the impulses before
//! each solve inside the timing (a few µs), `fresh` builds the solver and the copy outside it.
//!
//! Run (setup about 10–20 s on an idle core; medians in `notes/fast-solver.md`):
//!
//!     cargo bench --bench kneading_step -- --measurement-time 5

use ccp_solvers::{Ccp, SolverSpec, residuals};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use kneader::compare::record::capture;
use kneader::compare::segment::{Segment, run_segment};
use kneader::compare::variants::parse_variant;
use kneader::knead::{
    Compaction, CompactionSettings, DEFAULT_DT, DEFAULT_EVERY, DEFAULT_TOL, KneadPhysics, State,
    compact_sample,
};
use kneader::prepare::Radii;
use kneader::prepare::ballistic::{BallisticParams, DepositWidth, deposit};
use std::hint::black_box;
use std::time::Instant;

/// Discs, ν, seed and kneading steps before the recorded one.
const N: usize = 1000;
const NU: f64 = 0.42;
const SEED: u64 = 1;
const SKIP: u64 = 100;

/// The variants measured, at the kneading tolerance.
const VARIANTS: [&str; 4] = ["nsgs-f3", "nsgs-f3-c10-p0.003", "apgd", "admm"];

/// The solver of `kneader prepare` and `kneader record` by default (plain `nsgs` run with the
/// kneading commands' focus sweeps, i.e. nsgs-f3) at knead's tolerance.
fn driving_solver() -> SolverSpec {
    parse_variant("nsgs-f3", DEFAULT_TOL).expect("nsgs-f3")
}

/// The problem of step SKIP + 1 of kneading the prepared state, and its warm start.
fn recorded_step() -> (Ccp, Vec<[f64; 3]>, u64) {
    let t0 = Instant::now();
    let amplitude = kneader::knead::paper_amplitude_near(NU).expect("paper amplitude");
    let sample = deposit(
        &BallisticParams {
            n: N,
            radii: Radii::Mono(1.0),
            width: DepositWidth::Kneading { nu: NU, amplitude },
        },
        SEED,
    )
    .expect("ballistic deposit");
    let compacted = compact_sample(
        &sample,
        &CompactionSettings {
            mode: Compaction::Uniaxial,
            nu: NU,
            dt: DEFAULT_DT,
            every: DEFAULT_EVERY,
            solver: driving_solver(),
            physics: KneadPhysics::default(),
            period: 1.0,
        },
        |_| {},
    )
    .expect("compaction");
    let state = State::of_world(&compacted.world).expect("a box");
    let prepared_s = t0.elapsed().as_secs_f64();
    let seg = Segment::for_state(&state, None, DEFAULT_DT, None, SKIP, 1).expect("segment");
    let mut world = seg.world(&state).expect("world");
    let mut solver = driving_solver().build().expect("solver");
    let mut got = None;
    run_segment(&mut world, &seg, solver.as_mut(), |w| {
        got = capture(w);
        Ok(())
    })
    .expect("kneading");
    let c = got.expect("the recorded step has contacts");
    eprintln!(
        "kneading_step bench: {N} discs, ballistic nu = {NU}, seed {SEED}: prepared in {prepared_s:.1} s, \
         kneaded {SKIP} steps, recorded step {} (t = {:.6}, h = {:.4e}): {} contacts, {} rows; setup {:.1} s",
        c.step,
        c.t,
        c.dt,
        c.ccp.len(),
        c.ccp.row_count(),
        t0.elapsed().as_secs_f64()
    );
    (c.ccp, c.warm, c.step)
}

fn bench(c: &mut Criterion) {
    let (p, warm, _) = recorded_step();
    let nc = p.len();
    let mut g = c.benchmark_group(format!("kneading-step-{N}"));
    g.sample_size(10);
    g.throughput(Throughput::Elements(nc as u64));
    let mut r = warm.clone();
    for name in VARIANTS {
        let spec = parse_variant(name, DEFAULT_TOL).expect("variant");
        let mut s = spec.build().expect("solver");
        r.copy_from_slice(&warm);
        let info = s.solve(&p, &mut r).expect("valid problem");
        eprintln!(
            "kneading_step bench: {name} tol {DEFAULT_TOL:e}: {} iterations ({} inner), {}, exact residual {:.2e}, {:.1} ms (first solve from the warm start, fresh solver)",
            info.iterations,
            info.inner_iterations,
            info.status,
            residuals(&p, &r).exact_max,
            1e3 * info.time_s
        );
        g.bench_function(format!("{name}-1e-4/fresh/{nc}"), |b| {
            b.iter_batched_ref(
                || (spec.build().expect("solver"), warm.clone()),
                |(s, r)| s.solve(black_box(&p), r).expect("valid problem").iterations,
                BatchSize::PerIteration,
            )
        });
        g.bench_function(format!("{name}-1e-4/reused/{nc}"), |b| {
            b.iter(|| {
                r.copy_from_slice(&warm);
                s.solve(black_box(&p), &mut r)
                    .expect("valid problem")
                    .iterations
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
