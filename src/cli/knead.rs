//! `kneader knead`: knead one prepared state (`state.csv` + `box.csv`) at constant volume and
//! write the time series, the states after one cycle and at the end, and a stress figure.
//!
//! Output directory (written atomically: it appears complete or not at all):
//! `series.csv` (columns [`crate::knead::COLUMNS`]), `summary.md`, `state.csv` + `box.csv` +
//! `contacts.csv` (final state with the forces of its last step, can be kneaded further),
//! `cycle1/{state.csv,box.csv,contacts.csv,snapshot.svg,snapshot.png}` (t = T, the picture with
//! the force network) and `stress.svg` / `stress.png` (σ_x, σ_y vs t/T); with `--vtk-every K`
//! `vtk/` (VTK frames and `packing.pvd`), with `--movie` `movie.png` ([`crate::views`]).

use crate::experiment::batch::progress_bar;
use crate::knead::frame::Frame;
use crate::knead::physics::{CohesionMapping, IC_PLATEAU_MAX, cohesion_of_ic, map_cohesion};
use crate::knead::{
    DEFAULT_DT, DEFAULT_EVERY, DEFAULT_IC, DEFAULT_TOL, KneadPhysics, KneadSettings, KneadSignal,
    State, StrainMeasure, knead_observed, observe, paper_amplitude_near, steps_per_period,
};
use crate::output::AtomicDir;
use crate::plot::stress::{Curve, PALETTE, Panel, write_figure};
use crate::views::{RunViews, save_state};
use anyhow::{Context, Result, bail};
use ccp_solvers::SolverSpec;
use std::fmt::Write as _;
use std::path::PathBuf;

/// NSGS focus sweeps of the kneading commands: `focus` if given, else the variant's, and
/// [`crate::knead::DEFAULT_FOCUS`] for a variant that names none (plain `nsgs`). Other solvers
/// are returned unchanged.
pub fn nsgs_focus(mut spec: SolverSpec, focus: Option<usize>) -> SolverSpec {
    if let SolverSpec::Nsgs(s) = &mut spec {
        s.focus = match focus {
            Some(f) => f,
            None if s.focus == 0 => crate::knead::DEFAULT_FOCUS,
            None => s.focus,
        };
    }
    spec
}

/// Refuse an NSGS-only option (`flag`, `given` on the command line) for another solver.
pub fn nsgs_only(solver: &SolverSpec, flag: &str, given: bool) -> Result<()> {
    if given && !matches!(solver, SolverSpec::Nsgs(_)) {
        bail!(
            "{flag} applies to nsgs only (its variants nsgs-...), not to --solver {}",
            solver.label()
        );
    }
    Ok(())
}

/// Simulation options shared by `knead` and `experiment`.
#[derive(clap::Args, Debug, Clone)]
pub struct SimOpts {
    /// Solver: a registry name or a variant of one (help text: [`super::solver_help::solver`]).
    #[arg(
        long,
        default_value = "nsgs",
        help = super::solver_help::solver(
            "nsgs-sym, nsgs-w1.3, clarabel-dual, newton-hybrid, ...; see `kneader compare --help`"
        )
    )]
    pub solver: SolverSpec,
    /// Solver tolerance (dimensionless; NSGS: max-norm exact-law residual).
    #[arg(long, default_value_t = DEFAULT_TOL)]
    pub tol: f64,
    /// Iteration cap (NSGS sweeps; count); default: the solver's.
    #[arg(long)]
    pub max_iter: Option<usize>,
    /// NSGS relaxation omega in (0, 2) (dimensionless; 1 = plain Gauss-Seidel); default: the
    /// variant's (1 for plain nsgs).
    #[arg(long)]
    pub relaxation: Option<f64>,
    /// NSGS focus sweeps per full sweep over the contacts still above the tolerance and two
    /// rings of neighbours (count; 0 = plain sweeps; see notes/nsgs.md); default: the
    /// variant's, 3 for plain nsgs.
    #[arg(long)]
    pub focus: Option<usize>,
    /// Time step (units 1/|eps_dot|, i.e. strain per step); rounded down so that a period is a
    /// whole multiple of 4 x every steps.
    #[arg(long, default_value_t = DEFAULT_DT, allow_negative_numbers = true)]
    pub dt: f64,
    /// Steps per sample row (count); observables are averaged over these steps.
    #[arg(long, default_value_t = DEFAULT_EVERY)]
    pub every: usize,
    /// Rate number I_c = eps_dot sqrt(m r / F_c) (dimensionless); sets F_c = pi / I_c^2.
    #[arg(long, conflicts_with = "cohesion", allow_negative_numbers = true)]
    pub ic: Option<f64>,
    /// Cohesion F_c (units rho r^4 eps_dot^2, e.g. the paper's 1e22); mapped to a rate number,
    /// clamped to the default I_c when unresolvable (printed).
    #[arg(long, allow_negative_numbers = true)]
    pub cohesion: Option<f64>,
    /// Overlap budget per step (units of r): if a solve leaves a predicted overlap above it, the
    /// solve is continued with a ten times smaller tolerance (see --guard-levels).
    #[arg(long, default_value_t = crate::knead::guard::DEFAULT_OVERLAP_BUDGET)]
    pub overlap_budget: f64,
    /// Ten-fold tolerance tightenings the overlap guard may use per step (count; 0 = no guard).
    #[arg(long, default_value_t = crate::knead::guard::DEFAULT_LEVELS)]
    pub guard_levels: usize,
    /// Fallback solver of the overlap guard, VARIANT:TOL (e.g. newton:1e-10; keep it tight): a
    /// step still over the overlap budget at the tightest level, or not converged, is solved
    /// once more with it (default: none; src/knead/guard.rs).
    #[arg(long, value_name = "VARIANT:TOL")]
    pub guard_fallback: Option<String>,
    /// What the amplitude means: natural (ln L/L0) or engineering (L/L0 - 1 of the longer side).
    #[arg(long, default_value = "natural")]
    pub strain: StrainMeasure,
    /// Discretisation of the cohesion barrier: energy (the cohesive work is F_c times the
    /// distance moved in range at every dt), time-in-range, start-of-step (the first version);
    /// see notes/decisions/0002-cohesion-barrier.md.
    #[arg(long, default_value = "energy")]
    pub cohesion_rule: crate::engine::cohesion::CohesionRule,
    /// Membrane stiffness of the walls (units F_c/r; 0 = rigid walls); see
    /// notes/decisions/0003-strut-steps.md.
    #[arg(long, default_value_t = crate::knead::physics::DEFAULT_WALL_STIFFNESS)]
    pub wall_stiffness: f64,
    /// Yield force of the walls (units F_c; 0 = walls do not yield): a wall contact carries at
    /// most this force and the wall gives way plastically beyond it, which bounds the struts of
    /// monodisperse rows. See notes/decisions/0004-yielding-walls.md.
    #[arg(long, default_value_t = 0.0)]
    pub wall_yield: f64,
}

impl SimOpts {
    /// Physics and the cohesion mapping (if `--cohesion` was given); prints warnings.
    pub fn physics(&self) -> Result<(KneadPhysics, Option<CohesionMapping>)> {
        let (ic, mapping) = match (self.ic, self.cohesion) {
            (Some(ic), _) => (ic, None),
            (None, Some(fc)) => {
                let m = map_cohesion(fc).map_err(|e| anyhow::anyhow!("--cohesion: {e}"))?;
                (m.ic, Some(m))
            }
            (None, None) => (DEFAULT_IC, None),
        };
        let p = KneadPhysics {
            ic,
            cohesion_rule: self.cohesion_rule,
            wall_stiffness: self.wall_stiffness,
            wall_yield: self.wall_yield,
            ..Default::default()
        };
        p.validate().map_err(|e| anyhow::anyhow!("--ic: {e}"))?;
        Ok((p, mapping))
    }

    /// The overlap guard (`None` with `--guard-levels 0`).
    pub fn guard(&self) -> Result<Option<crate::knead::GuardSettings>> {
        let fallback = match &self.guard_fallback {
            Some(f) => Some(crate::knead::guard::parse_fallback(f)?),
            None => None,
        };
        if self.guard_levels == 0 && fallback.is_some() {
            bail!("--guard-fallback needs the guard: --guard-levels must be at least 1");
        }
        Ok(
            (self.guard_levels > 0).then_some(crate::knead::GuardSettings {
                budget: self.overlap_budget,
                levels: self.guard_levels,
                fallback,
            }),
        )
    }

    /// The solver spec: `--solver` at `--tol`, with `--max-iter`, and for NSGS
    /// `--relaxation` and `--focus` (see [`nsgs_focus`]).
    pub fn solver_spec(&self) -> Result<SolverSpec> {
        nsgs_only(&self.solver, "--relaxation", self.relaxation.is_some())?;
        nsgs_only(&self.solver, "--focus", self.focus.is_some())?;
        let mut c = self.solver.clone().with_tol(self.tol);
        if let Some(m) = self.max_iter {
            c = c.with_max_iter(m);
        }
        c = nsgs_focus(c, self.focus);
        if let (SolverSpec::Nsgs(s), Some(w)) = (&mut c, self.relaxation) {
            s.relaxation = w;
        }
        c.validate()
            .map_err(|e| anyhow::anyhow!("--tol/--max-iter: {e}"))?;
        Ok(c)
    }

    /// The solver as asked for and, where the command's defaults change it (plain `nsgs` runs
    /// with focus sweeps), what ran: `nsgs (run as nsgs-f3)`.
    pub fn describe_solver(&self, used: &SolverSpec) -> String {
        let asked = self.solver.label();
        let ran = used.label();
        if asked == ran {
            ran
        } else {
            format!("{asked} (run as {ran})")
        }
    }

    /// Describe the rate and warn above the plateau.
    pub fn report_physics(&self, p: &KneadPhysics, m: &Option<CohesionMapping>) -> String {
        let mut s = match m {
            Some(m) => m.describe(),
            None => format!(
                "I_c = {:e} (F_c = {:.4e} rho r^4 eps_dot^2)",
                p.ic,
                cohesion_of_ic(p.ic)
            ),
        };
        if p.ic > IC_PLATEAU_MAX {
            let _ = write!(
                s,
                "; WARNING: I_c above {IC_PLATEAU_MAX:e} is outside the quasi-static plateau, stresses are rate dependent"
            );
        }
        s
    }
}

/// Arguments of `kneader knead`.
#[derive(clap::Args, Debug)]
#[command(after_help = super::exit::HELP)]
pub struct Args {
    /// Directory with the prepared state (state.csv, box.csv), e.g. from `kneader prepare`.
    #[arg(long)]
    pub init: PathBuf,
    /// Output directory (replaced atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Periods after t = 0 (count); the run ends at t = periods x T.
    #[arg(long, default_value_t = 10)]
    pub periods: usize,
    /// Strain amplitude A (in the --strain measure); default: the paper's for the state's
    /// volume fraction (0.36 near nu = 0.42, 0.16 near nu = 0.63).
    #[arg(long, allow_negative_numbers = true)]
    pub amplitude: Option<f64>,
    /// Simulation options.
    #[command(flatten)]
    pub sim: SimOpts,
    /// Deepest disc overlap / wall protrusion accepted in the initial state (units of r); states
    /// written after contact-dynamics steps carry overlaps of the order of the solver tolerance.
    #[arg(long, default_value_t = crate::knead::DEFAULT_START_OVERLAP)]
    pub max_overlap: f64,
    /// VTK and movie outputs.
    #[command(flatten)]
    pub views: crate::cli::view_opts::ViewOpts,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Amplitude for a state: given, or the paper's for its ν.
pub fn amplitude_for(given: Option<f64>, nu: f64) -> Result<f64> {
    match given {
        Some(a) => Ok(a),
        None => match paper_amplitude_near(nu) {
            Some(a) => Ok(a),
            None => bail!(
                "no paper amplitude for volume fraction {nu:.4} (paper: 0.42 -> 0.36, 0.63 -> 0.16); give --amplitude"
            ),
        },
    }
}

/// Run `kneader knead`.
pub fn run(a: Args) -> Result<()> {
    super::apart::check(
        "--out",
        &a.out,
        &[super::apart::Input::new("--init", &a.init)],
    )?;
    let state = State::read(&a.init).with_context(|| format!("--init {}", a.init.display()))?;
    let nu = state.volume_fraction();
    let amp = amplitude_for(a.amplitude, nu)?;
    let signal = KneadSignal::new(amp, a.sim.strain).context("--amplitude")?;
    if a.periods == 0 {
        bail!("--periods must be at least 1");
    }
    let (physics, mapping) = a.sim.physics()?;
    let solver = a.sim.solver_spec()?;
    let spp = steps_per_period(signal.period(), a.sim.dt, a.sim.every)
        .map_err(|e| anyhow::anyhow!("--dt/--every: {e}"))?;
    let dt_note = crate::knead::run::dt_rounding(a.sim.dt, signal.period() / spp as f64);
    if let Some(n) = &dt_note {
        eprintln!("kneader knead: {n}");
    }
    let settings = KneadSettings {
        signal,
        periods: a.periods,
        steps_per_period: spp,
        every: a.sim.every,
        solver,
        physics,
        snapshot_periods: vec![1],
        guard: a.sim.guard()?,
    };
    settings.validate()?;
    let rate = a.sim.report_physics(&physics, &mapping);
    eprintln!("kneader knead: {rate}");
    let mut world = state
        .to_world_tolerant(
            settings.dt(),
            physics.disc_material(),
            physics.wall_material(),
            a.max_overlap,
        )
        .with_context(|| format!("--init {}", a.init.display()))?;
    let total = {
        let (lx, ly) = (state.bbox.width(), state.bbox.height());
        let (n0, _) = crate::knead::run::start_step(lx, ly, &signal, settings.dt())?;
        (a.periods as i64 * spp as i64 - n0) as u64
    };
    let pb = progress_bar(total, a.quiet);
    pb.set_message("steps");
    // The output directory first: the per-step outputs stream into it, and a bad request or an
    // unwritable folder fails before any step.
    let dir = AtomicDir::create(&a.out)?;
    let mut views = RunViews::new(dir.path(), a.views.request(), a.periods, spp)?;
    let out = knead_observed(
        &mut world,
        &settings,
        |s| pb.set_position(s),
        |w, n| views.after_step(w, n),
    )?;
    pb.finish_and_clear();
    views.finish(
        &world,
        (a.periods * spp) as i64,
        &out.rows,
        signal.period(),
        &format!("nu = {nu:.3}, A = {amp}"),
    )?;
    crate::output::write_atomic(
        &dir.file("series.csv"),
        observe::series_csv(&out.rows).as_bytes(),
    )?;
    State::of_world(&world).expect("box").write(dir.path())?;
    Frame::of_world(&world).write_contacts(dir.path())?;
    for (k, f) in &out.snapshot_frames {
        save_state(
            &dir.file(&format!("cycle{k}")),
            f,
            &format!("after {k} cycle(s), t = {k} T"),
        )?;
    }
    let curve = |label: &str, y: Vec<f64>, c: usize| Curve {
        label: label.into(),
        x: out.rows.iter().map(|r| r.t_over_t).collect(),
        y,
        band: None,
        color: PALETTE[c],
        dashed: false,
    };
    let panel = Panel {
        title: format!("kneading, nu = {nu:.3}, A = {amp}"),
        x_label: "t / T".into(),
        y_label: "sigma r / F_c".into(),
        curves: vec![
            curve("sigma_x", out.rows.iter().map(|r| r.sigma_x).collect(), 0),
            curve("sigma_y", out.rows.iter().map(|r| r.sigma_y).collect(), 1),
        ],
        vlines: vec![0.0],
    };
    write_figure(&dir.file("stress"), &[panel], (900, 420))?;
    let mut md = String::new();
    let _ = writeln!(md, "# kneader knead\n");
    let _ = writeln!(
        md,
        "- init: `{}` ({} discs, nu = {nu:.5})",
        a.init.display(),
        state.discs.len()
    );
    let _ = writeln!(
        md,
        "- amplitude A = {amp} ({}), natural amplitude {:.6}, period T = {:.6}",
        a.sim.strain,
        signal.amplitude,
        signal.period()
    );
    let _ = writeln!(
        md,
        "- start t0 = {:.6} (eps_0 = {:.6}), end t = {} T, L_0 = {:.6}",
        out.t_start, out.eps0, a.periods, out.l0
    );
    let _ = writeln!(md, "- rate: {rate}");
    if let Some(n) = &dt_note {
        let _ = writeln!(md, "- {n}");
    }
    let _ = writeln!(
        md,
        "- solver {} tol {:e}, dt = {:.6e} ({} steps/period), every {} steps",
        a.sim.describe_solver(&settings.solver),
        settings.solver.tol(),
        settings.dt(),
        spp,
        settings.every
    );
    let _ = writeln!(
        md,
        "- {} steps in {:.2} s ({:.2} s in the solver), {:.1} iterations/step, {} steps not converged, {} steps tightened by the overlap guard",
        out.counts.steps,
        out.wall_s,
        out.counts.solve_s,
        out.counts.iterations as f64 / out.counts.steps.max(1) as f64,
        out.counts.nonconverged,
        out.counts.tightened
    );
    if let Some(f) = &a.sim.guard_fallback {
        let _ = writeln!(
            md,
            "- overlap guard fallback {f}: its solution kept on {} steps",
            out.counts.fallback
        );
    }
    let overlap = out.rows.iter().map(|r| r.disc_overlap).fold(0.0, f64::max);
    let budget = a.sim.overlap_budget;
    let _ = writeln!(
        md,
        "- largest disc overlap {overlap:.3e} r (overlap budget {budget:e} r){}",
        if overlap > budget {
            ": ABOVE the budget, the run cannot be trusted"
        } else {
            ""
        }
    );
    if 2 * out.counts.nonconverged > out.counts.steps {
        let _ = writeln!(
            md,
            "- most steps did not converge ({} of {}): the run cannot be trusted",
            out.counts.nonconverged, out.counts.steps
        );
    }
    let area_err = out.rows.iter().map(|r| r.area_rel_err).fold(0.0, f64::max);
    let _ = writeln!(
        md,
        "- constant volume: max |L_x L_y - L_0^2| / L_0^2 = {area_err:.3e}"
    );
    crate::output::write_atomic(&dir.file("summary.md"), md.as_bytes())?;
    let fin = dir.commit()?;
    eprintln!(
        "kneader knead: {} steps in {:.1} s, {:.1} it/step, {} not converged, {} tightened by the guard -> {}",
        out.counts.steps,
        out.wall_s,
        out.counts.iterations as f64 / out.counts.steps.max(1) as f64,
        out.counts.nonconverged,
        out.counts.tightened,
        fin.display()
    );
    super::exit::run_verdict(
        "knead",
        out.counts.steps,
        out.counts.nonconverged,
        overlap,
        budget,
    )?;
    Ok(())
}
