//! `kneader record`: run a scene file or knead a prepared state and write every K-th step's
//! problem (native format, warm-start sidecar, `index.csv`; see [`crate::compare::record`]).
//!
//! ```text
//! kneader record --scene FILE.toml --every K --out DIR
//! kneader record --init PREPARED_DIR --steps N [--skip S] --every K --out DIR
//! ```
//!
//! With `--scene`, the scene's own solver and step count are used (`--steps` overrides the
//! count). With `--init`, the state (`state.csv`, `box.csv`) is kneaded at constant volume as
//! by `kneader knead` (same grid, start step, material and rate number; see
//! [`crate::compare::segment`]); `--skip` steps are kneaded first without recording. The output
//! directory appears complete or not at all.

use crate::compare::record::Recorder;
use crate::compare::segment::{Segment, run_segment};
use crate::knead::{DEFAULT_DT, DEFAULT_TOL, State};
use crate::output::AtomicDir;
use crate::scene::Scene;
use anyhow::{Context, Result, bail};
use ccp_solvers::SolverSpec;
use std::path::PathBuf;

/// Arguments of `kneader record`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene file (TOML) to run (or --init).
    #[arg(long, conflicts_with = "init")]
    pub scene: Option<PathBuf>,
    /// Prepared state directory (state.csv, box.csv) to knead (or --scene).
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Record every K-th step (count, >= 1).
    #[arg(long)]
    pub every: u64,
    /// Steps to run (count); default for --scene: the scene's; required with --init.
    #[arg(long)]
    pub steps: Option<u64>,
    /// --init: steps kneaded before recording starts (count).
    #[arg(long, default_value_t = 0)]
    pub skip: u64,
    /// --init: strain amplitude (natural); default: the paper's for the state's volume fraction.
    #[arg(long, allow_negative_numbers = true)]
    pub amplitude: Option<f64>,
    /// --init: time step (units 1/|eps_dot|), rounded down to the kneading grid.
    #[arg(long, default_value_t = DEFAULT_DT, allow_negative_numbers = true)]
    pub dt: f64,
    /// --init: rate number I_c (dimensionless); default: kneader knead's.
    #[arg(long, allow_negative_numbers = true)]
    pub ic: Option<f64>,
    /// --init: solver driving the run (a registry name or a variant).
    #[arg(long, default_value = "nsgs", help = format!(
        "--init: solver driving the run ({}, or a variant)",
        super::solver_help::names()
    ))]
    pub solver: SolverSpec,
    /// --init: solver tolerance (dimensionless).
    #[arg(long, default_value_t = DEFAULT_TOL, allow_negative_numbers = true)]
    pub tol: f64,
    /// --init: NSGS focus sweeps per full sweep (count; 0 = plain sweeps); default: the
    /// variant's, 3 for plain nsgs.
    #[arg(long)]
    pub focus: Option<usize>,
    /// --init: yield force of the walls (units F_c; 0 = walls do not yield), as in
    /// `kneader knead --wall-yield`; the recorded problems then carry the wall contacts' caps.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub wall_yield: f64,
    /// Output directory (replaced atomically).
    #[arg(long)]
    pub out: PathBuf,
}

/// Run `kneader record`.
pub fn run(a: Args, m: &clap::ArgMatches) -> Result<()> {
    if a.scene.is_some() {
        super::refuse_given(
            m,
            &[
                "skip",
                "amplitude",
                "dt",
                "ic",
                "solver",
                "tol",
                "focus",
                "wall_yield",
            ],
            "--init only (with --scene, the scene file sets the solver, step and physics)",
        )?;
    }
    if a.scene.is_none() && a.init.is_none() {
        bail!(
            "record needs --scene FILE.toml (a scene to run) or --init DIR (a prepared state to knead, with --steps N)"
        );
    }
    if a.every == 0 {
        bail!("--every must be at least 1 step");
    }
    let inputs: Vec<super::apart::Input> = [("--scene", &a.scene), ("--init", &a.init)]
        .into_iter()
        .filter_map(|(f, p)| p.as_deref().map(|p| super::apart::Input::new(f, p)))
        .collect();
    super::apart::check("--out", &a.out, &inputs)?;
    let dir = AtomicDir::create(&a.out)?;
    let rows = if let Some(scene_path) = &a.scene {
        let name = scene_path.display().to_string();
        let scene = Scene::load(scene_path).with_context(|| name.clone())?;
        let mut solver = scene
            .solver
            .build()
            .with_context(|| format!("{name}: solver"))?;
        let steps = a.steps.unwrap_or(scene.steps);
        let mut world = scene.world;
        let mut rec = Recorder::new(dir.path(), a.every, &name)?;
        for _ in 0..steps {
            rec.before_step(&world)?;
            world.step(solver.as_mut()).with_context(|| name.clone())?;
        }
        rec.finish()?
    } else {
        let init = a.init.as_ref().expect("--scene or --init, checked above");
        let steps = a.steps.context("--init needs --steps N")?;
        let state = State::read(init).with_context(|| format!("--init {}", init.display()))?;
        let mut seg = Segment::for_state(&state, a.amplitude, a.dt, a.ic, a.skip, steps)?;
        if let Some(n) = crate::knead::run::dt_rounding(a.dt, seg.h()?) {
            eprintln!("kneader record: {n}");
        }
        seg.physics.wall_yield = a.wall_yield;
        seg.physics
            .validate()
            .map_err(|e| anyhow::anyhow!("--wall-yield: {e}"))?;
        super::knead::nsgs_only(&a.solver, "--focus", a.focus.is_some())?;
        let cfg = super::knead::nsgs_focus(a.solver.clone().with_tol(a.tol), a.focus);
        let mut solver = cfg.build().context("--solver/--tol")?;
        let mut world = seg
            .world(&state)
            .with_context(|| format!("--init {}", init.display()))?;
        let source = format!(
            "knead {} A={} h={:e} I_c={:e} skip={} solver={} tol={:e}{}",
            init.display(),
            seg.amplitude,
            seg.h()?,
            seg.physics.ic,
            a.skip,
            cfg.label(),
            a.tol,
            if a.wall_yield > 0.0 {
                format!(" wall_yield={}", a.wall_yield)
            } else {
                String::new()
            }
        );
        let mut rec = Recorder::new(dir.path(), a.every, &source)?;
        run_segment(&mut world, &seg, solver.as_mut(), |w| {
            rec.before_step(w).map(|_| ())
        })?;
        rec.finish()?
    };
    if rows.is_empty() {
        bail!(
            "no step with contacts was recorded (every {} steps); nothing written",
            a.every
        );
    }
    let fin = dir.commit()?;
    let nc: Vec<usize> = rows.iter().map(|r| r.contacts).collect();
    eprintln!(
        "kneader record: {} problems ({}..{} contacts) -> {}",
        rows.len(),
        nc.iter().min().unwrap_or(&0),
        nc.iter().max().unwrap_or(&0),
        fin.display()
    );
    Ok(())
}
