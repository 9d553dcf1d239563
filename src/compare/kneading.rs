//! Speed against error on the kneading benchmark itself (issue 6 item 3).
//!
//! One fixed kneading segment ([`Segment`]: prepared state, amplitude, grid step, skip and
//! length fixed) is run from the same initial state with every solver variant at every
//! tolerance, and once more with a reference setting (the tightest exact-law solve, e.g.
//! `clarabel` at 1e-9; if that pair is in the grid its run is reused). For each run:
//!
//! - `wall_s`: wall time of the segment's steps ([`run_segment`]);
//! - `not_converged`: steps whose solver status is not `converged` (reported, never hidden);
//! - `cohesion_not_converged`: steps whose cohesion fixed point (`src/engine/cohesion.rs`)
//!   stopped at its update cap, each solve converged or not;
//! - stress error, per component c ∈ {x, y}:
//!   e_c = sqrt(Σ_n (σ_c(t_n) − σ_c^ref(t_n))²) / sqrt(Σ_n σ_c^ref(t_n)²)
//!   (RMS of the difference normalised by the RMS of the reference, same time grid), and
//!   `stress_err_max` = max_n,c |σ_c − σ_c^ref| in reduced units σ r / F_c;
//! - `nu_drift` = max_n |ν(t_n) − ν_0| / ν_0 with ν = Σ π r² / (L_x L_y) (the kneading is at
//!   constant area, so this is the area error of the wall kinematics);
//! - `max_penetration`: the largest overlap max(0, −g) at the start of any step.
//!
//! A run whose solver fails (rejects a problem, non-finite state) yields a row with status
//! `error` and NaN measures; the reference run's own non-convergence count is reported, so a
//! reference that did not converge is visible in the table and the reading.

use super::error::{CompareError, Result, chain};
use super::segment::{Segment, SegmentStep, run_segment};
use super::variants::parse_variant;
use crate::engine::world::World;
use crate::knead::State;
use std::fmt::Write as _;

/// Columns of `kneading.csv`.
pub const COLUMNS: &str = "solver,tol,wall_s,steps,not_converged,cohesion_not_converged,stress_err_x,stress_err_y,stress_err_max,nu_drift,max_penetration";

/// One segment run, measured.
#[derive(Clone, Debug)]
pub struct Run {
    /// Variant name as given.
    pub solver: String,
    /// Requested tolerance.
    pub tol: f64,
    /// Wall time of the segment's steps (s).
    pub wall_s: f64,
    /// Per-step observables (empty on error).
    pub steps: Vec<SegmentStep>,
    /// ν at the start of every step and after the last.
    pub nu: Vec<f64>,
    /// Failure message, if the run could not be completed.
    pub error: Option<String>,
}

impl Run {
    /// Steps whose solver status is not converged.
    pub fn not_converged(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| !s.report.info.status.is_converged())
            .count()
    }

    /// Steps whose cohesion fixed point did not converge (stopped at its update cap).
    pub fn cohesion_not_converged(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| !s.report.cohesion.converged)
            .count()
    }

    /// max |ν − ν_0| / ν_0 over the run (ν_0 the state's ν).
    pub fn nu_drift(&self, nu0: f64) -> f64 {
        if self.error.is_some() {
            return f64::NAN;
        }
        self.nu
            .iter()
            .map(|n| (n - nu0).abs() / nu0)
            .fold(0.0, f64::max)
    }

    /// Largest overlap at the start of any step.
    pub fn max_penetration(&self) -> f64 {
        if self.error.is_some() {
            return f64::NAN;
        }
        self.steps
            .iter()
            .map(|s| s.max_penetration)
            .fold(0.0, f64::max)
    }
}

/// Stress error of `run` against `reference`: (e_x, e_y, max abs) as in the module docs; NaN
/// if either run failed or the lengths differ.
pub fn stress_error(run: &Run, reference: &Run) -> (f64, f64, f64) {
    if run.error.is_some() || reference.error.is_some() || run.steps.len() != reference.steps.len()
    {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let rel = |f: fn(&SegmentStep) -> f64| {
        let (mut d2, mut r2) = (0.0, 0.0);
        for (a, b) in run.steps.iter().zip(&reference.steps) {
            d2 += (f(a) - f(b)).powi(2);
            r2 += f(b).powi(2);
        }
        if r2 > 0.0 {
            (d2 / r2).sqrt()
        } else if d2 == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    };
    let mx = run
        .steps
        .iter()
        .zip(&reference.steps)
        .map(|(a, b)| {
            (a.sigma_x - b.sigma_x)
                .abs()
                .max((a.sigma_y - b.sigma_y).abs())
        })
        .fold(0.0, f64::max);
    (rel(|s| s.sigma_x), rel(|s| s.sigma_y), mx)
}

/// Volume fraction of `world`: disc area (given) over the box area.
fn nu_of(world: &World, disc_area: f64) -> Result<f64> {
    let (x0, x1, y0, y1) = world.box_extent().ok_or(CompareError::WorldNoBox)?;
    Ok(disc_area / ((x1 - x0) * (y1 - y0)))
}

/// Run the segment from `state` with variant `name` at `tol`.
pub fn run_one(state: &State, seg: &Segment, name: &str, tol: f64) -> Result<Run> {
    let cfg = parse_variant(name, tol)?;
    let mut solver = cfg.build()?;
    let mut world = seg.world(state)?;
    let disc_area = state.volume_fraction() * state.bbox.area();
    let mut nu = Vec::with_capacity(seg.steps as usize + 1);
    let res = run_segment(&mut world, seg, solver.as_mut(), |w| {
        nu.push(nu_of(w, disc_area)?);
        Ok(())
    });
    Ok(match res {
        Ok((steps, wall_s)) => {
            nu.push(nu_of(&world, disc_area)?);
            Run {
                solver: name.to_string(),
                tol,
                wall_s,
                steps,
                nu,
                error: None,
            }
        }
        Err(e) => Run {
            solver: name.to_string(),
            tol,
            wall_s: f64::NAN,
            steps: Vec::new(),
            nu: Vec::new(),
            error: Some(chain(&e)),
        },
    })
}

/// Parse `--reference VARIANT:TOL` (e.g. `clarabel:1e-9`).
pub fn parse_reference(s: &str) -> Result<(String, f64)> {
    parse_variant_tol("--reference", s)
}

/// Parse `VARIANT:TOL` given to `option` (errors name the option).
pub fn parse_variant_tol(option: &'static str, s: &str) -> Result<(String, f64)> {
    let Some((v, t)) = s.rsplit_once(':') else {
        return Err(CompareError::ReferenceFormat {
            option,
            given: s.to_string(),
        });
    };
    let tol: f64 = t
        .trim()
        .parse()
        .ok()
        .filter(|x: &f64| x.is_finite() && *x > 0.0)
        .ok_or_else(|| CompareError::ReferenceTol {
            option,
            given: t.to_string(),
        })?;
    parse_variant(v, tol).map_err(|e| CompareError::Reference(option, Box::new(e)))?;
    Ok((v.trim().to_string(), tol))
}

/// The CSV line of `run` against `reference` (no newline).
pub fn csv_line(run: &Run, reference: &Run, nu0: f64) -> String {
    let (ex, ey, em) = stress_error(run, reference);
    format!(
        "{},{:e},{:e},{},{},{},{:e},{:e},{:e},{:e},{:e}",
        run.solver,
        run.tol,
        run.wall_s,
        run.steps.len(),
        if run.error.is_some() {
            "error".to_string()
        } else {
            run.not_converged().to_string()
        },
        if run.error.is_some() {
            "error".to_string()
        } else {
            run.cohesion_not_converged().to_string()
        },
        ex,
        ey,
        em,
        run.nu_drift(nu0),
        run.max_penetration()
    )
}

/// All runs: the grid (variant outer, tolerance inner) and the reference (reused if in the
/// grid; its index in the returned vector is the second value). `progress` is called after
/// every run.
pub fn study(
    state: &State,
    seg: &Segment,
    names: &[String],
    tols: &[f64],
    reference: &(String, f64),
    mut progress: impl FnMut(&Run),
) -> Result<(Vec<Run>, usize)> {
    for n in names {
        parse_variant(n, 1e-6).map_err(|e| CompareError::Solvers(Box::new(e)))?;
    }
    let mut runs = Vec::new();
    for n in names {
        for &t in tols {
            let r = run_one(state, seg, n, t)?;
            progress(&r);
            runs.push(r);
        }
    }
    let idx = match runs
        .iter()
        .position(|r| r.solver == reference.0 && r.tol == reference.1)
    {
        Some(i) => i,
        None => {
            let r = run_one(state, seg, &reference.0, reference.1)?;
            progress(&r);
            runs.push(r);
            runs.len() - 1
        }
    };
    Ok((runs, idx))
}

/// `kneading.csv` text.
pub fn csv(runs: &[Run], reference: usize, nu0: f64) -> String {
    let mut s = format!("{COLUMNS}\n");
    for r in runs {
        let _ = writeln!(s, "{}", csv_line(r, &runs[reference], nu0));
    }
    s
}

/// `kneading.md` table rows (Markdown).
pub fn table(runs: &[Run], reference: usize, nu0: f64) -> String {
    let mut s = String::from(
        "| solver | tol | wall (s) | steps | not converged | cohesion not converged | stress err x | stress err y | max abs (σr/F_c) | ν drift | max penetration |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (k, r) in runs.iter().enumerate() {
        let (ex, ey, em) = stress_error(r, &runs[reference]);
        let (nc, ncc) = if r.error.is_some() {
            ("error".to_string(), "error".to_string())
        } else {
            (
                r.not_converged().to_string(),
                r.cohesion_not_converged().to_string(),
            )
        };
        let _ = writeln!(
            s,
            "| {}{} | {:.0e} | {:.3} | {} | {nc} | {ncc} | {ex:.2e} | {ey:.2e} | {em:.2e} | {:.2e} | {:.2e} |",
            r.solver,
            if k == reference { " (reference)" } else { "" },
            r.tol,
            r.wall_s,
            r.steps.len(),
            r.nu_drift(nu0),
            r.max_penetration()
        );
    }
    s
}

/// What `kneader compare --kneading` was given.
#[derive(Clone, Debug)]
pub struct Options {
    /// Prepared state directory.
    pub init: std::path::PathBuf,
    /// Comma list of variant names (taken as given).
    pub solvers: String,
    /// Tolerances.
    pub tols: Vec<f64>,
    /// Steps of the segment.
    pub steps: u64,
    /// Steps kneaded before the segment.
    pub skip: u64,
    /// `VARIANT:TOL` of the reference run.
    pub reference: String,
    /// Membrane stiffness of the walls (F_c/r; 0 = rigid), if not knead's default.
    pub wall_stiffness: Option<f64>,
    /// Discretisation of the cohesion barrier, if not knead's default.
    pub cohesion_rule: Option<crate::engine::cohesion::CohesionRule>,
    /// No progress lines.
    pub quiet: bool,
}

/// `kneader compare --kneading`: run the study and write `kneading.csv`, `kneading.md` and
/// `kneading_error_vs_time.{svg,png}` into `out` (replaced atomically).
pub fn run_cli(o: &Options, out: &std::path::Path) -> Result<()> {
    use super::plot::{WpCurve, write};
    let state = State::read(&o.init).map_err(|source| CompareError::KneadingState {
        path: o.init.clone(),
        source,
    })?;
    let reference = parse_reference(&o.reference)?;
    let names = super::variants::expand(&o.solvers, false)
        .map_err(|e| CompareError::Solvers(Box::new(e)))?;
    let mut seg = Segment::for_state(
        &state,
        None,
        crate::knead::DEFAULT_DT,
        None,
        o.skip,
        o.steps,
    )?;
    if let Some(rule) = o.cohesion_rule {
        seg.physics.cohesion_rule = rule;
    }
    if let Some(k) = o.wall_stiffness {
        seg.physics.wall_stiffness = k;
        seg.physics
            .validate()
            .map_err(CompareError::WallStiffness)?;
    }
    let nu0 = state.volume_fraction();
    let quiet = o.quiet;
    let (runs, ri) = study(&state, &seg, &names, &o.tols, &reference, |r| {
        if !quiet {
            match &r.error {
                None => eprintln!(
                    "kneader compare --kneading: {} tol {:e}: {:.3} s, {} of {} steps not converged, {} with the cohesion fixed point not converged",
                    r.solver,
                    r.tol,
                    r.wall_s,
                    r.not_converged(),
                    r.steps.len(),
                    r.cohesion_not_converged()
                ),
                Some(e) => eprintln!(
                    "kneader compare --kneading: {} tol {:e}: FAILED: {e}",
                    r.solver, r.tol
                ),
            }
        }
    })?;
    let rf = &runs[ri];
    let mut md = String::from("# kneader compare --kneading\n\n");
    let _ = writeln!(
        md,
        "- state: `{}` ({} discs, ν0 = {nu0:.4}); segment: amplitude {}, h = {:.4e}, skip {}, {} steps; walls: {}; cohesion rule: {}",
        o.init.display(),
        state.discs.len(),
        seg.amplitude,
        seg.h()?,
        seg.skip,
        seg.steps,
        if seg.physics.wall_stiffness > 0.0 {
            format!("membrane stiffness {:e} F_c/r", seg.physics.wall_stiffness)
        } else {
            "rigid".to_string()
        },
        seg.physics.cohesion_rule.as_str()
    );
    let _ = writeln!(
        md,
        "- reference: {} at tol {:e} ({})",
        reference.0,
        reference.1,
        if ri < names.len() * o.tols.len() {
            "a grid run, reused"
        } else {
            "an extra run"
        }
    );
    let _ = writeln!(
        md,
        "- stress error: RMS over steps of σ − σ_ref normalised by the RMS of σ_ref (per component); max abs in σ r / F_c; ν drift = max |ν − ν0| / ν0; penetration = largest overlap at a step start (length)\n"
    );
    md.push_str(&table(&runs, ri, nu0));
    md.push('\n');
    match &rf.error {
        Some(e) => {
            let _ = writeln!(
                md,
                "**The reference run FAILED** ({e}); no stress error can be given (NaN)."
            );
        }
        None if rf.not_converged() > 0 => {
            let _ = writeln!(
                md,
                "**Caution: the reference did not converge on {} of {} steps** (its solver's own status): the errors are differences from a run that is itself inexact on those steps, so errors near the reference's own accuracy are not meaningful.",
                rf.not_converged(),
                rf.steps.len()
            );
        }
        None => {
            let _ = writeln!(
                md,
                "The reference converged on every step (its solver's own status)."
            );
        }
    }
    let failed: Vec<String> = runs
        .iter()
        .filter(|r| r.error.is_some())
        .map(|r| format!("{} {:e}", r.solver, r.tol))
        .collect();
    if !failed.is_empty() {
        let _ = writeln!(md, "\nFailed runs (NaN rows): {}", failed.join(", "));
    }
    // Figure: x = wall time, y = mean of the two component errors; the reference (zero error)
    // and failed runs have no point on log axes.
    let mut curves: Vec<WpCurve> = Vec::new();
    for n in &names {
        let pts: Vec<[f64; 6]> = runs
            .iter()
            .enumerate()
            .filter(|(k, r)| *k != ri && &r.solver == n)
            .filter_map(|(_, r)| {
                let (ex, ey, _) = stress_error(r, rf);
                let e = ex.max(ey);
                (e.is_finite() && e > 0.0 && r.wall_s > 0.0)
                    .then_some([r.wall_s, r.wall_s, r.wall_s, e, e, e])
            })
            .collect();
        if !pts.is_empty() {
            curves.push(WpCurve {
                label: n.clone(),
                points: pts,
            });
        }
    }
    let dir = crate::output::AtomicDir::create(out)?;
    crate::output::write_atomic(&dir.file("kneading.csv"), csv(&runs, ri, nu0).as_bytes())?;
    if curves.is_empty() {
        let _ = writeln!(
            md,
            "\nNo figure: no run has a finite, nonzero stress error."
        );
    } else {
        write(
            &dir.file("kneading_error_vs_time"),
            "stress error vs wall time (kneading segment)",
            "wall time of the segment (s)",
            "stress error max(e_x, e_y)",
            &curves,
        )?;
    }
    crate::output::write_atomic(&dir.file("kneading.md"), md.as_bytes())?;
    let fin = dir.commit()?;
    eprintln!(
        "kneader compare --kneading: {} runs -> {}",
        runs.len(),
        fin.display()
    );
    Ok(())
}
