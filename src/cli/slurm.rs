//! `--slurm DIR` of `kneader experiment` (every preset) and `kneader hardcases`: write a job
//! array and its merge job instead of computing (see [`crate::slurm`]).

use super::slurm_args::{SlurmArgs, absolute};
use crate::slurm::{self, JobSet, Plan, estimate};
use anyhow::{Context, Result, bail};
use std::path::Path;

/// Slurm's default `MaxArraySize` (array indices 0..1000).
const MAX_ARRAY_TASKS: usize = 1001;

/// What the tasks compute, for [`write_job_set`].
struct Work {
    /// Job name.
    name: String,
    /// Arguments of every task (without `--runs` and `--out`).
    task_args: Vec<String>,
    /// Estimated seconds of each run of the global list.
    run_s: Vec<f64>,
    /// CPUs (worker threads) per task.
    cpus: usize,
    /// Factor between the estimate and the time limit.
    safety: f64,
}

/// Plan, estimate and write the job set; print what was written.
fn write_job_set(sa: &SlurmArgs, dir: &Path, out: &Path, w: Work) -> Result<()> {
    let Work {
        name,
        task_args,
        run_s,
        cpus,
        safety,
    } = w;
    let plan = Plan::new(run_s.len(), sa.runs_per_task.unwrap_or(1))?;
    if plan.tasks() > MAX_ARRAY_TASKS {
        bail!(
            "--runs-per-task {}: {} array tasks exceed Slurm's default MaxArraySize of {MAX_ARRAY_TASKS}; give at least --runs-per-task {}",
            plan.per_task(),
            plan.tasks(),
            run_s.len().div_ceil(MAX_ARRAY_TASKS)
        );
    }
    let dir = absolute(dir)?;
    let estimated = estimate::task_limit(&run_s, &plan, cpus, safety);
    let resources = sa.resources(&dir, cpus, estimated)?;
    let program = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .context("cannot find the kneader program's own path")?;
    let js = JobSet {
        name,
        what: std::iter::once("kneader".to_string())
            .chain(task_args.iter().map(|a| slurm::render::sh_quote(a)))
            .collect::<Vec<_>>()
            .join(" "),
        dir: dir.clone(),
        out: absolute(out)?,
        program,
        task_args,
        plan,
        resources,
    };
    slurm::write(&js)?;
    eprintln!(
        "kneader: wrote a Slurm job set to {}: {} runs in {} array tasks of up to {} (time limit {} each{}), merged into {}; submit with {}/submit.sh",
        dir.display(),
        plan.total(),
        plan.tasks(),
        plan.per_task(),
        js.resources.time,
        if sa.time.is_some() { "" } else { ", estimated" },
        js.out.display(),
        dir.display()
    );
    Ok(())
}

/// Shortest round-trip text of a number (what the command line parses back to the same bits).
fn num(x: f64) -> String {
    x.to_string()
}

/// The options that give exactly `c` (preset plus every field that has an option).
fn experiment_args(c: &crate::experiment::Config, threads: usize) -> Vec<String> {
    let nus: Vec<String> = c.nus.iter().map(|&x| num(x)).collect();
    let mut v: Vec<String> = vec!["experiment".into(), "--preset".into(), c.preset.to_string()];
    let pairs: Vec<(&str, String)> = if c.preset == crate::experiment::Preset::Limit {
        // The study sets dt, tol, I_c, the guard and the spread itself (and refuses them).
        vec![
            ("--n", c.n.to_string()),
            ("--repetitions", c.runs.to_string()),
            ("--periods", c.periods.to_string()),
            ("--nu", nus.join(",")),
            ("--focus", c.focus.to_string()),
            ("--seed", c.seed.to_string()),
            ("--solver", c.solver.label()),
            ("--cohesion-rule", c.cohesion_rule.clone()),
            ("--wall-stiffness", num(c.wall_stiffness)),
        ]
    } else {
        vec![
            ("--n", c.n.to_string()),
            ("--repetitions", c.runs.to_string()),
            ("--periods", c.periods.to_string()),
            ("--nu", nus.join(",")),
            ("--dt", num(c.dt)),
            ("--tol", num(c.tol)),
            ("--ic", num(c.ic)),
            ("--radius-spread", num(c.radius_spread)),
            ("--focus", c.focus.to_string()),
            ("--overlap-budget", num(c.overlap_budget)),
            ("--guard-levels", c.guard_levels.to_string()),
            ("--seed", c.seed.to_string()),
            ("--solver", c.solver.label()),
            ("--cohesion-rule", c.cohesion_rule.clone()),
            ("--wall-stiffness", num(c.wall_stiffness)),
        ]
    };
    for (k, val) in pairs {
        v.push(k.into());
        v.push(val);
    }
    if !c.guard_fallback.is_empty() {
        v.extend(["--guard-fallback".into(), c.guard_fallback.clone()]);
    }
    if c.wall_yield > 0.0 {
        v.extend(["--wall-yield".into(), num(c.wall_yield)]);
    }
    if let Some(dt) = c.knead_dt {
        v.extend(["--knead-dt".into(), num(dt)]);
    }
    if !c.knead_solver.is_empty() {
        v.extend(["--knead-solver".into(), c.knead_solver.clone()]);
    }
    if let Some(t) = c.knead_tol {
        v.extend(["--knead-tol".into(), num(t)]);
    }
    v.extend(["--threads".into(), threads.to_string(), "--quiet".into()]);
    v
}

/// Parse task arguments back (with a placeholder `--out`).
fn parse_experiment(args: &[String]) -> Result<super::experiment::Args> {
    let cli = super::Cli::try_parse_from(
        ["kneader"]
            .into_iter()
            .map(String::from)
            .chain(args.iter().cloned())
            .chain(["--out".into(), "x".into()]),
    )
    .map_err(|e| anyhow::anyhow!("{}", e.to_string().lines().next().unwrap_or("")))?;
    match cli.command {
        super::Command::Experiment(a) => Ok(*a),
        _ => bail!("not an experiment command"),
    }
}

use clap::Parser as _;

/// `kneader experiment ... --slurm DIR`.
pub fn experiment(a: &super::experiment::Args, dir: &Path) -> Result<()> {
    if a.views.vtk_every.is_some() || a.views.movie {
        bail!(
            "--vtk-every and --movie are not passed on to Slurm tasks; compute those runs without --slurm (e.g. --runs 0..2)"
        );
    }
    if a.runs.is_some() {
        bail!(
            "--runs and --slurm: the job array computes the whole run list, split by --runs-per-task"
        );
    }
    let threads = a.threads.unwrap_or(1);
    if threads == 0 {
        bail!("--threads 0: a task needs at least 1 thread");
    }
    let cfg = super::experiment::config(a)?;
    let args = experiment_args(&cfg, threads);
    // The tasks must compute this very configuration: check that their options give it.
    let back = super::experiment::config(&parse_experiment(&args)?)?;
    if back != cfg {
        bail!(
            "the configuration cannot be written as task options ({})",
            cfg.differences(&back).join("; ")
        );
    }
    let run_s: Vec<f64> = if cfg.preset == crate::experiment::Preset::Limit {
        crate::experiment::limit::study_runs(&cfg, Path::new(""))
            .iter()
            .map(|(c, _, spec)| estimate::run_cpu_s(c, spec))
            .collect()
    } else {
        cfg.run_list()
            .iter()
            .map(|spec| estimate::run_cpu_s(&cfg, spec))
            .collect()
    };
    let task_args = args;
    let work = Work {
        name: format!("kneader-{}", a.preset),
        task_args,
        run_s,
        cpus: threads,
        safety: estimate::SAFETY,
    };
    write_job_set(&a.slurm, dir, &a.out, work)
}

/// `kneader hardcases ... --slurm DIR`: one run = one case with one solver, on one CPU.
pub fn hardcases(a: &super::hardcases::Args, dir: &Path) -> Result<()> {
    if a.runs.is_some() {
        bail!(
            "--runs and --slurm: the job array computes the whole run list, split by --runs-per-task"
        );
    }
    if a.record_unconverged.is_some() {
        bail!(
            "--record-unconverged and --slurm: record on one machine (it is a diagnosis of a few runs)"
        );
    }
    let kinds = super::hardcases::kinds(a)?;
    if let Some(b) = a.time_budget
        && !(b.is_finite() && b > 0.0)
    {
        bail!("--time-budget: {b} must be a positive number of seconds");
    }
    let cases_dir = absolute(&super::hardcases::cases_dir(a)?)?;
    let cases = super::hardcases::select_cases(&cases_dir, a.size, &a.only)?;
    let full = a.size == crate::hardcases::Size::Full;
    let mut run_s = Vec::new();
    for c in &cases {
        let budget = match (a.time_budget, c.time_budget_s) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        };
        run_s.extend(kinds.iter().map(|_| estimate::hardcase_run_s(budget, full)));
    }
    let solvers: Vec<String> = kinds.iter().map(|k| k.label()).collect();
    let mut args: Vec<String> = vec![
        "hardcases".into(),
        "--size".into(),
        a.size.key().into(),
        "--solvers".into(),
        solvers.join(","),
        "--cases".into(),
        cases_dir.to_string_lossy().into_owned(),
    ];
    if !a.only.is_empty() {
        args.extend(["--only".into(), a.only.join(",")]);
    }
    if let Some(b) = a.time_budget {
        args.extend(["--time-budget".into(), num(b)]);
    }
    args.push("--quiet".into());
    // Hard-case estimates are bounds (budgets), not inflated.
    let work = Work {
        name: "kneader-hardcases".into(),
        task_args: args,
        run_s,
        cpus: 1,
        safety: 1.0,
    };
    write_job_set(&a.slurm, dir, &a.out, work)
}
