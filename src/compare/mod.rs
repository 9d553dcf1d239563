//! # Solver comparison on recorded step problems (issue 6)
//!
//! - [`record`]: writing every K-th step problem of a run (native format + warm-start
//!   sidecar + `index.csv`) and loading such a directory;
//! - [`segment`]: a fixed kneading segment of a prepared state (for recording and for the
//!   speed-against-error study on the kneading benchmark itself);
//! - [`periods`]: whole kneading periods per solver variant and tolerance (wall time,
//!   iterations, unconverged steps, overlap, period averages of σ_x and σ_y);
//! - [`variants`]: solver variants by name (`nsgs-cold-random-w1.3`, `clarabel-dual-faer`, ...);
//! - [`siconos`]: the same problems exported to Siconos and solved by its fc2d / rolling fc2d
//!   NSGS in a subprocess, judged by the same residuals;
//! - [`scaling`]: time per step, per sweep and per solve against the number of discs, peak RSS;
//! - [`plot`]: the work–precision figure;
//! - [`error`]: what can go wrong ([`CompareError`]).
//!
//! **Judging.** Every solve is judged by [`ccp_solvers::residuals`] of the impulses it returns
//! (`residual_exact`, `residual_relaxed`, `siconos_error`, `max_penetration_velocity`),
//! computed outside the solver, so no solver grades itself. `status` is the solver's own
//! verdict (converged / max_iter / stalled / ...), reported as is; a solver error (rejected
//! problem) is the status `error` with the message in `detail`.
//!
//! **Timing.** `time_s` is the median wall time of `repeats` solves of the same problem from the
//! same starting impulses (the recorded warm start, or 0), measured around
//! [`ccp_solvers::Solver::solve`] (setup included: Clarabel's assembly and factorisation count);
//! `time_min_s` the fastest. Repeats stop early once [`REPEAT_BUDGET_S`] of solving has been
//! spent on the point (a 4 s Clarabel solve is timed once; its relative timing noise is small).
//! Solves run one at a time on one thread.

pub mod error;
pub mod kneading;
pub mod periods;
pub mod plot;
pub mod record;
pub mod scaling;
pub mod segment;
pub mod siconos;
pub mod variants;

use ccp_solvers::{SolverSpec, residuals};
pub use error::CompareError;
use record::Recorded;
use std::fmt::Write as _;
use std::time::Instant;

/// Seconds of timed repeats per (problem, variant, tolerance) after which no further repeat is
/// started.
pub const REPEAT_BUDGET_S: f64 = 1.0;

/// Columns of `results.csv`.
pub const COLUMNS: &str = "problem,step,contacts,rows,solver,tol,status,iterations,inner_iterations,residual_exact,\
residual_relaxed,siconos_error,max_penetration_velocity,time_s,time_min_s,repeats,warm_start,detail";

/// One solve of one problem by one solver variant at one tolerance.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Problem name.
    pub problem: String,
    /// Step index (if recorded).
    pub step: Option<u64>,
    /// Contacts.
    pub contacts: usize,
    /// Unknowns.
    pub rows: usize,
    /// Variant label.
    pub solver: String,
    /// Requested tolerance.
    pub tol: f64,
    /// Solver's status (or `error`).
    pub status: String,
    /// Iterations (NSGS sweeps, Clarabel outer iterations, Siconos iterations).
    pub iterations: usize,
    /// Inner iterations (Clarabel IPM iterations; = iterations for NSGS).
    pub inner_iterations: usize,
    /// Exact-law residual (normalised, see `residual.rs`).
    pub residual_exact: f64,
    /// Relaxed-law residual.
    pub residual_relaxed: f64,
    /// Siconos's error formula.
    pub siconos_error: f64,
    /// Largest penetration velocity max(0, −u_n).
    pub max_penetration_velocity: f64,
    /// Median wall time (s).
    pub time_s: f64,
    /// Fastest wall time (s).
    pub time_min_s: f64,
    /// Timed repeats.
    pub repeats: usize,
    /// `recorded` or `zero` (the impulses the solve started from).
    pub warm_start: &'static str,
    /// Backend / failure detail.
    pub detail: String,
}

impl Row {
    /// The CSV line (no newline).
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{:e},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{}",
            self.problem,
            self.step.map(|s| s.to_string()).unwrap_or_default(),
            self.contacts,
            self.rows,
            self.solver,
            self.tol,
            self.status,
            self.iterations,
            self.inner_iterations,
            self.residual_exact,
            self.residual_relaxed,
            self.siconos_error,
            self.max_penetration_velocity,
            self.time_s,
            self.time_min_s,
            self.repeats,
            self.warm_start,
            self.detail.replace([',', '\n', '\r'], ";")
        )
    }
}

/// Median of a non-empty slice (mean of the middle two for an even length).
pub fn median(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Quantile `q ∈ [0, 1]` by linear interpolation (NaN for an empty slice).
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    let x = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 < s.len() {
        s[i] * (1.0 - f) + s[i + 1] * f
    } else {
        s[i]
    }
}

/// Solve `rec` with `cfg` `repeats` times (≥ 1) from the recorded warm start (or zeros) and
/// judge the last solution.
pub fn solve_one(rec: &Recorded, cfg: &SolverSpec, repeats: usize) -> Row {
    let p = &rec.ccp;
    let start: Vec<[f64; 3]> = rec.warm.clone().unwrap_or_else(|| vec![[0.0; 3]; p.len()]);
    let mut row = Row {
        problem: rec.name.clone(),
        step: rec.meta.step,
        contacts: p.len(),
        rows: p.row_count(),
        solver: cfg.label(),
        tol: cfg.tol(),
        status: String::new(),
        iterations: 0,
        inner_iterations: 0,
        residual_exact: f64::NAN,
        residual_relaxed: f64::NAN,
        siconos_error: f64::NAN,
        max_penetration_velocity: f64::NAN,
        time_s: f64::NAN,
        time_min_s: f64::NAN,
        repeats: 0,
        warm_start: if rec.warm.is_some() {
            "recorded"
        } else {
            "zero"
        },
        detail: String::new(),
    };
    let mut solver = match cfg.build() {
        Ok(s) => s,
        Err(e) => {
            row.status = "error".into();
            row.detail = e.to_string();
            return row;
        }
    };
    let mut times = Vec::with_capacity(repeats.max(1));
    let mut r = start.clone();
    for _ in 0..repeats.max(1) {
        r.copy_from_slice(&start);
        let t0 = Instant::now();
        let res = solver.solve(p, &mut r);
        let dt = t0.elapsed().as_secs_f64();
        match res {
            Ok(info) => {
                times.push(dt);
                let spent: f64 = times.iter().sum();
                row.status = info.status.to_string();
                row.iterations = info.iterations;
                row.inner_iterations = info.inner_iterations;
                row.detail = info.detail;
                if spent > REPEAT_BUDGET_S {
                    break;
                }
            }
            Err(e) => {
                row.status = "error".into();
                row.detail = e.to_string();
                return row;
            }
        }
    }
    let res = residuals(p, &r);
    row.residual_exact = res.exact;
    row.residual_relaxed = res.relaxed;
    row.siconos_error = res.siconos;
    row.max_penetration_velocity = res.max_penetration_velocity;
    row.time_s = median(&times);
    row.time_min_s = times.iter().copied().fold(f64::INFINITY, f64::min);
    row.repeats = times.len();
    row
}

/// Every variant at every tolerance on every problem, in that nesting order (problem outer),
/// calling `progress(done, total)` after each solve.
pub fn work_precision(
    problems: &[Recorded],
    variants: &[String],
    tols: &[f64],
    repeats: usize,
    mut progress: impl FnMut(usize, usize, &Row),
) -> Result<Vec<Row>, CompareError> {
    let mut cfgs = Vec::new();
    for v in variants {
        for &t in tols {
            cfgs.push(variants::parse_variant(v, t)?);
        }
    }
    let total = cfgs.len() * problems.len();
    let mut rows = Vec::with_capacity(total);
    for p in problems {
        for c in &cfgs {
            let row = solve_one(p, c, repeats);
            rows.push(row);
            progress(rows.len(), total, rows.last().expect("row"));
        }
    }
    Ok(rows)
}

/// `results.csv` text.
pub fn rows_csv(rows: &[Row]) -> String {
    let mut s = format!("{COLUMNS}\n");
    for r in rows {
        let _ = writeln!(s, "{}", r.csv());
    }
    s
}

/// Per variant and tolerance: medians over problems (Markdown table).
pub fn summary_table(rows: &[Row]) -> String {
    let mut keys: Vec<(String, f64)> = Vec::new();
    for r in rows {
        if !keys.iter().any(|(s, t)| *s == r.solver && *t == r.tol) {
            keys.push((r.solver.clone(), r.tol));
        }
    }
    let mut s = String::from(
        "| solver | tol | problems | converged | median iterations | median residual_exact | max residual_exact | median siconos_error | median time (s) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for (solver, tol) in keys {
        let g: Vec<&Row> = rows
            .iter()
            .filter(|r| r.solver == solver && r.tol == tol)
            .collect();
        let f = |h: fn(&Row) -> f64| {
            g.iter()
                .map(|r| h(r))
                .filter(|x| x.is_finite())
                .collect::<Vec<f64>>()
        };
        let conv = g.iter().filter(|r| r.status == "converged").count();
        let re = f(|r| r.residual_exact);
        let _ = writeln!(
            s,
            "| {solver} | {tol:.0e} | {} | {conv} | {:.0} | {:.2e} | {:.2e} | {:.2e} | {:.3e} |",
            g.len(),
            median(&f(|r| r.iterations as f64)),
            median(&re),
            re.iter().copied().fold(f64::NAN, f64::max),
            median(&f(|r| r.siconos_error)),
            median(&f(|r| r.time_s)),
        );
    }
    s
}
