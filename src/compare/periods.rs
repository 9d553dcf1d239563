//! Whole kneading periods per solver variant and tolerance (issue 36):
//! `kneader compare --kneading STATE --periods K --solvers V1,V2,... --tols T1,T2,...`.
//!
//! Kneading trajectories are chaotic: two runs from the same state that differ in the solver
//! or its tolerance part sample by sample within a period (30–55 % in σ_x, σ_y after one
//! period at N = 200, issue 36). So, unlike the segment study of [`super::kneading`], there is
//! no step-wise reference here. For every (variant, tol) of the grid the prepared state is
//! kneaded for K whole periods by [`crate::knead::knead`], the stepping loop of `kneader
//! knead`, with its defaults: the paper's amplitude for the state's ν (0.36 near 0.42, 0.16 near
//! 0.63, natural strain), dt = [`crate::knead::DEFAULT_DT`] rounded to the kneading grid,
//! K_s = [`crate::knead::DEFAULT_EVERY`] steps per sample block, the paper material at I_c =
//! [`crate::knead::DEFAULT_IC`], wall membrane stiffness 1e6 F_c/r, walls that do not yield, the
//! energy cohesion rule, the overlap guard (budget 1e-3 r, 2 ten-fold tightenings, no
//! fallback), and the start-overlap tolerance [`crate::knead::DEFAULT_START_OVERLAP`].
//! `--dt`, `--wall-stiffness`, `--wall-yield`, `--cohesion-rule`, `--guard-levels`,
//! `--overlap-budget` and `--max-iter` change them for every run alike. The variants are run
//! **as given** (as everywhere in `compare`): plain `nsgs` is NSGS without focus sweeps here,
//! while `kneader knead --solver nsgs` runs it as `nsgs-f3`; name `nsgs-f3` to get knead's.
//!
//! The runs are independent and run one after the other on one thread (their times are
//! compared, so they must not share the two cores), the tightest run (below) first, then the
//! grid in order, variant outer and tolerance inner.
//!
//! **Per run** (the solver's own [`ccp_solvers::SolveInfo`], summed by
//! [`crate::knead::drive::StepCounts`] over the run's steps, the guard's levels and the
//! cohesion updates included):
//! - `wall_s`: wall time of the kneading (knead's own clock, as in its `summary.md`);
//!   `cpu_s`: CPU time of the process over the run (user + system, `/proc/self/stat`, 10 ms
//!   ticks; NaN where that file does not exist);
//! - `steps`: steps from the start t_0 to K T (a DLA square starts at t_0 = −T/4);
//! - `iterations_per_step`: Σ `iterations` / steps (NSGS sweeps, Newton iterations, ...);
//!   `inner_per_step`: Σ `inner_iterations` / steps (NSGS: sweeps plus focus visits in sweep
//!   equivalents; a coarse correction's factorisation is not counted, its cost is in the times);
//! - `not_converged`: steps whose final status is not `converged`; `tightened`: steps where the
//!   overlap guard had to tighten the tolerance; `cohesion_not_converged`: steps whose cohesion
//!   fixed point stopped at its update cap;
//! - `max_overlap`: the largest disc–disc overlap at the start of any step (units of r, knead's
//!   `disc_overlap`), and `over_budget`: whether it exceeds the overlap budget (knead's verdict
//!   "the run cannot be trusted").
//!
//! **Per period** k = 1..K: the period average of the wall stresses, reduced (σ r / F_c,
//! compressive positive, as in knead's `series.csv`),
//!
//!   σ̄_c,k = (1/M) Σ_{blocks b of period k} σ_c,b,   c ∈ {x, y},
//!
//! the mean of the M = S/K_s block means whose block lies in [(k−1) T, k T) (S steps per
//! period; blocks end on multiples of K_s and S is a multiple of 4 K_s, so every block lies
//! within one period and σ̄_c,k is the mean over the period's S steps of the wall stress after
//! each step). `series.csv` of `kneader knead` with the same settings gives the same numbers
//! (`tests/compare_periods.rs` checks it). `period_wall_s` is the wall time of period k
//! (period 1 includes a DLA square's lead-in quarter), `period_steps` its steps.
//!
//! **Against the tightest run**: the reference is the first variant of `--solvers` at the
//! smallest value of `--tols`, and `d_sigma_c` = σ̄_c,k − σ̄_c,k^ref (0 on its own rows, NaN
//! if either failed). Each variant and tolerance follows its own trajectory, so this difference
//! **mixes numerical error with the chaotic, statistical spread** between trajectories: it is
//! an upper bound on the solver's bias over K periods, not a measurement of it, and shrinks
//! below the spread only with many runs (`kneader experiment`).
//!
//! **Outputs** in `--out` (a directory of its own: `settings.txt`, `periods.csv`, `summary.md`,
//! `periods_work_precision.{svg,png}`). `periods.csv` has **one row per run and period**,
//! columns [`COLUMNS`]; the run's measures are repeated on its K rows; a run that failed (its
//! solver rejected a problem, a step failed) has one row with status `error`, an empty period,
//! NaN measures and the message in `error`. The file is rewritten (atomically) after every
//! finished run, so an interrupted study keeps its finished runs; run again with the same
//! settings (`settings.txt`, which fingerprints the state's content rather than its path), it
//! keeps them and runs the rest; with other settings it refuses to touch the directory. Every
//! column but `wall_s`, `cpu_s` and `period_wall_s` has the same bits for the same inputs
//! (floats written shortest-round-trip). The figure: x = wall time per period (the median over
//! the periods of `period_wall_s`), y = max_c |d_sigma_c| per period (median over the periods,
//! the bar from the smallest to the largest), one curve per variant through its tolerances.

use super::error::{CompareError, Result, chain};
use super::variants::parse_variant;
use crate::engine::cohesion::CohesionRule;
use crate::knead::observe::SampleRow;
use crate::knead::run::start_step;
use crate::knead::{
    DEFAULT_EVERY, DEFAULT_START_OVERLAP, GuardSettings, KneadPhysics, KneadSettings, KneadSignal,
    State, StrainMeasure, paper_amplitude_near, steps_per_period,
};
use ccp_solvers::SolverSpec;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Columns of `periods.csv` (one row per run and period).
pub const COLUMNS: [&str; 21] = [
    "solver",
    "tol",
    "status",
    "period",
    "sigma_x",
    "sigma_y",
    "d_sigma_x",
    "d_sigma_y",
    "period_wall_s",
    "period_steps",
    "wall_s",
    "cpu_s",
    "steps",
    "iterations_per_step",
    "inner_per_step",
    "not_converged",
    "tightened",
    "cohesion_not_converged",
    "max_overlap",
    "over_budget",
    "error",
];

/// The file that names a study's settings (the directory's identity, for resuming).
const SETTINGS_FILE: &str = "settings.txt";

/// One period of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Period {
    /// Period average σ̄_x r / F_c.
    pub sigma_x: f64,
    /// Period average σ̄_y r / F_c.
    pub sigma_y: f64,
    /// Wall time of the period (s).
    pub wall_s: f64,
    /// Steps of the period.
    pub steps: u64,
}

/// What a finished run measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// Wall time of the kneading (s).
    pub wall_s: f64,
    /// CPU time of the process over the run (s; NaN if unknown).
    pub cpu_s: f64,
    /// Steps.
    pub steps: u64,
    /// Solver iterations per step.
    pub iterations_per_step: f64,
    /// Solver inner iterations per step.
    pub inner_per_step: f64,
    /// Steps not converged.
    pub not_converged: u64,
    /// Steps the overlap guard tightened.
    pub tightened: u64,
    /// Steps whose cohesion fixed point did not converge.
    pub cohesion_not_converged: u64,
    /// Largest disc–disc overlap (units of r).
    pub max_overlap: f64,
    /// Above the overlap budget.
    pub over_budget: bool,
    /// The periods, k = 1..K.
    pub periods: Vec<Period>,
}

/// One run of the grid: a variant at a tolerance, and what it measured or why it failed.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodRun {
    /// Variant name as given.
    pub solver: String,
    /// Requested tolerance.
    pub tol: f64,
    /// The measures, or the failure's message.
    pub outcome: std::result::Result<Measured, String>,
}

impl PeriodRun {
    /// max_c |σ̄_c,k − σ̄_c,k^ref| per period (NaN where either run failed).
    pub fn deviation(&self, reference: Option<&PeriodRun>) -> Vec<f64> {
        let Ok(m) = &self.outcome else {
            return Vec::new();
        };
        m.periods
            .iter()
            .enumerate()
            .map(|(k, p)| match reference.map(|r| &r.outcome) {
                Some(Ok(r)) if k < r.periods.len() => (p.sigma_x - r.periods[k].sigma_x)
                    .abs()
                    .max((p.sigma_y - r.periods[k].sigma_y).abs()),
                _ => f64::NAN,
            })
            .collect()
    }
}

/// What `kneader compare --kneading --periods` was given.
#[derive(Clone, Debug)]
pub struct Options {
    /// Prepared state directory.
    pub init: PathBuf,
    /// Variant names (as given; expanded and de-duplicated).
    pub solvers: Vec<String>,
    /// Tolerances.
    pub tols: Vec<f64>,
    /// Periods K per run.
    pub periods: usize,
    /// Requested time step (rounded down to the kneading grid).
    pub dt: f64,
    /// Iteration cap for every variant (default: each solver's).
    pub max_iter: Option<usize>,
    /// Membrane stiffness of the walls (F_c/r), if not knead's default.
    pub wall_stiffness: Option<f64>,
    /// Yield force of the walls (F_c; 0: no yield).
    pub wall_yield: f64,
    /// Discretisation of the cohesion barrier, if not knead's default.
    pub cohesion_rule: Option<CohesionRule>,
    /// Ten-fold tightenings of the overlap guard (0: bare solver).
    pub guard_levels: usize,
    /// Overlap budget (units of r).
    pub overlap_budget: f64,
    /// No progress bar and lines.
    pub quiet: bool,
}

/// A study: the state and everything of a run but the solver.
#[derive(Clone, Debug)]
pub struct Study {
    /// The prepared state.
    pub state: State,
    /// The run settings (the solver is replaced per run).
    pub settings: KneadSettings,
    /// The start step n_0 (≤ 0).
    pub n0: i64,
    /// Iteration cap for every variant.
    pub max_iter: Option<usize>,
    /// Overlap budget the verdict uses (units of r).
    pub budget: f64,
}

impl Study {
    /// The study of `o` on `state` (its settings checked, and the state as knead checks it:
    /// so a bad state is one error before any run, not a failed row per run).
    pub fn new(o: &Options, state: State) -> Result<Study> {
        let nu = state.volume_fraction();
        let amplitude = paper_amplitude_near(nu).ok_or(CompareError::NoAmplitude { nu })?;
        let signal =
            KneadSignal::new(amplitude, StrainMeasure::Natural).map_err(CompareError::Amplitude)?;
        if o.periods == 0 {
            return Err(CompareError::Periods);
        }
        let spp =
            steps_per_period(signal.period(), o.dt, DEFAULT_EVERY).map_err(CompareError::Dt)?;
        let mut physics = KneadPhysics {
            wall_yield: o.wall_yield,
            ..KneadPhysics::default()
        };
        if let Some(k) = o.wall_stiffness {
            physics.wall_stiffness = k;
        }
        if let Some(r) = o.cohesion_rule {
            physics.cohesion_rule = r;
        }
        physics.validate().map_err(CompareError::PeriodsPhysics)?;
        if !(o.overlap_budget.is_finite() && o.overlap_budget > 0.0) {
            return Err(CompareError::OverlapBudget(o.overlap_budget));
        }
        let settings = KneadSettings {
            signal,
            periods: o.periods,
            steps_per_period: spp,
            every: DEFAULT_EVERY,
            // Replaced by every run's variant (validated with each).
            solver: SolverSpec::Nsgs(ccp_solvers::nsgs::NsgsSettings::default()),
            physics,
            snapshot_periods: Vec::new(),
            guard: (o.guard_levels > 0).then_some(GuardSettings {
                budget: o.overlap_budget,
                levels: o.guard_levels,
                fallback: None,
            }),
        };
        settings.validate()?;
        let p = &settings.physics;
        state
            .to_world_tolerant(
                settings.dt(),
                p.disc_material(),
                p.wall_material(),
                DEFAULT_START_OVERLAP,
            )
            .map_err(|source| CompareError::PeriodsWorld {
                path: o.init.clone(),
                source,
            })?;
        let (n0, _) = start_step(
            state.bbox.width(),
            state.bbox.height(),
            &signal,
            settings.dt(),
        )?;
        Ok(Study {
            state,
            settings,
            n0,
            max_iter: o.max_iter,
            budget: o.overlap_budget,
        })
    }

    /// The solver of variant `name` at `tol` (with the study's iteration cap), validated.
    pub fn spec(&self, name: &str, tol: f64) -> Result<SolverSpec> {
        let mut spec = parse_variant(name, tol)?;
        if let Some(m) = self.max_iter {
            spec = spec.with_max_iter(m);
            spec.validate().map_err(|reason| CompareError::Variant {
                name: name.trim().to_string(),
                reason,
            })?;
        }
        Ok(spec)
    }

    /// Steps of a run.
    pub fn total_steps(&self) -> u64 {
        (self.settings.periods as i64 * self.settings.steps_per_period as i64 - self.n0) as u64
    }

    /// Knead the state K periods with `name` at `tol`; `progress(steps)` after every sample
    /// block. A failure of the run is its outcome, not an error; a bad variant is an error.
    pub fn run(&self, name: &str, tol: f64, mut progress: impl FnMut(u64)) -> Result<PeriodRun> {
        let spec = self.spec(name, tol)?;
        let settings = KneadSettings {
            solver: spec,
            ..self.settings.clone()
        };
        let p = &settings.physics;
        let outcome = match self.state.to_world_tolerant(
            settings.dt(),
            p.disc_material(),
            p.wall_material(),
            DEFAULT_START_OVERLAP,
        ) {
            Err(e) => Err(chain(&e)),
            Ok(mut world) => {
                // Period k ends after k S − n_0 steps, on a block end (S is a multiple of the
                // block length), where the progress callback is called.
                let s = settings.steps_per_period as i64;
                let ends: Vec<u64> = (1..=settings.periods as i64)
                    .map(|k| (k * s - self.n0) as u64)
                    .collect();
                let mut marks: Vec<f64> = Vec::with_capacity(ends.len());
                let cpu0 = process_cpu_s();
                let start = Instant::now();
                let res = crate::knead::knead(&mut world, &settings, |steps| {
                    if marks.len() < ends.len() && steps == ends[marks.len()] {
                        marks.push(start.elapsed().as_secs_f64());
                    }
                    progress(steps);
                });
                let cpu_s = match (cpu0, process_cpu_s()) {
                    (Some(a), Some(b)) => b - a,
                    _ => f64::NAN,
                };
                match res {
                    Err(e) => Err(chain(&e)),
                    Ok(out) => {
                        let avg = period_averages(&out.rows, settings.periods);
                        let c = out.counts;
                        let steps = c.steps.max(1) as f64;
                        let max_overlap =
                            out.rows.iter().map(|r| r.disc_overlap).fold(0.0, f64::max);
                        let periods = avg
                            .iter()
                            .enumerate()
                            .map(|(k, &(sx, sy))| Period {
                                sigma_x: sx,
                                sigma_y: sy,
                                wall_s: marks.get(k).copied().unwrap_or(f64::NAN)
                                    - if k == 0 {
                                        0.0
                                    } else {
                                        marks.get(k - 1).copied().unwrap_or(f64::NAN)
                                    },
                                steps: ends[k] - if k == 0 { 0 } else { ends[k - 1] },
                            })
                            .collect();
                        Ok(Measured {
                            wall_s: out.wall_s,
                            cpu_s,
                            steps: c.steps,
                            iterations_per_step: c.iterations as f64 / steps,
                            inner_per_step: c.inner_iterations as f64 / steps,
                            not_converged: c.nonconverged,
                            tightened: c.tightened,
                            cohesion_not_converged: out
                                .rows
                                .iter()
                                .map(|r| r.cohesion_unconverged)
                                .sum(),
                            max_overlap,
                            over_budget: max_overlap > self.budget,
                            periods,
                        })
                    }
                }
            }
        };
        Ok(PeriodRun {
            solver: name.to_string(),
            tol,
            outcome,
        })
    }

    /// `settings.txt`: what defines the study's results (the state by its content, not its
    /// path; the variants and tolerances in order).
    pub fn describe(&self, solvers: &[String], tols: &[f64]) -> String {
        let s = &self.settings;
        let mut t = String::from("kneader compare --kneading --periods\n");
        let _ = writeln!(
            t,
            "state: {} discs, nu = {}, content fingerprint {:016x}",
            self.state.discs.len(),
            self.state.volume_fraction(),
            fingerprint(&self.state)
        );
        let _ = writeln!(
            t,
            "periods: {}; amplitude {} (natural); steps per period {}; dt {:e}; every {}",
            s.periods,
            s.signal.amplitude,
            s.steps_per_period,
            s.dt(),
            s.every
        );
        let _ = writeln!(t, "physics: {:?}", s.physics);
        let _ = writeln!(t, "guard: {:?}", s.guard);
        let _ = writeln!(t, "max_iter: {:?}", self.max_iter);
        let _ = writeln!(t, "start overlap: {DEFAULT_START_OVERLAP:e}");
        let _ = writeln!(t, "solvers: {}", solvers.join(","));
        let tl: Vec<String> = tols.iter().map(|x| format!("{x:e}")).collect();
        let _ = writeln!(t, "tols: {}", tl.join(","));
        t
    }
}

/// FNV-1a (64 bit) of the state's `state.csv` and `box.csv` text (shortest round-trip numbers:
/// equal bits, equal text).
fn fingerprint(state: &State) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in state.state_csv().bytes().chain(state.box_csv().bytes()) {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// CPU time of this process so far, user + system (s), from `/proc/self/stat` (fields 14 and
/// 15, in clock ticks of 1/100 s: Linux's fixed USER_HZ); `None` where it cannot be read.
pub fn process_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let rest = &s[s.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// The period averages (σ̄_x, σ̄_y) of periods k = 1..`periods` from knead's sample rows: the
/// mean of the rows with ⌊t/T⌋ = k − 1 (module docs), in row order. NaN for a period without
/// a row.
pub fn period_averages(rows: &[SampleRow], periods: usize) -> Vec<(f64, f64)> {
    (0..periods)
        .map(|p| {
            let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
            for r in rows.iter().filter(|r| r.t_over_t.floor() == p as f64) {
                sx += r.sigma_x;
                sy += r.sigma_y;
                n += 1;
            }
            if n == 0 {
                (f64::NAN, f64::NAN)
            } else {
                (sx / n as f64, sy / n as f64)
            }
        })
        .collect()
}

/// Index of the reference run in the grid (variant outer, tolerance inner): the first variant
/// at the smallest tolerance (its first occurrence).
pub fn reference_index(tols: &[f64]) -> usize {
    let mut best = 0;
    for (k, &t) in tols.iter().enumerate() {
        if t < tols[best] {
            best = k;
        }
    }
    best
}

/// One row of `periods.csv` ([`COLUMNS`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct CsvRow {
    solver: String,
    tol: f64,
    status: String,
    period: Option<usize>,
    sigma_x: f64,
    sigma_y: f64,
    d_sigma_x: f64,
    d_sigma_y: f64,
    period_wall_s: f64,
    period_steps: Option<u64>,
    wall_s: f64,
    cpu_s: f64,
    steps: Option<u64>,
    iterations_per_step: f64,
    inner_per_step: f64,
    not_converged: Option<u64>,
    tightened: Option<u64>,
    cohesion_not_converged: Option<u64>,
    max_overlap: f64,
    over_budget: Option<bool>,
    error: String,
}

/// The rows of `run` (against `reference`, if it is known).
fn csv_rows(run: &PeriodRun, reference: Option<&PeriodRun>) -> Vec<CsvRow> {
    let nan = f64::NAN;
    match &run.outcome {
        Err(e) => vec![CsvRow {
            solver: run.solver.clone(),
            tol: run.tol,
            status: "error".into(),
            period: None,
            sigma_x: nan,
            sigma_y: nan,
            d_sigma_x: nan,
            d_sigma_y: nan,
            period_wall_s: nan,
            period_steps: None,
            wall_s: nan,
            cpu_s: nan,
            steps: None,
            iterations_per_step: nan,
            inner_per_step: nan,
            not_converged: None,
            tightened: None,
            cohesion_not_converged: None,
            max_overlap: nan,
            over_budget: None,
            error: e.clone(),
        }],
        Ok(m) => m
            .periods
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let (dx, dy) = match reference.map(|r| &r.outcome) {
                    Some(Ok(r)) if k < r.periods.len() => (
                        p.sigma_x - r.periods[k].sigma_x,
                        p.sigma_y - r.periods[k].sigma_y,
                    ),
                    _ => (nan, nan),
                };
                CsvRow {
                    solver: run.solver.clone(),
                    tol: run.tol,
                    status: "ok".into(),
                    period: Some(k + 1),
                    sigma_x: p.sigma_x,
                    sigma_y: p.sigma_y,
                    d_sigma_x: dx,
                    d_sigma_y: dy,
                    period_wall_s: p.wall_s,
                    period_steps: Some(p.steps),
                    wall_s: m.wall_s,
                    cpu_s: m.cpu_s,
                    steps: Some(m.steps),
                    iterations_per_step: m.iterations_per_step,
                    inner_per_step: m.inner_per_step,
                    not_converged: Some(m.not_converged),
                    tightened: Some(m.tightened),
                    cohesion_not_converged: Some(m.cohesion_not_converged),
                    max_overlap: m.max_overlap,
                    over_budget: Some(m.over_budget),
                    error: String::new(),
                }
            })
            .collect(),
    }
}

/// `periods.csv` text of `runs` (in the order given) against `reference`.
pub fn csv(runs: &[&PeriodRun], reference: Option<&PeriodRun>) -> String {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(COLUMNS).expect("in-memory CSV");
    for r in runs {
        for row in csv_rows(r, reference) {
            w.serialize(row).expect("in-memory CSV");
        }
    }
    String::from_utf8(w.into_inner().expect("in-memory CSV")).expect("CSV is UTF-8")
}

/// The runs of a `periods.csv` text (rows of one run are consecutive), for resuming.
pub fn parse_csv(text: &str, path: &Path) -> Result<Vec<PeriodRun>> {
    let bad = |what: String| CompareError::PeriodsFile {
        path: path.to_path_buf(),
        what,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let h = rdr.headers().map_err(|e| bad(e.to_string()))?;
    if h.iter().collect::<Vec<_>>() != COLUMNS {
        return Err(bad("header differs from the periods.csv columns".into()));
    }
    let mut runs: Vec<PeriodRun> = Vec::new();
    for (k, rec) in rdr.deserialize::<CsvRow>().enumerate() {
        let row = rec.map_err(|e| bad(format!("row {}: {e}", k + 1)))?;
        let same = runs
            .last()
            .is_some_and(|r| r.solver == row.solver && r.tol.to_bits() == row.tol.to_bits());
        if row.status == "error" {
            runs.push(PeriodRun {
                solver: row.solver,
                tol: row.tol,
                outcome: Err(row.error),
            });
            continue;
        }
        let need =
            |x: Option<u64>, c: &str| x.ok_or_else(|| bad(format!("row {}: empty {c}", k + 1)));
        let period = Period {
            sigma_x: row.sigma_x,
            sigma_y: row.sigma_y,
            wall_s: row.period_wall_s,
            steps: need(row.period_steps, "period_steps")?,
        };
        if same && let Some(Ok(m)) = runs.last_mut().map(|r| &mut r.outcome) {
            m.periods.push(period);
            continue;
        }
        runs.push(PeriodRun {
            solver: row.solver,
            tol: row.tol,
            outcome: Ok(Measured {
                wall_s: row.wall_s,
                cpu_s: row.cpu_s,
                steps: need(row.steps, "steps")?,
                iterations_per_step: row.iterations_per_step,
                inner_per_step: row.inner_per_step,
                not_converged: need(row.not_converged, "not_converged")?,
                tightened: need(row.tightened, "tightened")?,
                cohesion_not_converged: need(row.cohesion_not_converged, "cohesion_not_converged")?,
                max_overlap: row.max_overlap,
                over_budget: row
                    .over_budget
                    .ok_or_else(|| bad(format!("row {}: empty over_budget", k + 1)))?,
                periods: vec![period],
            }),
        });
    }
    Ok(runs)
}

/// Median of the finite values (NaN if none).
fn median_finite(v: &[f64]) -> f64 {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    super::median(&f)
}

/// `summary.md`.
fn summary(
    study: &Study,
    o: &Options,
    grid: &[(String, f64)],
    runs: &[Option<&PeriodRun>],
    ri: usize,
) -> String {
    let s = &study.settings;
    let rf = runs[ri];
    let mut md = String::from("# kneader compare --kneading --periods\n\n");
    let _ = writeln!(
        md,
        "- state: `{}` ({} discs, ν = {:.4}); {} period(s) per run of T = {} (amplitude {}, natural strain), {} steps per period, dt = {:.4e}",
        o.init.display(),
        study.state.discs.len(),
        study.state.volume_fraction(),
        s.periods,
        s.signal.period(),
        s.signal.amplitude,
        s.steps_per_period,
        s.dt()
    );
    let _ = writeln!(
        md,
        "- physics: I_c = {:e}; walls: {}{}; cohesion rule: {}; overlap guard: {}; iteration cap: {}",
        s.physics.ic,
        if s.physics.wall_stiffness > 0.0 {
            format!("membrane stiffness {:e} F_c/r", s.physics.wall_stiffness)
        } else {
            "rigid".into()
        },
        if s.physics.wall_yield > 0.0 {
            format!(", yield force {:e} F_c", s.physics.wall_yield)
        } else {
            String::new()
        },
        s.physics.cohesion_rule.as_str(),
        match &s.guard {
            Some(g) => format!("{} ten-fold tightenings, budget {:e} r", g.levels, g.budget),
            None => "none".into(),
        },
        match study.max_iter {
            Some(m) => m.to_string(),
            None => "each solver's".into(),
        }
    );
    let _ = writeln!(
        md,
        "- runs one after the other on one thread; variants as given (plain `nsgs` has no focus sweeps here; knead's default is `nsgs-f3`)"
    );
    let _ = writeln!(
        md,
        "- reference (the tightest run): {} at tol {:e}{}\n",
        grid[ri].0,
        grid[ri].1,
        match rf.map(|r| &r.outcome) {
            Some(Ok(m)) if m.not_converged > 0 => format!(
                " — it did **not** converge on {} of {} steps itself",
                m.not_converged, m.steps
            ),
            Some(Ok(_)) => " — converged on every step".into(),
            Some(Err(_)) => " — FAILED: no differences can be given".into(),
            None => " — not run yet".into(),
        }
    );
    md.push_str(
        "| solver | tol | wall / period (s) | CPU (s) | steps | iterations / step | inner / step | not converged | tightened by guard | cohesion not converged | max overlap (r) | σ̄_x per period | σ̄_y per period | max \\|Δσ̄\\| vs reference |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (k, ((name, tol), run)) in grid.iter().zip(runs).enumerate() {
        let tag = if k == ri { " (reference)" } else { "" };
        match run.map(|r| &r.outcome) {
            None => {
                let _ = writeln!(
                    md,
                    "| {name}{tag} | {tol:.0e} | not run | | | | | | | | | | | |"
                );
            }
            Some(Err(e)) => {
                let _ = writeln!(
                    md,
                    "| {name}{tag} | {tol:.0e} | FAILED: {} | | | | | | | | | | | |",
                    e.replace('|', "\\|")
                );
            }
            Some(Ok(m)) => {
                let list = |f: fn(&Period) -> f64| {
                    m.periods
                        .iter()
                        .map(|p| format!("{:.4}", f(p)))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let dev = run.expect("a run").deviation(rf);
                let dmax = dev.iter().copied().fold(f64::NAN, f64::max);
                let _ = writeln!(
                    md,
                    "| {name}{tag} | {tol:.0e} | {:.2} | {:.1} | {} | {:.1} | {:.1} | {} | {} | {} | {:.2e}{} | {} | {} | {} |",
                    m.wall_s / m.periods.len().max(1) as f64,
                    m.cpu_s,
                    m.steps,
                    m.iterations_per_step,
                    m.inner_per_step,
                    m.not_converged,
                    m.tightened,
                    m.cohesion_not_converged,
                    m.max_overlap,
                    if m.over_budget {
                        " **above budget**"
                    } else {
                        ""
                    },
                    list(|p| p.sigma_x),
                    list(|p| p.sigma_y),
                    if k == ri {
                        "0".to_string()
                    } else {
                        format!("{dmax:.3}")
                    }
                );
            }
        }
    }
    let _ = writeln!(
        md,
        "\nσ̄ are period averages of the wall stresses in σ r / F_c (compressive positive), as in knead's `series.csv`. \
         **The difference to the reference mixes numerical error with the chaotic, statistical spread between trajectories**: \
         every run follows its own trajectory, which parts from the others within a period, so Δσ̄ bounds the solver's bias \
         from above and does not measure it; only an ensemble of runs (`kneader experiment`) separates the two. \
         Wall / period is the run's wall time over its periods (a DLA square's lead-in quarter period included); \
         CPU is the process's user + system time over the run."
    );
    md
}

/// The work–precision curves: per variant, one point per tolerance (module docs).
fn curves(
    grid: &[(String, f64)],
    runs: &[Option<&PeriodRun>],
    ri: usize,
) -> Vec<super::plot::WpCurve> {
    let mut names: Vec<&String> = Vec::new();
    for (n, _) in grid {
        if !names.contains(&n) {
            names.push(n);
        }
    }
    names
        .into_iter()
        .filter_map(|n| {
            let points: Vec<[f64; 6]> = grid
                .iter()
                .zip(runs)
                .enumerate()
                .filter(|(k, ((g, _), _))| *k != ri && g == n)
                .filter_map(|(_, (_, r))| {
                    let r = (*r)?;
                    let Ok(m) = &r.outcome else { return None };
                    let x = median_finite(&m.periods.iter().map(|p| p.wall_s).collect::<Vec<_>>());
                    let dev: Vec<f64> = r
                        .deviation(runs[ri])
                        .into_iter()
                        .filter(|d| d.is_finite() && *d > 0.0)
                        .collect();
                    if dev.is_empty() || !(x > 0.0) {
                        return None;
                    }
                    let lo = dev.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = dev.iter().copied().fold(0.0, f64::max);
                    Some([x, x, x, median_finite(&dev), lo, hi])
                })
                .collect();
            (!points.is_empty()).then(|| super::plot::WpCurve {
                label: n.clone(),
                points,
            })
        })
        .collect()
}

/// Prepare `out` for the study described by `settings`: create it, or check that it holds this
/// study; the runs it has finished already.
fn open_out(out: &Path, settings: &str) -> Result<Vec<PeriodRun>> {
    let sp = out.join(SETTINGS_FILE);
    if out.exists() {
        let empty = std::fs::read_dir(out)
            .map_err(|source| CompareError::List {
                path: out.to_path_buf(),
                source,
            })?
            .next()
            .is_none();
        if !empty {
            let have = std::fs::read_to_string(&sp).map_err(|_| CompareError::PeriodsOut {
                path: out.to_path_buf(),
                what: "exists and is not a compare --periods study (no settings.txt); give another --out or remove it",
            })?;
            if have != settings {
                return Err(CompareError::PeriodsOut {
                    path: out.to_path_buf(),
                    what: "holds a compare --periods study with other settings (settings.txt); give another --out or remove it",
                });
            }
            let cp = out.join("periods.csv");
            return match std::fs::read_to_string(&cp) {
                Ok(text) => parse_csv(&text, &cp),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
                Err(source) => Err(CompareError::Read { path: cp, source }),
            };
        }
    }
    std::fs::create_dir_all(out).map_err(|source| {
        CompareError::Output(crate::output::OutputError::Create {
            path: out.to_path_buf(),
            source,
        })
    })?;
    crate::output::write_atomic(&sp, settings.as_bytes())?;
    Ok(Vec::new())
}

/// `kneader compare --kneading STATE --periods K`: run the grid (the reference first) and
/// write `periods.csv` after every run, then `summary.md` and the figure (module docs).
pub fn run_cli(o: &Options, out: &Path) -> Result<()> {
    let state = State::read(&o.init).map_err(|source| CompareError::KneadingState {
        path: o.init.clone(),
        source,
    })?;
    let study = Study::new(o, state)?;
    let mut tols: Vec<f64> = Vec::new();
    for &t in &o.tols {
        if !tols.contains(&t) {
            tols.push(t);
        }
    }
    // Every variant must parse (with the cap) before any run.
    for n in &o.solvers {
        study
            .spec(n, tols[0])
            .map_err(|e| CompareError::Solvers(Box::new(e)))?;
    }
    let grid: Vec<(String, f64)> = o
        .solvers
        .iter()
        .flat_map(|n| tols.iter().map(move |&t| (n.clone(), t)))
        .collect();
    let ri = reference_index(&tols);
    let settings = study.describe(&o.solvers, &tols);
    let earlier = open_out(out, &settings)?;
    let mut done: Vec<Option<PeriodRun>> = grid
        .iter()
        .map(|(n, t)| {
            earlier
                .iter()
                .find(|r| &r.solver == n && r.tol.to_bits() == t.to_bits())
                .cloned()
        })
        .collect();
    let kept = done.iter().filter(|d| d.is_some()).count();
    if kept > 0 && !o.quiet {
        eprintln!(
            "kneader compare --periods: {kept} of {} runs finished earlier in {}, kept",
            grid.len(),
            out.display()
        );
    }
    let order: Vec<usize> = std::iter::once(ri)
        .chain((0..grid.len()).filter(|&k| k != ri))
        .collect();
    let csv_path = out.join("periods.csv");
    let write_csv = |done: &[Option<PeriodRun>]| -> Result<()> {
        let runs: Vec<&PeriodRun> = done.iter().flatten().collect();
        Ok(crate::output::write_atomic(
            &csv_path,
            csv(&runs, done[ri].as_ref()).as_bytes(),
        )?)
    };
    for k in order {
        if done[k].is_some() {
            continue;
        }
        let (name, tol) = &grid[k];
        let pb = crate::experiment::batch::progress_bar(study.total_steps(), o.quiet);
        pb.set_message(format!("steps, {name} tol {tol:e}"));
        let r = study.run(name, *tol, |s| pb.set_position(s))?;
        pb.finish_and_clear();
        if !o.quiet {
            match &r.outcome {
                Ok(m) => eprintln!(
                    "kneader compare --periods: {name} tol {tol:e}: {:.2} s ({:.2} s CPU), {} steps, {:.1} it/step, {:.1} inner/step, {} not converged, {} tightened, max overlap {:.2e} r",
                    m.wall_s,
                    m.cpu_s,
                    m.steps,
                    m.iterations_per_step,
                    m.inner_per_step,
                    m.not_converged,
                    m.tightened,
                    m.max_overlap
                ),
                Err(e) => eprintln!("kneader compare --periods: {name} tol {tol:e}: FAILED: {e}"),
            }
        }
        done[k] = Some(r);
        write_csv(&done)?;
    }
    // Also when every run was kept (a finished study run again): the same file.
    write_csv(&done)?;
    let runs: Vec<Option<&PeriodRun>> = done.iter().map(Option::as_ref).collect();
    let mut md = summary(&study, o, &grid, &runs, ri);
    let cs = curves(&grid, &runs, ri);
    let stem = out.join("periods_work_precision");
    if cs.is_empty() {
        let _ = writeln!(
            md,
            "\nNo figure: no run besides the reference has a finite, nonzero difference to it."
        );
        for ext in ["svg", "png"] {
            std::fs::remove_file(stem.with_extension(ext)).ok();
        }
    } else {
        super::plot::write(
            &stem,
            "whole kneading periods: |period-average stress - tightest run| vs time per period",
            "wall time per period (s)",
            "max(|d sigma_x|, |d sigma_y|) r/F_c per period",
            &cs,
        )?;
        let _ = writeln!(
            md,
            "\nFigure `periods_work_precision.{{svg,png}}`: x = wall time per period (median over periods), y = max(|Δσ̄_x|, |Δσ̄_y|) per period against the reference (median; bar: smallest to largest period)."
        );
    }
    crate::output::write_atomic(&out.join("summary.md"), md.as_bytes())?;
    eprintln!(
        "kneader compare --periods: {} runs -> {}",
        grid.len(),
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn measured(sx: &[f64]) -> Measured {
        Measured {
            wall_s: 1.5,
            cpu_s: f64::NAN,
            steps: 720,
            iterations_per_step: 12.25,
            inner_per_step: 30.125,
            not_converged: 3,
            tightened: 1,
            cohesion_not_converged: 0,
            max_overlap: 2e-4,
            over_budget: false,
            periods: sx
                .iter()
                .map(|&x| Period {
                    sigma_x: x,
                    sigma_y: 0.1 + x,
                    wall_s: 0.75,
                    steps: 360,
                })
                .collect(),
        }
    }

    /// A failed run is one row with its message (commas and quotes kept); the file reads back
    /// to the same runs, bit for bit, and the differences are taken to the reference.
    #[test]
    fn rows_round_trip_with_a_failed_run() {
        let ok = PeriodRun {
            solver: "nsgs-f3".into(),
            tol: 1e-4,
            outcome: Ok(measured(&[0.1 + 0.2, 1.0 / 3.0])),
        };
        let rf = PeriodRun {
            solver: "newton".into(),
            tol: 1e-6,
            outcome: Ok(measured(&[0.25, 0.5])),
        };
        let bad = PeriodRun {
            solver: "clarabel".into(),
            tol: 1e-6,
            outcome: Err("step 7: solver clarabel: it said \"no\", twice".into()),
        };
        let text = csv(&[&rf, &ok, &bad], Some(&rf));
        assert_eq!(text.lines().count(), 1 + 2 + 2 + 1, "{text}");
        let last = text.lines().last().unwrap();
        assert!(last.starts_with("clarabel,1e-6,error,,NaN,"), "{last}");
        let back = parse_csv(&text, Path::new("periods.csv")).unwrap();
        // NaN != NaN: compare the bits through the text again.
        assert_eq!(back.len(), 3);
        assert_eq!(back[2], bad);
        assert_eq!(csv(&back.iter().collect::<Vec<_>>(), Some(&back[0])), text);
        let d = ok.deviation(Some(&rf));
        assert_eq!(d, vec![(0.1 + 0.2) - 0.25, 0.5 - 1.0 / 3.0]);
        assert!(bad.deviation(Some(&rf)).is_empty());
        assert!(ok.deviation(Some(&bad)).iter().all(|x| x.is_nan()));
        let bad_header = text.replacen("solver,", "variant,", 1);
        let e = parse_csv(&bad_header, Path::new("p.csv")).unwrap_err();
        assert!(e.to_string().starts_with("p.csv: header"), "{e}");
    }

    #[test]
    fn the_reference_is_the_first_smallest_tolerance() {
        assert_eq!(reference_index(&[1e-4, 1e-6, 1e-5]), 1);
        assert_eq!(reference_index(&[1e-6]), 0);
    }
}
