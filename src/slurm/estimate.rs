//! Time limits estimated from the configuration, from costs measured on this project's machine.
//!
//! **Experiment runs.** A run is its compaction plus `P` kneading periods; almost all of its CPU
//! time is NSGS sweeps (`notes/kneading.md` §6). The model, per step:
//!
//! ```text
//!   c(N, tol, I_c, dt) = c_1000 (N/1000)^1.45 (tol/1e-4)^-0.8 (I_c/1e-3)^-0.33 (dt/4e-4)^0.5
//! ```
//!
//! with `c_1000 = 27 ms`: the paper-size fraction (N = 1000, both ν, focus 3) took 775 s CPU
//! for 28 719 steps. The exponent of N joins that to the quick preset (N = 100: about 1 ms per
//! step). The other factors are the sweeps per step of the limit study at N = 200
//! (`notes/kneading.md` §2): tol ÷ 10 → 6.3× the sweeps, I_c 1e-2 → 0.48×, dt × 10 at
//! tol 1e-5 → 21× (the model: 20×). The steps are the run's kneading steps plus one period's
//! worth for the compaction (measured: 0.3–1 period). The model errs on the slow side where it
//! errs most (I_c = 1e-4 at tol 1e-6: 4× the measured sweeps) and is 1.8× fast at dt ÷ 10.
//!
//! **Task limit** = a safety factor ([`SAFETY`] for experiment runs, 1 for hard-case runs,
//! whose estimate is already a bound) × the task's estimated wall time + [`STARTUP_MIN`]
//! minutes, at least [`MIN_TASK_MIN`]. A task runs its runs on `threads` workers, so its wall time is
//! `max(longest run, Σ runs / min(threads, runs))`. A task that hits its limit loses only the
//! run in progress; `--time` overrides the estimate.
//!
//! **Hard-case runs** are bounded by their time budget: a run and its reference run, each at
//! most the budget (plus one step), so `2 × budget + 1 min`. Without a budget a small run takes
//! seconds (141 runs in 2 min, `notes/hardcases.md`) and is given [`HARDCASE_SMALL_S`]; a full
//! one is given [`HARDCASE_FULL_S`] (at 120 s the full suite took 35 min for 141 runs, and
//! Clarabel on the confined packing needs ~30 s per step, so unbudgeted full runs are long).

use super::plan::{Minutes, Plan};
use crate::experiment::{Config, RunSpec};

/// CPU seconds per step at N = 1000 and the default dt, tol and I_c (focus 3).
pub const STEP_CPU_S_N1000: f64 = 0.027;
/// Factor between the estimate and the limit asked for.
pub const SAFETY: f64 = 3.0;
/// Minutes added to every task limit (start-up, file system, analysis).
pub const STARTUP_MIN: u64 = 5;
/// Smallest task limit (minutes).
pub const MIN_TASK_MIN: u64 = 10;
/// Limit of the merge job (minutes): copying runs and writing the report.
pub const MERGE_MIN: u64 = 30;
/// Assumed seconds per hard-case run at `--size small` without a budget.
pub const HARDCASE_SMALL_S: f64 = 60.0;
/// Assumed seconds per hard-case run at `--size full` without a budget.
pub const HARDCASE_FULL_S: f64 = 1800.0;

/// Estimated CPU seconds of one experiment run (module docs).
pub fn run_cpu_s(cfg: &Config, spec: &RunSpec) -> f64 {
    let spp = cfg
        .knead_settings(spec.nu)
        .map_or(0, |s| s.steps_per_period) as f64;
    let steps = cfg.knead_steps(spec) as f64 + spp;
    let per_step = STEP_CPU_S_N1000
        * (cfg.n as f64 / 1000.0).powf(1.45)
        * (cfg.tol / crate::knead::DEFAULT_TOL).powf(-0.8)
        * (cfg.ic / crate::knead::DEFAULT_IC).powf(-0.33)
        * (cfg.dt / crate::knead::DEFAULT_DT).powf(0.5);
    steps * per_step
}

/// Estimated seconds of one hard-case run with the given budget (the smaller of the command's
/// and the case's), at `full` size or not.
pub fn hardcase_run_s(budget: Option<f64>, full: bool) -> f64 {
    match budget {
        Some(b) => 2.0 * b + 60.0,
        None if full => HARDCASE_FULL_S,
        None => HARDCASE_SMALL_S,
    }
}

/// The time limit of the array's tasks: the largest over tasks of the limit for its runs
/// (`run_s[i]`: estimated seconds of run i of the global list; `safety`: the factor applied).
pub fn task_limit(run_s: &[f64], plan: &Plan, threads: usize, safety: f64) -> Minutes {
    plan.ranges()
        .map(|r| {
            let runs = &run_s[r];
            let longest = runs.iter().copied().fold(0.0, f64::max);
            let workers = threads.clamp(1, runs.len().max(1)) as f64;
            let wall = longest.max(runs.iter().sum::<f64>() / workers);
            let m = Minutes::ceil_of_seconds(safety * wall).0 + STARTUP_MIN;
            Minutes(m.max(MIN_TASK_MIN))
        })
        .max()
        .unwrap_or(Minutes(MIN_TASK_MIN))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Preset;

    fn cpu(cfg: &Config) -> f64 {
        cfg.run_list().iter().map(|s| run_cpu_s(cfg, s)).sum()
    }

    #[test]
    fn the_model_reproduces_its_calibration_within_its_stated_margins() {
        // Paper-size fraction: 775 s CPU measured (module docs); the model adds one period of
        // steps per run for the compaction, where 0.3-1 were measured: 1.0-1.4x.
        let mut frac = Config::preset(Preset::Paper);
        frac.runs = 1;
        frac.periods = 2;
        let r = cpu(&frac) / 775.0;
        assert!((1.0..1.4).contains(&r), "paper fraction: {r}");
        // Quick preset: 75 s CPU measured (notes/kneading.md section 6).
        let r = cpu(&Config::preset(Preset::Quick)) / 75.0;
        assert!((0.8..1.6).contains(&r), "quick: {r}");
        // A paper run is about a quarter of an hour of CPU (notes/kneading.md: ~14 min).
        let paper = Config::preset(Preset::Paper);
        let mean = cpu(&paper) / paper.run_list().len() as f64;
        assert!((600.0..1500.0).contains(&mean), "paper run: {mean} s");
    }

    #[test]
    fn tighter_tolerances_and_slower_rates_cost_more() {
        let base = Config::preset(Preset::Quick);
        let spec = base.run_list()[0];
        let t = |c: Config| run_cpu_s(&c, &spec) / run_cpu_s(&base, &spec);
        let tol = t(Config {
            tol: base.tol / 10.0,
            ..base.clone()
        });
        assert!((6.0..6.6).contains(&tol), "{tol}");
        assert!(
            t(Config {
                ic: 1e-4,
                ..base.clone()
            }) > 2.0
        );
    }

    #[test]
    fn task_limits_take_the_slowest_task_and_the_threads() {
        let plan = Plan::new(4, 2).unwrap();
        // Task 1 holds a one-hour run: 3 h + 5 min, on one thread or two.
        let s = [60.0, 60.0, 3600.0, 60.0];
        assert_eq!(task_limit(&s, &plan, 1, SAFETY), Minutes(3 * 61 + 5));
        assert_eq!(task_limit(&s, &plan, 2, SAFETY), Minutes(180 + 5));
        // Short runs get the minimum.
        assert_eq!(
            task_limit(&[1.0; 4], &plan, 1, SAFETY),
            Minutes(MIN_TASK_MIN)
        );
        // Two 1000 s runs on two threads take 1000 s, on one 2000 s.
        let plan = Plan::new(2, 2).unwrap();
        assert_eq!(task_limit(&[1000.0; 2], &plan, 2, SAFETY), Minutes(50 + 5));
        assert_eq!(task_limit(&[1000.0; 2], &plan, 1, SAFETY), Minutes(100 + 5));
        // A bound (hard cases) is not inflated.
        assert_eq!(task_limit(&[1500.0; 2], &plan, 1, 1.0), Minutes(50 + 5));
    }
}
