//! Scaling with the number of discs (issue 6 item 3).
//!
//! For one prepared state (ν = 0.42): knead `skip` steps with NSGS at the kneading default
//! tolerance, timing each step (`step_s`: median wall time of a whole step — detection,
//! assembly, solve, integration); then record the next step's problem with its warm start and
//! time on it, each once (a point is one solve, since large solves are long):
//! NSGS 100 fixed sweeps (`sweep_s` = time/100), then each solver of the list at its tolerance
//! ([`DEFAULT_SOLVERS`]: NSGS warm and cold to 1e-4, Clarabel exact and relaxed to 1e-6;
//! `kneader compare --scaling-solvers newton:1e-10,nsgs-f3:1e-4` for others). Peak RSS (`VmHWM` of /proc/self/status) is only
//! meaningful per process, so `kneader compare --scaling` runs each N in a child process.
//!
//! The exponent is the least-squares slope of log(time) against log(N).

use super::error::{CompareError, Result};
use super::median;
use super::segment::{Segment, run_segment};
use super::variants::parse_variant;
use crate::knead::{DEFAULT_DT, DEFAULT_TOL, State};
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::{Solver, SolverSpec, residuals};
use std::path::Path;
use std::time::Instant;

/// Columns of one scaling line.
pub const COLUMNS: &str = "discs,contacts,rows,step_s,sweep_s,solver,tol,status,iterations,residual_exact,time_s,peak_rss_mb,inner_iterations";

/// Solvers and tolerances of the scaling study unless `--scaling-solvers` says otherwise (a
/// fixed accuracy per family).
pub const DEFAULT_SOLVERS: &str = "nsgs:1e-4,nsgs-cold:1e-4,clarabel:1e-6,clarabel-relaxed:1e-6";

/// Parse the scaling study's solver list `VARIANT:TOL,...` (each variant checked).
pub fn parse_solvers(s: &str) -> Result<Vec<(String, f64)>> {
    let v = s
        .split(',')
        .map(str::trim)
        .filter(|x| !x.is_empty())
        .map(|x| super::kneading::parse_variant_tol("--scaling-solvers", x))
        .collect::<Result<Vec<_>>>()?;
    if v.is_empty() {
        return Err(CompareError::ScalingSolversEmpty);
    }
    Ok(v)
}

/// Peak resident set size of this process in MB (`VmHWM`), NaN where unavailable.
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

/// One line of `scaling.csv` (columns [`COLUMNS`]): one solver on the problem of one state.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScalingRow {
    /// Discs N.
    pub discs: usize,
    /// Contacts of the problem.
    pub contacts: usize,
    /// Rows of the problem.
    pub rows: usize,
    /// Median wall time of a kneading step (s).
    pub step_s: f64,
    /// Time of one NSGS sweep (s).
    pub sweep_s: f64,
    /// Solver variant.
    pub solver: String,
    /// Its tolerance.
    pub tol: f64,
    /// Status of the solve (`error: ...` if it could not run).
    pub status: String,
    /// Iterations.
    pub iterations: usize,
    /// Exact-law residual of the solution.
    pub residual_exact: f64,
    /// Wall time of the solve (s).
    pub time_s: f64,
    /// Peak RSS of the measuring process so far (MB).
    pub peak_rss_mb: f64,
    /// The solver's inner iterations (`SolveInfo::inner_iterations`; Newton: factorisations).
    pub inner_iterations: usize,
}

impl ScalingRow {
    /// The CSV line (no newline): times and residuals in `{:e}`, the RSS to 0.1 MB.
    pub fn line(&self) -> String {
        format!(
            "{},{},{},{:e},{:e},{},{:e},{},{},{:e},{:e},{:.1},{}",
            self.discs,
            self.contacts,
            self.rows,
            self.step_s,
            self.sweep_s,
            self.solver,
            self.tol,
            self.status,
            self.iterations,
            self.residual_exact,
            self.time_s,
            self.peak_rss_mb,
            self.inner_iterations
        )
    }

    /// Rows from CSV lines without a header (what [`ScalingRow::line`] writes).
    pub fn parse(text: &str) -> Result<Vec<ScalingRow>> {
        csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(text.as_bytes())
            .deserialize()
            .collect::<Result<Vec<ScalingRow>, csv::Error>>()
            .map_err(CompareError::ScalingRows)
    }
}

/// Measure one state: one row per solver.
pub fn measure(init: &Path, skip: u64, solvers: &[(String, f64)]) -> Result<Vec<ScalingRow>> {
    let state = State::read(init).map_err(|source| CompareError::InitState {
        path: init.to_path_buf(),
        source,
    })?;
    let seg = Segment::for_state(&state, None, DEFAULT_DT, None, 0, skip.max(1))?;
    let mut world = seg.world(&state)?;
    let mut nsgs = SolverSpec::Nsgs(NsgsSettings::default())
        .with_tol(DEFAULT_TOL)
        .build()?;
    let (steps, _) = run_segment(&mut world, &seg, nsgs.as_mut(), |_| Ok(()))?;
    let step_s = median(&steps.iter().map(|s| s.report.time_s).collect::<Vec<f64>>());
    let (p, contacts) = world.next_problem();
    let warm: Vec<[f64; 3]> = contacts.iter().map(|c| c.impulse).collect();
    let mut r = warm.clone();
    let mut s = Nsgs::new(NsgsSettings {
        tol: 1e-300,
        max_iter: 100,
        ..NsgsSettings::default()
    });
    let t0 = Instant::now();
    s.solve(&p, &mut r)?;
    let sweep_s = t0.elapsed().as_secs_f64() / 100.0;
    let mut out = Vec::new();
    for (name, tol) in solvers {
        let (name, tol) = (name.as_str(), *tol);
        let cfg = parse_variant(name, tol)?;
        let mut solver = cfg.build()?;
        r.copy_from_slice(&warm);
        let t0 = Instant::now();
        let (status, its, inner) = match solver.solve(&p, &mut r) {
            Ok(i) => (i.status.to_string(), i.iterations, i.inner_iterations),
            Err(e) => (format!("error: {e}").replace(',', ";"), 0, 0),
        };
        let t = t0.elapsed().as_secs_f64();
        let res = residuals(&p, &r);
        out.push(ScalingRow {
            discs: state.discs.len(),
            contacts: p.len(),
            rows: p.row_count(),
            step_s,
            sweep_s,
            solver: cfg.label(),
            tol,
            status,
            iterations: its,
            residual_exact: res.exact,
            time_s: t,
            peak_rss_mb: peak_rss_mb(),
            inner_iterations: inner,
        });
    }
    Ok(out)
}

/// Least-squares slope of log y against log x (NaN with fewer than 2 points).
pub fn loglog_slope(x: &[f64], y: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| **a > 0.0 && **b > 0.0)
        .map(|(a, b)| (a.ln(), b.ln()))
        .collect();
    if pts.len() < 2 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_power_law() {
        let x = [250.0, 1000.0, 4000.0, 16000.0];
        let y: Vec<f64> = x.iter().map(|n: &f64| 3e-7 * n.powf(1.1)).collect();
        assert!((loglog_slope(&x, &y) - 1.1).abs() < 1e-12);
        assert!(loglog_slope(&x[..1], &y[..1]).is_nan());
        assert!(peak_rss_mb() > 0.0 || peak_rss_mb().is_nan());
    }

    #[test]
    fn rows_round_trip_through_their_lines() {
        let r = ScalingRow {
            discs: 250,
            contacts: 512,
            rows: 1400,
            step_s: 1.25e-3,
            sweep_s: 3.1e-5,
            solver: "nsgs-cold".into(),
            tol: 1e-4,
            status: "converged".into(),
            iterations: 17,
            residual_exact: 9.5e-5,
            time_s: 2.5e-4,
            peak_rss_mb: 41.2,
            inner_iterations: 7,
        };
        let text = format!("{}\n{}\n", r.line(), r.line());
        let back = ScalingRow::parse(&text).unwrap();
        assert_eq!(back, [r.clone(), r.clone()]);
        assert_eq!(back[0].line(), r.line());
        assert!(ScalingRow::parse("250,512,x").is_err());
    }
}
