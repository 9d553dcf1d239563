//! `kneader run --scene FILE.toml --out DIR`: run a scene file and write its time series.
//!
//! Outputs (written to a temporary sibling directory, moved to `DIR` only when the run is
//! complete, so a failed run leaves no half-written output):
//! - `series.csv`: one row per step — `step,t,kinetic_energy,contacts,iterations,residual,
//!   status,residual_relaxed,residual_max,max_penetration,max_penetration_velocity,
//!   solver_residual,sigma_x,sigma_y,solve_time_s,step_time_s` (`residual` is the exact-law
//!   residual of `ccp_solvers::residuals`, `residual_max` its max-norm variant;
//!   `max_penetration` the largest overlap at the start of the step; `sigma_x, sigma_y` the box
//!   wall stresses, compressive positive, empty without a `[box]`; times in seconds);
//! - `final.csv`: one row per disc — `id,x,y,theta,vx,vy,omega,r`; `contacts.csv`: the contacts
//!   of the last step with their forces and states ([`crate::knead::frame`]);
//! - `summary.md`: what was run and the worst residual / non-converged steps;
//! - `scene.toml`: a copy of the input;
//! - with `--vtk-every K`: `vtk/` with the VTK frames of every K-th step and the last one, and
//!   `vtk/packing.pvd` ([`crate::vtk`]).
//!
//! A step whose solve does not converge is recorded with its status and the run goes on
//! (counted in the summary); a solver error or a non-finite state aborts the run (exit 1).

use crate::engine::observables::box_stress;
use crate::experiment::batch::progress_bar;
use crate::output::AtomicDir;
use crate::scene::Scene;
use crate::vtk::VtkSeries;
use anyhow::{Context, Result};
use std::path::PathBuf;

/// Arguments of `kneader run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene file (TOML; keys documented in scenes/README.md).
    #[arg(long)]
    pub scene: PathBuf,
    /// Output directory (created; replaced if it exists, once the run has finished).
    #[arg(long)]
    pub out: PathBuf,
    /// Write VTK files for ParaView every K steps (count >= 1) into DIR/vtk/, collected in
    /// DIR/vtk/packing.pvd (see notes/paraview.md).
    #[arg(long, value_name = "K")]
    pub vtk_every: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Shortest text that reads back to the same f64: plain for moderate magnitudes, scientific
/// otherwise (never a fixed number of digits).
fn num(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-4..1e15).contains(&a) || !a.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Run the scene.
pub fn run(args: Args) -> Result<()> {
    super::apart::check(
        "--out",
        &args.out,
        &[super::apart::Input::new("--scene", &args.scene)],
    )?;
    let name = args.scene.display().to_string();
    let text =
        std::fs::read_to_string(&args.scene).with_context(|| format!("{name}: cannot read"))?;
    let scene = Scene::from_toml(&text).with_context(|| name.clone())?;
    let mut solver = scene
        .solver
        .build()
        .with_context(|| format!("{name}: solver"))?;
    let mut world = scene.world;

    let dir = AtomicDir::create(&args.out)?;
    let mut vtk = match args.vtk_every {
        Some(k) => Some(VtkSeries::create(&dir.file("vtk"), k)?),
        None => None,
    };
    std::fs::write(dir.file("scene.toml"), &text).context("cannot copy the scene")?;
    let mut series =
        csv::Writer::from_path(dir.file("series.csv")).context("cannot create series.csv")?;
    series.write_record([
        "step",
        "t",
        "kinetic_energy",
        "contacts",
        "iterations",
        "residual",
        "status",
        "residual_relaxed",
        "residual_max",
        "max_penetration",
        "max_penetration_velocity",
        "solver_residual",
        "sigma_x",
        "sigma_y",
        "solve_time_s",
        "step_time_s",
    ])?;

    let bar = progress_bar(scene.steps, args.quiet);
    let (mut worst, mut not_converged, mut max_iters) = (0.0f64, 0u64, 0usize);
    for _ in 0..scene.steps {
        let rep = world.step(solver.as_mut()).with_context(|| name.clone())?;
        if let Some(v) = &mut vtk {
            v.after_step(&world, rep.step as i64)?;
        }
        let (sx, sy) = match box_stress(&world) {
            Some(b) => (num(b.sigma_x), num(b.sigma_y)),
            None => (String::new(), String::new()),
        };
        series.write_record([
            rep.step.to_string(),
            num(rep.t),
            num(rep.kinetic_energy),
            rep.contacts.to_string(),
            rep.info.iterations.to_string(),
            num(rep.residuals.exact),
            rep.info.status.as_str().to_string(),
            num(rep.residuals.relaxed),
            num(rep.residuals.exact_max),
            num(rep.max_penetration),
            num(rep.residuals.max_penetration_velocity),
            num(rep.info.solver_residual),
            sx,
            sy,
            num(rep.info.time_s),
            num(rep.time_s),
        ])?;
        worst = worst.max(rep.residuals.exact);
        max_iters = max_iters.max(rep.info.iterations);
        if !rep.info.status.is_converged() {
            not_converged += 1;
        }
        bar.inc(1);
        if rep.step % 100 == 0 {
            bar.set_message(format!(
                "steps, {} contacts, {} iterations",
                rep.contacts, rep.info.iterations
            ));
        }
    }
    bar.finish_and_clear();
    if let Some(v) = vtk {
        v.finish(&world, world.steps_done as i64)?;
    }
    series.flush()?;
    drop(series);

    let mut fin =
        csv::Writer::from_path(dir.file("final.csv")).context("cannot create final.csv")?;
    fin.write_record(["id", "x", "y", "theta", "vx", "vy", "omega", "r"])?;
    let d = &world.discs;
    for i in 0..d.len() {
        fin.write_record([
            i.to_string(),
            num(d.x[i]),
            num(d.y[i]),
            num(d.theta[i]),
            num(d.vx[i]),
            num(d.vy[i]),
            num(d.omega[i]),
            num(d.r[i]),
        ])?;
    }
    fin.flush()?;
    drop(fin);
    crate::knead::frame::Frame::of_world(&world).write_contacts(dir.path())?;

    let summary = format!(
        "# kneader run\n\n- scene: `{name}`\n- discs: {}, walls: {}\n- steps: {} of dt = {} (t = {})\n- solver: {} (tol {})\n- steps not converged: {not_converged}\n- worst exact residual: {worst:e}\n- most iterations in a step: {max_iters}\n- final kinetic energy: {:e}\n",
        world.discs.len(),
        world.walls.len(),
        scene.steps,
        world.dt,
        world.time,
        scene.solver.spec().label(),
        scene.solver.tol,
        world.kinetic_energy(),
    );
    std::fs::write(dir.file("summary.md"), summary).context("cannot write summary.md")?;
    let out = dir.commit()?;
    if !args.quiet {
        eprintln!(
            "kneader: wrote {} ({} steps, {not_converged} not converged, worst residual {worst:e})",
            out.display(),
            scene.steps
        );
    }
    // A scene has no overlap budget (its contact law is what is being looked at): only the
    // convergence of its steps decides.
    super::exit::run_verdict("run", scene.steps, not_converged, 0.0, f64::INFINITY)?;
    Ok(())
}
