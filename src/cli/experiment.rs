//! `kneader experiment`: the paper's kneading experiment in one command (see
//! [`crate::experiment`]): both preparations, R runs each, in parallel across runs (rayon), with
//! a progress bar; then statistics, verdicts, curves, figures and `summary.md`.
//!
//! Rerunning the same command resumes (finished runs are skipped), and with a larger
//! `--repetitions` extends the experiment (its finished runs are runs of the larger one, same
//! seeds); `--runs a..b` computes a
//! subset of the run list, to be merged with `kneader aggregate`; `--slurm DIR` writes a Slurm
//! job array doing both ([`super::slurm`], called by the dispatcher for `--slurm DIR`).

use crate::experiment::batch::BatchOptions;
use crate::experiment::{CheckpointPolicy, Config, Preset, analysis, compute_runs_with, limit};
use crate::views::ViewRequest;
use anyhow::{Result, bail};
use std::path::PathBuf;

/// Arguments of `kneader experiment`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Preset: tiny (smoke test of the machinery, seconds), quick (the main job: N = 100, nu =
    /// 0.42 and 0.63, 4 runs, 4 periods, walls yielding at 30 F_c; about 340 s of CPU, 3 minutes
    /// on 2 idle cores), paper (N = 1000, nu = 0.42 and 0.63, 20 runs, 10 periods, walls
    /// yielding at 30 F_c, kneaded at dt 1e-4; about 61-65 CPU hours, accumulated run by run in notes/paper, see
    /// notes/paper-preset.md), limit (quasi-static plateau study over I_c, dt and tol).
    #[arg(long, default_value = "quick")]
    pub preset: String,
    /// Output directory (created; an existing one with the same settings is resumed, one that
    /// differs only in fewer repetitions is extended).
    #[arg(long)]
    pub out: PathBuf,
    /// Compute only these runs of the global list: a..b (half-open) or k; merge with `kneader aggregate`.
    #[arg(long)]
    pub runs: Option<String>,
    /// Override: discs per sample (count).
    #[arg(long)]
    pub n: Option<usize>,
    /// Override: repetitions per preparation and volume fraction (count).
    #[arg(long)]
    pub repetitions: Option<usize>,
    /// Override: kneading periods after t = 0 (count, >= 2).
    #[arg(long)]
    pub periods: Option<usize>,
    /// Override: volume fractions (comma separated; 0.42 and/or 0.63).
    #[arg(long, value_delimiter = ',')]
    pub nu: Option<Vec<f64>>,
    /// Override: time step (units 1/|eps_dot|), of the compaction and, without --knead-dt, of
    /// the kneading too (the paper preset kneads at 1e-4 otherwise).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Override: solver (a registry name or variant; default nsgs, with --focus sweeps).
    #[arg(long, help = format!(
        "Override: solver (a registry name: {}; or a variant: nsgs-f3, newton-hybrid, ...; default nsgs, with --focus sweeps)",
        super::solver_help::names()
    ))]
    pub solver: Option<String>,
    /// Override: solver tolerance (dimensionless).
    #[arg(long, allow_negative_numbers = true)]
    pub tol: Option<f64>,
    /// Knead with another time step than the preparation and compaction (units 1/|eps_dot|;
    /// default: --dt, and 1e-4 for the paper preset, notes/decisions/0006-paper-knead-step.md):
    /// e.g. a numerical-error reference, kneading the same compacted states as the experiment
    /// without it (compare them with `kneader numerics`). --knead-dt equal to --dt kneads at
    /// the compaction's step. The sample blocks keep their duration, so every * dt / knead-dt
    /// must be a whole number.
    #[arg(long, allow_negative_numbers = true)]
    pub knead_dt: Option<f64>,
    /// Knead with another solver than the compaction (a registry name or variant; default:
    /// --solver): a numerical-error reference, e.g. nsgs-f3-c10-p0.003 at a tighter --knead-tol.
    #[arg(long)]
    pub knead_solver: Option<String>,
    /// Knead at another solver tolerance than the compaction (dimensionless; default: --tol): a
    /// numerical-error reference, e.g. tol / 100.
    #[arg(long, allow_negative_numbers = true)]
    pub knead_tol: Option<f64>,
    /// Override: rate number I_c (dimensionless).
    #[arg(long, allow_negative_numbers = true, conflicts_with = "cohesion")]
    pub ic: Option<f64>,
    /// Cohesion F_c (units rho r^4 eps_dot^2, e.g. the paper's 1e22): mapped to a rate number
    /// and clamped to the default I_c when unresolvable (printed).
    #[arg(long, allow_negative_numbers = true)]
    pub cohesion: Option<f64>,
    /// Override: polydispersity, radii uniform in [1 - s, 1 + s] (units of r; 0 = monodisperse).
    #[arg(long)]
    pub radius_spread: Option<f64>,
    /// Override: NSGS focus sweeps per full sweep (count; 0 = plain sweeps; default 3).
    #[arg(long)]
    pub focus: Option<usize>,
    /// Override: overlap budget of the solver guard per step (units of r).
    #[arg(long)]
    pub overlap_budget: Option<f64>,
    /// Override: ten-fold tolerance tightenings of the guard (count; 0 = no guard).
    #[arg(long)]
    pub guard_levels: Option<usize>,
    /// Fallback solver of the overlap guard, VARIANT:TOL (e.g. newton:1e-10; keep it tight): a
    /// step still over the overlap budget at the tightest level, or not converged, is solved
    /// once more with it (default: none; src/knead/guard.rs).
    #[arg(long, value_name = "VARIANT:TOL")]
    pub guard_fallback: Option<String>,
    /// Override: base seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override: discretisation of the cohesion barrier: energy (default: the cohesive work is
    /// F_c times the distance moved in range at every dt), time-in-range, start-of-step (the
    /// first version); see notes/decisions/0002-cohesion-barrier.md.
    #[arg(long)]
    pub cohesion_rule: Option<crate::engine::cohesion::CohesionRule>,
    /// Override: membrane stiffness of the walls (units F_c/r; 0 = rigid walls; default 1e6:
    /// indentation 1e-6 r under F_c); see notes/decisions/0003-strut-steps.md.
    #[arg(long)]
    pub wall_stiffness: Option<f64>,
    /// Override: yield force of the walls (units F_c; default 0: walls do not yield); bounds the
    /// struts of monodisperse rows. See
    /// notes/decisions/0004-yielding-walls.md.
    #[arg(long)]
    pub wall_yield: Option<f64>,
    /// Worker threads (count); default: all cores (with --slurm: 1, the CPUs of each task).
    #[arg(long)]
    pub threads: Option<usize>,
    /// VTK and movie outputs (not part of the configuration: they do not change results).
    #[command(flatten)]
    pub views: crate::cli::view_opts::ViewOpts,
    /// Wall time between two checkpoints of a run in progress (seconds; default 600, i.e.
    /// 10 minutes; 0: after every sample block; `never`: none), saved to DIR/checkpoints/ so that rerunning the command after an
    /// interruption continues each unfinished run where it stopped, with the same results (see
    /// notes/kneading.md, "Checkpoints"). A run that writes VTK frames keeps them in
    /// DIR/checkpoints/ too until it is finished.
    #[arg(long, value_name = "SECONDS", value_parser = parse_checkpoint_every)]
    pub checkpoint_every: Option<CheckpointEvery>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Scheduler options (`--slurm DIR` writes a job array instead of computing).
    #[command(flatten)]
    pub slurm: super::slurm_args::SlurmArgs,
}

/// `--checkpoint-every`: seconds between checkpoints, or none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckpointEvery(pub Option<f64>);

fn parse_checkpoint_every(s: &str) -> std::result::Result<CheckpointEvery, String> {
    if s == "never" {
        return Ok(CheckpointEvery(None));
    }
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(CheckpointEvery(Some(x))),
        _ => Err(format!(
            "'{s}' is not a time: give seconds >= 0 (0: after every sample block) or 'never'"
        )),
    }
}

/// The configuration of the arguments: the preset with the overrides given. The limit study
/// varies dt, tol, I_c, the guard and the spread itself: those options are refused by name, and
/// it studies one volume fraction at a time.
pub fn config(a: &Args) -> Result<Config> {
    let preset: Preset = a.preset.parse()?;
    let mut c = Config::preset(preset);
    if preset == Preset::Limit {
        let refused = [
            ("--dt", a.dt.is_some()),
            ("--knead-dt", a.knead_dt.is_some()),
            ("--knead-solver", a.knead_solver.is_some()),
            ("--knead-tol", a.knead_tol.is_some()),
            ("--tol", a.tol.is_some()),
            ("--ic", a.ic.is_some()),
            ("--cohesion", a.cohesion.is_some()),
            ("--radius-spread", a.radius_spread.is_some()),
            ("--overlap-budget", a.overlap_budget.is_some()),
            ("--guard-levels", a.guard_levels.is_some()),
            ("--guard-fallback", a.guard_fallback.is_some()),
            ("--vtk-every", a.views.vtk_every.is_some()),
            ("--movie", a.views.movie),
        ];
        if let Some((name, _)) = refused.iter().find(|(_, given)| *given) {
            bail!(
                "--preset limit varies dt, tol and I_c itself, so {name} is not accepted; give only --n, --nu, --repetitions, --periods, --seed, --focus, --cohesion-rule, --wall-stiffness, --wall-yield, --runs, --threads"
            );
        }
        if let Some(nu) = &a.nu
            && nu.len() != 1
        {
            bail!(
                "--preset limit studies one volume fraction at a time: --nu takes one value, got {}",
                nu.len()
            );
        }
    }
    if let Some(n) = a.n {
        c.n = n;
    }
    if let Some(r) = a.repetitions {
        c.runs = r;
    }
    if let Some(p) = a.periods {
        c.periods = p;
    }
    if let Some(nu) = &a.nu {
        c.nus = nu.clone();
    }
    if let Some(dt) = a.dt {
        // An explicit step is the kneading's too, unless --knead-dt says otherwise.
        c.dt = dt;
        c.knead_dt = None;
    }
    if let Some(name) = &a.solver {
        c.solver = name
            .parse::<ccp_solvers::SolverSpec>()
            .map_err(|e| anyhow::anyhow!("--solver {name}: {e}"))?;
    }
    if let Some(t) = a.tol {
        c.tol = t;
    }
    if let Some(dt) = a.knead_dt {
        // The compaction's own step is no other step: the configuration of a run kneaded at
        // it is the one written without --knead-dt (so that such runs pair and aggregate).
        c.knead_dt = (dt != c.dt).then_some(dt);
    }
    if let Some(name) = &a.knead_solver {
        c.knead_solver = name.trim().to_string();
    }
    if let Some(t) = a.knead_tol {
        c.knead_tol = Some(t);
    }
    if let Some(ic) = a.ic {
        c.ic = ic;
    }
    if let Some(fc) = a.cohesion {
        let m = crate::knead::map_cohesion(fc).map_err(|e| anyhow::anyhow!("--cohesion: {e}"))?;
        eprintln!("kneader experiment: {}", m.describe());
        c.ic = m.ic;
    }
    if let Some(s) = a.radius_spread {
        c.radius_spread = s;
    }
    if let Some(f) = a.focus {
        super::knead::nsgs_only(&c.solver, "--focus", true)?;
        c.focus = f;
    }
    if let Some(b) = a.overlap_budget {
        c.overlap_budget = b;
    }
    if let Some(l) = a.guard_levels {
        c.guard_levels = l;
    }
    if let Some(f) = &a.guard_fallback {
        c.guard_fallback = f.trim().to_string();
    }
    if let Some(s) = a.seed {
        c.seed = s;
    }
    if let Some(r) = a.cohesion_rule {
        c.cohesion_rule = r.as_str().into();
    }
    if let Some(k) = a.wall_stiffness {
        c.wall_stiffness = k;
    }
    if let Some(f) = a.wall_yield {
        c.wall_yield = f;
    }
    c.validate()?;
    Ok(c)
}

/// What the runs write for looking at them: the paper preset's output includes the movie
/// (run 0 of each preparation), the other presets opt in with --movie. Slurm tasks get it too:
/// their command lines name the preset.
fn view_request(a: &Args, cfg: &Config) -> ViewRequest {
    let mut v = a.views.request();
    v.movie |= cfg.preset == Preset::Paper;
    v
}

/// Run `kneader experiment`.
///
/// With `--slurm DIR` the dispatcher calls [`super::slurm::experiment`] instead.
pub fn run(a: Args) -> Result<()> {
    a.slurm.refuse_without_slurm()?;
    let cfg = config(&a)?;
    if cfg.preset != Preset::Limit {
        for &nu in &cfg.nus {
            let used = cfg.knead_settings(nu)?.dt();
            if let Some(n) = crate::knead::run::dt_rounding(cfg.knead_dt_requested(), used) {
                eprintln!("kneader experiment: nu = {nu}: {n}");
            }
        }
    }
    if a.views.vtk_every == Some(0) {
        bail!("--vtk-every must be at least 1 (steps between VTK frames)");
    }
    let opts = BatchOptions {
        threads: a.threads,
        quiet: a.quiet,
    };
    if cfg.preset == Preset::Limit {
        limit::run(&cfg, &a.out, a.runs.as_deref(), &opts)?;
        return Ok(());
    }
    let out = compute_runs_with(
        &cfg,
        &a.out,
        a.runs.as_deref(),
        &opts,
        view_request(&a, &cfg),
        match a.checkpoint_every {
            Some(CheckpointEvery(every_s)) => CheckpointPolicy {
                every_s,
                interrupt_after: None,
            },
            None => CheckpointPolicy::default(),
        },
    )?;
    if !out.failed.is_empty() {
        bail!(
            "{} run(s) failed (finished runs are kept; rerun to retry): {}",
            out.failed.len(),
            out.failures()
        );
    }
    if out.missing > 0 {
        eprintln!(
            "kneader experiment: {} of {} runs still missing in {}; compute them (--runs) and merge with `kneader aggregate`",
            out.missing,
            cfg.run_list().len(),
            a.out.display()
        );
        return Ok(());
    }
    finish(&cfg, &a.out)
}

/// Analyse a complete experiment directory and print the verdicts.
pub fn finish(cfg: &Config, dir: &std::path::Path) -> Result<()> {
    finish_with(cfg, dir, false)
}

/// [`finish`]; with `partial`, the report over the finished runs (`aggregate --partial`).
pub fn finish_with(cfg: &Config, dir: &std::path::Path, partial: bool) -> Result<()> {
    let verdicts = analysis::analyze_with(cfg, dir, partial)?;
    for v in verdicts {
        // Capitals so that a refuted claim stands out in a scrolling terminal.
        let h = match v.decision {
            analysis::Decision::DoesNotHold => "does NOT hold".into(),
            _ => v.outcome(),
        };
        let num = if v.computed() {
            format!("; numerical error: {}", v.numerical_error())
        } else {
            String::new()
        };
        if v.statistic.is_empty() {
            eprintln!("  {} -> {h}{num}", v.claim);
        } else {
            eprintln!("  {} -> {h}: {}{num}", v.claim, v.statistic);
        }
    }
    eprintln!(
        "kneader experiment: wrote {}",
        dir.join("summary.md").display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        a: Args,
    }

    fn request(args: &[&str]) -> ViewRequest {
        let a = Cli::try_parse_from(["experiment"].iter().chain(args))
            .unwrap()
            .a;
        view_request(&a, &config(&a).unwrap())
    }

    #[test]
    fn the_paper_preset_kneads_at_its_finer_step_unless_told_otherwise() {
        let knead_dt = |args: &[&str]| {
            let a = Cli::try_parse_from(["experiment", "--out", "X"].iter().chain(args))
                .unwrap()
                .a;
            let c = config(&a).unwrap();
            (c.dt, c.knead_dt)
        };
        let dt = crate::knead::DEFAULT_DT;
        let paper = crate::experiment::config::PAPER_KNEAD_DT;
        assert_eq!(knead_dt(&["--preset", "paper"]), (dt, Some(paper)));
        assert_eq!(knead_dt(&["--preset", "quick"]), (dt, None));
        // The compaction's own step given as --knead-dt is no other step.
        assert_eq!(
            knead_dt(&["--preset", "paper", "--knead-dt", "4e-4"]),
            (dt, None)
        );
        assert_eq!(
            knead_dt(&["--preset", "paper", "--knead-dt", "2e-4"]),
            (dt, Some(2e-4))
        );
        // An explicit --dt is the kneading's step too.
        assert_eq!(
            knead_dt(&["--preset", "paper", "--dt", "2e-4"]),
            (2e-4, None)
        );
        assert_eq!(
            knead_dt(&["--preset", "paper", "--dt", "2e-4", "--knead-dt", "5e-5"]),
            (2e-4, Some(5e-5))
        );
    }

    #[test]
    fn the_paper_preset_writes_the_movie_the_others_opt_in() {
        let out = ["--out", "X"];
        let movie = |extra: &[&str]| request(&[&out[..], extra].concat()).movie;
        assert!(movie(&["--preset", "paper"]));
        assert!(!movie(&["--preset", "quick"]));
        assert!(!movie(&["--preset", "tiny"]));
        assert!(movie(&["--preset", "tiny", "--movie"]));
        assert_eq!(
            request(&[&out[..], &["--preset", "paper", "--vtk-every", "7"]].concat()).vtk_every,
            Some(7)
        );
    }
}
