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
//! That model is NSGS's. The other solver families cost differently per step, and a limit that
//! is too short does not finish a run (a resubmitted task continues it from its last
//! checkpoint, but needs one resubmission per limit), so each family has its own constant and
//! tolerance and time-step exponents; the N and I_c factors are NSGS's (Newton's
//! solve costs N^1.5 in `notes/newton.md`, "Scaling with N"):
//!
//! ```text
//!   Newton:   c = 1.3 s   (N/1000)^1.45 (tol/1e-4)^-0.1 (I_c/1e-3)^-0.33 (dt/4e-4)^0.25
//!   Clarabel: c = 3.9 s   (N/1000)^1.45                 (I_c/1e-3)^-0.33 (dt/4e-4)^0.5
//! ```
//!
//! Newton's constants are fitted to the whole runs of the dt study (times: `notes/cluster.md`)
//! (N = 200, ν = 0.63, tol 1e-5, walls yielding at 30 F_c; `newton-hybrid` and `newton`):
//! median 155 ms a step at dt 4e-4 (12 runs), 90–94 ms at dt 4e-5 (one run of each), hence the
//! dt exponent 0.23–0.30; the tolerance exponent is from the N = 1000 kneading segment (Newton
//! at 1e-10 costs 3.6× Newton at 1e-4). NSGS's model gave those runs 1/9 and 1/17 of their time,
//! i.e. limits at a third to a sixth of what the runs took. ν = 0.63 is Newton's dear state
//! (a whole run at ν = 0.42, same set-up and dt 4e-4, took 957 s for 10 800 kneading steps:
//! 66 ms a step against 155 ms), so at ν = 0.42 this errs long (2.4×), which costs queue time
//! and not runs. Clarabel's constant is its
//! exact-law kneading segment at N = 250 (`notes/solver-comparison.md` §6a: 79 s for 150 steps
//! at tol 1e-6, interior-point iterations hardly depending on the tolerance), the relaxed law a
//! tenth of it (one QP instead of the fixed point: 42 ms against 430 ms in the benches, §5);
//! neither is fitted to a whole run. APGD takes NSGS's model (its whole periods at 1e-4 cost
//! 0.7–0.93× NSGS's; at 1e-6 the model errs long), ADMM ten times it (`notes/fast-solver.md`).
//!
//! **Task limit** = a safety factor ([`SAFETY`] for experiment runs, 1 for hard-case runs,
//! whose estimate is already a bound) × the task's estimated wall time + [`STARTUP_MIN`]
//! minutes, at least [`MIN_TASK_MIN`]. A task runs its runs on `threads` workers, so its wall time is
//! `max(longest run, Σ runs / min(threads, runs))`. A task that hits its limit loses only what
//! its run in progress computed since its last checkpoint (at most 10 minutes,
//! [`crate::experiment::checkpoint`]); `--time` overrides the estimate.
//!
//! **Hard-case runs** are bounded by their time budget: a run and its reference run, each at
//! most the budget (plus one step), so `2 × budget + 1 min`. Without a budget a small run takes
//! seconds (141 runs in 2 min, `notes/hardcases.md`) and is given [`HARDCASE_SMALL_S`]; a full
//! one is given [`HARDCASE_FULL_S`] (at 120 s the full suite took 35 min for 141 runs, and
//! Clarabel on the confined packing needs ~30 s per step, so unbudgeted full runs are long).

use super::plan::{Minutes, Plan};
use crate::experiment::{Config, RunSpec};
use ccp_solvers::registry::SolverSpec;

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

/// Newton's CPU seconds per step at N = 1000 and the default dt, tol and I_c (module docs).
pub const NEWTON_STEP_CPU_S_N1000: f64 = 1.3;
/// Exact-law Clarabel's CPU seconds per step at N = 1000 and the default dt and I_c.
pub const CLARABEL_STEP_CPU_S_N1000: f64 = 3.9;
/// The relaxed law's cost relative to the exact law's (one QP a step, no fixed point).
pub const CLARABEL_RELAXED_FACTOR: f64 = 0.1;
/// ADMM's cost relative to NSGS's model (recorded N = 1000 steps at 1e-4, `notes/fast-solver.md`).
pub const ADMM_FACTOR: f64 = 10.0;

/// Per-step cost model of a solver family: seconds at N = 1000 and the defaults, and the
/// exponents of tol/1e-4 and dt/4e-4.
struct StepCost {
    at_n1000: f64,
    tol_exp: f64,
    dt_exp: f64,
}

fn step_cost(solver: &SolverSpec) -> StepCost {
    match solver {
        SolverSpec::Newton(_) => StepCost {
            at_n1000: NEWTON_STEP_CPU_S_N1000,
            tol_exp: -0.1,
            dt_exp: 0.25,
        },
        SolverSpec::Clarabel(c) => StepCost {
            at_n1000: CLARABEL_STEP_CPU_S_N1000
                * if !c.exact {
                    CLARABEL_RELAXED_FACTOR
                } else {
                    1.0
                },
            tol_exp: 0.0,
            dt_exp: 0.5,
        },
        // Measured on recorded N = 1000 kneading steps at 1e-4: 6–30× APGD's time, which is
        // about NSGS's (`notes/fast-solver.md`); not fitted to a whole run.
        SolverSpec::Admm(_) => StepCost {
            at_n1000: ADMM_FACTOR * STEP_CPU_S_N1000,
            tol_exp: -0.8,
            dt_exp: 0.5,
        },
        // NSGS, and APGD: at 1e-4 a whole period costs 0.7–0.93× NSGS's, at 1e-6 4.4× NSGS's
        // at 1e-4 (N = 250), where NSGS's tolerance exponent says 40×: its limits err long.
        _ => StepCost {
            at_n1000: STEP_CPU_S_N1000,
            tol_exp: -0.8,
            dt_exp: 0.5,
        },
    }
}

/// Estimated CPU seconds of one experiment run (module docs).
pub fn run_cpu_s(cfg: &Config, spec: &RunSpec) -> f64 {
    let spp = cfg
        .knead_settings(spec.nu)
        .map_or(0, |s| s.steps_per_period) as f64;
    let steps = cfg.knead_steps(spec) as f64 + spp;
    // The kneading's numerics (a numerical-error reference kneads with others than it compacts
    // with; the steps are mostly kneading steps).
    let solver = cfg
        .knead_solver_spec()
        .unwrap_or_else(|_| cfg.solver.clone());
    let c = step_cost(&solver);
    let (tol, dt) = (cfg.knead_tol.unwrap_or(cfg.tol), cfg.knead_dt_requested());
    let per_step = c.at_n1000
        * (cfg.n as f64 / 1000.0).powf(1.45)
        * (tol / crate::knead::DEFAULT_TOL).powf(c.tol_exp)
        * (cfg.ic / crate::knead::DEFAULT_IC).powf(-0.33)
        * (dt / crate::knead::DEFAULT_DT).powf(c.dt_exp);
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
        // Measured when the paper preset kneaded at its compaction step 4e-4.
        let mut frac = Config::preset(Preset::Paper);
        frac.runs = 1;
        frac.periods = 2;
        frac.knead_dt = None;
        let r = cpu(&frac) / 775.0;
        assert!((1.0..1.4).contains(&r), "paper fraction: {r}");
        // The quick preset of then (nu = 0.42, 3 runs, 3 periods): 75 s CPU measured
        // (notes/journal/kneading.md, 2026-12-14).
        let old_quick = Config {
            nus: vec![0.42],
            runs: 3,
            periods: 3,
            ..Config::preset(Preset::Quick)
        };
        let r = cpu(&old_quick) / 75.0;
        assert!((0.8..1.6).contains(&r), "quick of 2026-12-14: {r}");
        // Today's quick preset (both nu, 4 runs, 4 periods, walls yielding at 30 F_c, the
        // energy cohesion rule): 345 s CPU measured (notes/kneading.md section 6, 2026-12-24).
        // The model gives 0.59 of it: it has no nu dependence, and at N = 100 a step at
        // nu = 0.63 takes twice the sweeps of one at 0.42 (140-150 against 70-85); within the
        // safety factor of the task limits, but short.
        let r = cpu(&Config::preset(Preset::Quick)) / 345.0;
        assert!((0.5..1.6).contains(&r), "quick: {r}");
        // A paper run kneaded at dt 4e-4 was about a quarter of an hour of CPU
        // (notes/kneading.md: ~14 min).
        let paper = Config::preset(Preset::Paper);
        let coarse = Config {
            knead_dt: None,
            ..paper.clone()
        };
        let mean = cpu(&coarse) / coarse.run_list().len() as f64;
        assert!(
            (600.0..1500.0).contains(&mean),
            "paper run at dt 4e-4: {mean} s"
        );
        // Its kneading step 1e-4 (decision 0006) costs 1.7-2.0x per period, measured side by
        // side over 12 paired runs (notes/numerics/paper/numerics.md).
        let r = cpu(&paper) / cpu(&coarse);
        assert!((1.7..=2.1).contains(&r), "paper at dt 1e-4 / 4e-4: {r}");
    }

    /// The dt study's configuration (`notes/kneading.md`): N = 200, ν = 0.63, tol 1e-5, walls
    /// yielding at 30 F_c.
    fn dt_study(solver: &str, dt: f64) -> Config {
        Config {
            n: 200,
            nus: vec![0.63],
            tol: 1e-5,
            dt,
            wall_yield: 30.0,
            // The dt study ran 3 periods; the quick preset's count has moved since.
            periods: 3,
            solver: solver.parse().unwrap(),
            ..Config::preset(Preset::Quick)
        }
    }

    fn mean_run(cfg: &Config) -> f64 {
        cpu(cfg) / cfg.run_list().len() as f64
    }

    #[test]
    fn newton_runs_are_estimated_from_their_own_measured_cost() {
        // Measured whole runs (prepare + knead, s; the dt study, notes/cluster.md): newton-hybrid
        // at dt 4e-4 median 995 s over 12 runs (786 ... 1128 without the two that shared their
        // core), at dt 4e-5 5791 s; plain newton 1025 and 1457 s, and 6011 s.
        for (solver, dt, measured) in [
            ("newton-hybrid", 4e-4, 995.0),
            ("newton-hybrid", 4e-5, 5791.0),
            ("newton", 4e-4, 1025.0),
            ("newton", 4e-5, 6011.0),
        ] {
            let r = mean_run(&dt_study(solver, dt)) / measured;
            assert!((0.7..1.4).contains(&r), "{solver} at dt {dt}: {r}");
        }
        // At nu = 0.42 (the same set-up, dt 4e-4, ballistic r000: 957 s) it errs long.
        let cfg = Config {
            nus: vec![0.42],
            ..dt_study("newton", 4e-4)
        };
        let r = run_cpu_s(&cfg, &cfg.run_list()[0]) / 957.0;
        assert!((1.0..3.0).contains(&r), "newton at nu 0.42: {r}");
        // NSGS's model gave the fine-step run a sixth of its time; now its task limit covers
        // the measured run with the safety factor's room.
        let cfg = dt_study("newton-hybrid", 4e-5);
        let s: Vec<f64> = cfg
            .run_list()
            .iter()
            .map(|sp| run_cpu_s(&cfg, sp))
            .collect();
        let plan = Plan::new(s.len(), 1).unwrap();
        let limit = task_limit(&s, &plan, 1, SAFETY).0 as f64 * 60.0;
        assert!(limit > 2.0 * 5791.0, "limit {limit} s");
        // The same configuration with NSGS is estimated cheaper, Clarabel dearer, the relaxed
        // law cheaper than the exact one.
        let nsgs = mean_run(&dt_study("nsgs", 4e-4));
        let newton = mean_run(&dt_study("newton", 4e-4));
        let clarabel = mean_run(&dt_study("clarabel", 4e-4));
        let relaxed = mean_run(&dt_study("clarabel-relaxed", 4e-4));
        assert!(nsgs < newton && newton < clarabel && relaxed < clarabel);
        // APGD takes NSGS's model; ADMM is dearer by its factor.
        let apgd = mean_run(&dt_study("apgd", 4e-4));
        let admm = mean_run(&dt_study("admm", 4e-4));
        assert_eq!(apgd, nsgs);
        assert!((admm / nsgs - ADMM_FACTOR).abs() < 1.0, "{}", admm / nsgs);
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
