//! `summary.md` (setup, verdicts, strut steps, numbers, list of files) and `timing.md` of a
//! finished experiment, and [`analyze`], which writes everything in a fixed order: curves,
//! figures, then the summary (so an interrupted analysis leaves no summary) and the timing.
//!
//! - **Strut-step section**: per group the strut steps, the samples containing one, the largest
//!   wall force and disc–disc overlap; if there is any strut step, every verdict is computed
//!   again on the groups without those samples ([`super::Group::without_struts`]) and shown next
//!   to the verdict over all samples.
//! - **Numbers**: per group the mean, max and min of the σ_x pattern, the mean z and fabric
//!   pattern, the largest relative difference over runs between the Love–Weber and the wall
//!   stress trace summed over the run's kneading samples,
//!   `|Σ(lw_xx + lw_yy) − Σ(σ_x + σ_y)| / |Σ(σ_x + σ_y)|`, the
//!   largest area error and residual, and the non-converged steps.

use super::curves::write_curves;
use super::figures::write_figures;
use super::group::Group;
use super::load::load_with;
use super::verdict::{Verdict, all_verdicts, fmt_budget, fmt_num, fmt_r};
use crate::experiment::error::Result;
use crate::experiment::{Config, Prep};
use crate::output::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// The verdict cell: bold when computed (decided or not resolved), the reason when not.
fn yes_no(v: &Verdict) -> String {
    if v.computed() {
        format!("**{}**", v.outcome())
    } else {
        v.outcome()
    }
}

/// A statistic cell (`-` when there is none).
fn stat(v: &Verdict) -> &str {
    if v.statistic.is_empty() {
        "-"
    } else {
        &v.statistic
    }
}

/// Write curves, figures and summary.md for the finished experiment in `dir`; returns the
/// verdicts.
pub fn analyze(cfg: &Config, dir: &Path) -> Result<Vec<Verdict>> {
    analyze_with(cfg, dir, false)
}

/// [`analyze`]; with `partial`, over the finished runs only (at least one per ν and
/// preparation), the summary saying how many of how many and which are missing.
pub fn analyze_with(cfg: &Config, dir: &Path, partial: bool) -> Result<Vec<Verdict>> {
    let groups = load_with(cfg, dir, partial)?;
    let curves_dir = dir.join("curves");
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&curves_dir)?;
    std::fs::create_dir_all(&fig_dir)?;
    let mut md = String::new();
    let _ = writeln!(md, "# Kneading experiment: preset `{}`\n", cfg.preset);
    let numerics = super::numerics::find(cfg, dir)?;
    write_config(&mut md, cfg, &groups, numerics.is_some());
    if partial {
        write_partial(&mut md, cfg, &groups);
    }

    write_curves(cfg, &groups, &curves_dir)?;
    write_figures(cfg, dir, &groups, &fig_dir)?;

    write_validity(&mut md, cfg, &groups);
    // ---- verdicts ----
    let _ = writeln!(md, "## Verdicts\n");
    let _ = writeln!(
        md,
        "Computed from the period patterns (mean over periods 2..{} of each run, after the first period), \
         smoothed over {} blocks (5 % of the period); errors are standard errors across the valid runs (of {} per preparation; section Run validity). \
         Definitions: `src/experiment/analysis/` (module docs of `verdict.rs` and `decision.rs`) and `notes/kneading.md`.\n",
        cfg.periods, groups[0].window, cfg.runs
    );
    let _ = writeln!(
        md,
        "How a verdict is decided. Each claim is a statistic with an error and a margin: the distances of curves are RMS distances with the noise of the ensemble means taken out, \
         in units of the pattern's amplitude (max - min), and two patterns are the same when that distance is below {margin:.0} % of the amplitude ((d): they differ when it is above). \
         The error is {k} SE (jackknife over runs) plus the numerical error; in a claim made of m tests, a test whose estimate contradicts the claim is resolved only at the Sidak level of the m tests ({k36:.2} SE for the 36 period tests of (b) at 10 periods), so that one false \"does not hold\" among them is as rare as for one test at {k} SE. A claim is decided when its error is smaller than the effect, the distance of the statistic to the margin: \
         **holds** or **does not hold** (the effect is resolved and contradicts the claim); otherwise it is **not resolved at N, R** and the report gives the runs per preparation that would resolve it, \
         R_needed = ceil(R (k SE / effect)^2): the SE of a mean over independent runs falls as 1/sqrt(R), so at R_needed runs k SE equals the effect (an estimate; it assumes the statistic and the spread of the runs stay as measured).\n",
        margin = 100.0 * crate::experiment::analysis::SAME_MARGIN,
        k = crate::experiment::analysis::K_SE,
        k36 = crate::experiment::analysis::k_against(36),
    );
    let eps = numerics.as_ref().map(|(e, _)| e);
    let verdicts = all_verdicts(cfg, &groups, &mut md, Some(&curves_dir), "", eps);
    match &numerics {
        Some((e, path)) => {
            let _ = writeln!(
                md,
                "Numerical error: measured by `kneader numerics` ({}; {}; details in the `numerics.md` beside `{path}`): the bound, at {} SE, on how far the compared curves move when the same compacted states are kneaded with tighter numerics, summed over the references; it is added to the statistical error of every test. It is an upper bound: with few pairs it is mostly the noise of the paired change (it falls as R^(-1/4) with the pairs until the true change dominates), so a claim whose effect it exceeds is not resolved at these numerics and this many pairs.\n",
                e.pairs_text(),
                e.source,
                crate::experiment::analysis::K_SE,
            );
        }
        None => {
            let _ = writeln!(
                md,
                "Numerical error: not measured for any verdict (the change of the statistics under a tighter tolerance and a finer time step, on paired ensembles, is not part of this run; `kneader numerics` measures it): the decisions below rest on the statistical error alone.\n"
            );
        }
    }
    let _ = writeln!(
        md,
        "\n| claim | statistic | numerical error | verdict |\n|---|---|---|---|"
    );
    for v in &verdicts {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            v.claim,
            stat(v),
            v.numerical_error(),
            yes_no(v)
        );
    }
    let _ = writeln!(md);
    if cfg.preset == crate::experiment::Preset::Quick {
        write_paper_quote(
            &mut md,
            &paper_records_dir(),
            Some(&superseded_paper_records_dir()),
        );
    }
    write_struts(&mut md, cfg, &groups, &verdicts, &curves_dir, eps)?;
    write_numbers(&mut md, cfg, &groups)?;
    let _ = writeln!(md, "## Files\n");
    let _ = writeln!(
        md,
        "- `figures/fig3_nu*.{{svg,png}}`: sigma_x, sigma_y vs t/T incl. compaction (paper Fig. 3), mean over runs with SE band"
    );
    let _ = writeln!(
        md,
        "- `figures/fig5.{{svg,png}}`: one period after the transient, both preparations (solid: type 1, dashed: type 2), SE bands (paper Fig. 5)"
    );
    let _ = writeln!(
        md,
        "- `figures/shift_nu*.{{svg,png}}`: sigma_y(t) and sigma_x(t + T/2) (claim c)"
    );
    let _ = writeln!(
        md,
        "- `figures/fig2{{c,d,e,f}}_*`: run 0 after compaction and after one cycle (paper Fig. 2 c-f)"
    );
    let _ = writeln!(
        md,
        "- `curves/time_*.csv`, `curves/compaction_*.csv`, `curves/period_*.csv`, `curves/transient_nu*.csv`: every curve of the figures"
    );
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    write_timing(cfg, dir, &groups)?;
    Ok(verdicts)
}

/// The run-validity section: per group the valid runs, and the invalid ones with their overlap
/// (module docs of `group.rs`).
fn write_validity(md: &mut String, cfg: &Config, groups: &[Group]) {
    let b = cfg.overlap_budget;
    let _ = writeln!(md, "## Run validity\n");
    let _ = writeln!(
        md,
        "A run is invalid when its largest disc-disc overlap (compaction and kneading) exceeds the overlap budget {} r{}: its discs interpenetrate beyond the rigid-disc model. Verdicts and numbers use the valid runs only; figures and curves show every run.\n",
        fmt_budget(b),
        if cfg.guard_levels == 0 {
            " (the overlap guard is off in this run, the budget is still the limit)"
        } else {
            " (the overlap guard's per-step budget)"
        }
    );
    let _ = writeln!(
        md,
        "| nu | prep | valid runs | invalid runs (largest overlap / r) |\n|---|---|---|---|"
    );
    for g in groups {
        let (v, out) = g.valid(b);
        let list: Vec<String> = out
            .iter()
            .map(|(id, o)| format!("{id} ({})", fmt_r(*o)))
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} of {} | {} |",
            g.nu,
            g.prep,
            v.runs.len(),
            g.runs.len(),
            if list.is_empty() {
                "none".into()
            } else {
                list.join(", ")
            }
        );
    }
    let _ = writeln!(md);
}

/// Where the paper preset's run records are committed: `notes/paper` of the checkout this
/// binary was built from (`notes/paper-preset.md`).
pub fn paper_records_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("notes")
        .join("paper")
}

/// Where the paper preset's ensemble kneaded at the superseded step dt 4e-4 is committed
/// (`notes/decisions/0006-paper-knead-step.md`): quoted until the current one has a report.
pub fn superseded_paper_records_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("notes")
        .join("paper-dt4e-4")
}

/// Finished run records in `dir/runs`.
fn finished_runs(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("runs"))
        .map(|it| {
            it.filter_map(|e| e.ok())
                .filter(|e| e.path().join("run.toml").is_file())
                .count()
        })
        .unwrap_or(0)
}

/// The quick preset's comparison with the paper preset: the verdict table of the committed
/// paper-preset report in `dir`, quoted as it is, or why there is none yet. Until every verdict
/// of `dir`'s report is computed (those of (a)-(c) need 3 valid runs of each preparation), that
/// of the `superseded` ensemble (kneaded at the former step) is quoted after it, saying so.
pub fn write_paper_quote(md: &mut String, dir: &Path, superseded: Option<&Path>) {
    let _ = writeln!(md, "## The paper preset, for comparison\n");
    let current = std::fs::read_to_string(dir.join("summary.md")).ok();
    let complete = current.as_deref().is_some_and(every_verdict_computed);
    let Some(old) = superseded.filter(|old| !complete && old.join("summary.md").is_file()) else {
        quote_report(md, dir);
        return;
    };
    let _ = writeln!(
        md,
        "The paper preset kneads at dt {:e} since `notes/decisions/0006-paper-knead-step.md`; its ensemble at that step has {} ({} of its 80 runs are in `{}`). Quoted after it is the ensemble kneaded at the former step {:e}, whose numerical error at N = 1000 is larger than every effect.\n",
        crate::experiment::config::PAPER_KNEAD_DT,
        if current.is_some() {
            "a report whose verdicts are not all computed yet (those of (a)-(c) need 3 valid runs of each preparation)"
        } else {
            "no report yet"
        },
        finished_runs(dir),
        dir.display(),
        crate::knead::DEFAULT_DT
    );
    if current.is_some() {
        quote_report(md, dir);
    }
    let _ = writeln!(
        md,
        "### Kneaded at the former step {:e}\n",
        crate::knead::DEFAULT_DT
    );
    quote_report(md, old);
}

/// Whether a report's verdict table has rows and every one of them was computed.
fn every_verdict_computed(summary: &str) -> bool {
    // The table's header and separator lines come first.
    let mut rows = verdict_table(summary).skip(2).peekable();
    rows.peek().is_some() && rows.all(|l| !l.contains("not computable"))
}

/// The lines of a report's verdict table, header first (none if it has no table).
fn verdict_table(summary: &str) -> impl Iterator<Item = &str> {
    summary
        .lines()
        .skip_while(|l| !l.starts_with("| claim | statistic |"))
        .take_while(|l| l.starts_with('|'))
}

/// The partial-report lines and the verdict table of the report in `dir`, or why there is none.
fn quote_report(md: &mut String, dir: &Path) {
    let runs = finished_runs(dir);
    let Ok(summary) = std::fs::read_to_string(dir.join("summary.md")) else {
        let _ = writeln!(
            md,
            "No report of the paper preset (N = 1000, 20 runs per preparation and nu, 10 periods) is committed yet: {runs} of its 80 runs are in `{}` (a report needs one run of each preparation and nu; `notes/paper-preset.md`).\n",
            dir.display()
        );
        return;
    };
    let _ = writeln!(
        md,
        "From the committed paper-preset report `{}` ({runs} of 80 runs; rebuilt with `kneader aggregate {} --partial`):\n",
        dir.join("summary.md").display(),
        dir.display()
    );
    for line in summary
        .lines()
        .filter(|l| l.starts_with("- **Partial report"))
    {
        let _ = writeln!(md, "{line}");
    }
    let mut table = verdict_table(&summary).peekable();
    if table.peek().is_none() {
        let _ = writeln!(md, "(its summary has no verdict table)");
    }
    let _ = writeln!(md);
    for line in table {
        let _ = writeln!(md, "{line}");
    }
    let _ = writeln!(md);
}

/// The partial report's line: finished runs per group, the run list's missing indices.
fn write_partial(md: &mut String, cfg: &Config, groups: &[Group]) {
    let done: usize = groups.iter().map(|g| g.runs.len()).sum();
    let total = cfg.run_list().len();
    let _ = writeln!(
        md,
        "- **Partial report: {done} of {total} runs finished** (`kneader aggregate --partial`); every number below is over the finished runs only:"
    );
    for g in groups {
        let ks: Vec<String> = g.runs.iter().map(|r| r.record.id.clone()).collect();
        let _ = writeln!(
            md,
            "  - nu = {}, {}: {} of {} ({})",
            g.nu,
            g.prep,
            g.runs.len(),
            cfg.runs,
            ks.join(", ")
        );
    }
    let _ = writeln!(md);
}

/// The setup line's word on numerical error: measured (then in the Verdicts section), or which
/// committed study bears on this configuration.
fn numerics_note(cfg: &Config, measured: bool) -> &'static str {
    if measured {
        "their numerical error, measured on this configuration's runs against tighter numerics, is in the Verdicts section"
    } else if cfg.preset == crate::experiment::Preset::Paper
        && cfg.n == 1000
        && cfg.knead_dt == Some(crate::experiment::config::PAPER_KNEAD_DT)
        && cfg.knead_solver.is_empty()
        && cfg.knead_tol.is_none()
    {
        // The paper preset's own first pairs, rather than those of a smaller box: at
        // N = 1000 the error of the former step grew with the box side.
        "numerical error: not yet measured on this ensemble (`kneader numerics` needs 3 pairs per preparation at dt / 4 and at tol / 100); notes/numerics.md: on the first pairs at N = 1000 and this step, dt / 4 moved the period-averaged pressure S of the first two periods by -8 ... +1.4 % (2 pairs, nu = 0.63) and tol / 100 (apgd at 1e-6) that of the first period by -7.2 % (1 pair, nu = 0.63)"
    } else {
        "numerical error: not measured on this configuration; notes/kneading.md section 0: at nu = 0.63, N = 200, with a converged solver at tol 1e-5 a ten-fold finer dt moves the period averages by -1.5 % +- 6.5 % and +2.5 % +- 5.7 %; with NSGS at its default tol a ten-fold tighter tol moves them by 12-15 %"
    }
}

fn write_config(md: &mut String, cfg: &Config, groups: &[Group], measured: bool) {
    let _ = writeln!(md, "## Setup\n");
    let _ = writeln!(
        md,
        "- {} discs (radius r = 1) per sample; volume fractions {:?}; {} runs per preparation; {} periods after t = 0",
        cfg.n, cfg.nus, cfg.runs, cfg.periods
    );
    let _ = writeln!(
        md,
        "- material: mu = 0.3, mu_R = 0.2 r, d = 1e-4 r; cohesive frictionless walls; rate number I_c = eps_dot sqrt(m r/F_c) = {:e} \
         (F_c = {:.4e} rho r^4 eps_dot^2). The paper's F_c = 1e22 (I_c = 1.8e-11) is not resolvable in double precision; \
         sigma r/F_c is reported at this I_c, at this dt and tol ({})",
        cfg.ic,
        crate::knead::physics::cohesion_of_ic(cfg.ic),
        numerics_note(cfg, measured)
    );
    let every = cfg.knead_every().unwrap_or(cfg.every);
    for g in groups.iter().filter(|g| g.prep == Prep::Ballistic) {
        let _ = writeln!(
            md,
            "- nu = {}: amplitude {} ({}), period T = {:.4}, {} steps per period (dt = {:.3e}), {} blocks of {} steps per period",
            g.nu,
            cfg.amplitude(g.nu).unwrap_or(f64::NAN),
            cfg.strain,
            g.period,
            g.m * every,
            g.block / every as f64,
            g.m,
            every
        );
        if let Some(n) =
            crate::knead::run::dt_rounding(cfg.knead_dt_requested(), g.block / every as f64)
        {
            let _ = writeln!(md, "  - {n}");
        }
    }
    let _ = writeln!(
        md,
        "- solver {} tol {:e} (max-norm exact-law residual), seed {}",
        cfg.solver, cfg.tol, cfg.seed
    );
    if cfg.kneads_differently() {
        let _ = writeln!(
            md,
            "- kneaded with other numerics than the compaction (`--knead-dt`, `--knead-solver`, `--knead-tol`: the paper preset's finer step, notes/decisions/0006-paper-knead-step.md, or a numerical-error reference, `kneader numerics`): dt {:e}, solver {} (every {} steps a sample)",
            cfg.knead_dt_requested(),
            cfg.knead_solver_spec()
                .map_or_else(|e| e.to_string(), |s| s.label()),
            every
        );
    }
    if cfg.wall_yield > 0.0 {
        let dent = groups
            .iter()
            .flat_map(|g| &g.runs)
            .flat_map(|r| &r.rows)
            .map(|x| x.wall_dent_max)
            .fold(0.0, f64::max);
        let _ = writeln!(
            md,
            "- yielding walls: a wall contact carries at most {} F_c, beyond which the wall gives way plastically; largest dent {dent:.3e} r (notes/decisions/0004-yielding-walls.md)",
            cfg.wall_yield
        );
    }
    if !cfg.guard_fallback.is_empty() {
        let kept: u64 = groups
            .iter()
            .flat_map(|g| &g.runs)
            .map(|r| r.record.guard_fallback_steps)
            .sum();
        let steps: u64 = groups
            .iter()
            .flat_map(|g| &g.runs)
            .map(|r| r.record.compaction_steps + r.record.knead_steps)
            .sum();
        let _ = writeln!(
            md,
            "- overlap guard fallback {}: its solution kept on {kept} of {steps} steps (steps still over the overlap budget at tol/10^{})",
            cfg.guard_fallback, cfg.guard_levels
        );
    }
    let _ = writeln!(md);
}

/// The strut-step section: counts per preparation, and the verdicts without the samples that
/// contain strut steps (module docs of `group.rs`).
fn write_struts(
    md: &mut String,
    cfg: &Config,
    groups: &[Group],
    all: &[Verdict],
    curves_dir: &Path,
    eps: Option<&super::numerics::NumericalErrors>,
) -> Result<()> {
    let _ = writeln!(
        md,
        "## Strut steps
"
    );
    let _ = writeln!(
        md,
        "A strut step is a step where the largest wall-contact force, averaged over the last {} time units ({} steps), is above {} F_c, i.e. a membrane indentation (wall stiffness {:e} F_c/r) above a tenth of the cohesive range that persists: its stress is set by the wall compliance, not by the rigid discs; an impact's one-step force spike does not count (notes/decisions/0003-strut-steps.md). Rule: the samples (blocks of {} steps) containing one are removed from the statistics below.
",
        crate::knead::strut::STRUT_WINDOW,
        crate::knead::strut::window_steps(cfg.knead_dt_requested()),
        if cfg.wall_stiffness > 0.0 {
            format!(
                "{:.3}",
                crate::knead::physics::STRUT_INDENT
                    * cfg.wall_stiffness
                    * crate::knead::physics::KneadPhysics::default().range
            )
        } else {
            "(rigid walls: not detected)".into()
        },
        cfg.wall_stiffness,
        cfg.knead_every().unwrap_or(cfg.every)
    );
    let _ = writeln!(
        md,
        "| nu | prep | strut steps | of kneading steps | samples removed | of samples | max wall force / F_c | max disc-disc overlap / r |
|---|---|---|---|---|---|---|---|"
    );
    let mut any = false;
    for g in groups {
        let (s, b) = g.strut_counts();
        any |= s > 0;
        let rows = g.runs.iter().flat_map(|r| &r.rows);
        let (mut steps, mut samples, mut wf, mut ov) = (0u64, 0u64, 0.0f64, 0.0f64);
        for x in rows {
            steps += x.steps;
            samples += 1;
            wf = wf.max(x.wall_force_max);
            ov = ov.max(x.disc_overlap);
        }
        let _ = writeln!(
            md,
            "| {} | {} | {s} | {steps} | {b} | {samples} | {wf:.3e} | {ov:.2e} |",
            g.nu, g.prep
        );
    }
    let _ = writeln!(md);
    if !any {
        let _ = writeln!(
            md,
            "No strut step: the statistics without them are those above.
"
        );
        return Ok(());
    }
    let filtered: Vec<Group> = groups.iter().map(Group::without_struts).collect();
    let mut scratch = String::new();
    let without = all_verdicts(
        cfg,
        &filtered,
        &mut scratch,
        Some(curves_dir),
        "_without_struts",
        eps,
    );
    let _ = writeln!(
        md,
        "| claim | with strut steps | verdict | without strut steps | verdict |
|---|---|---|---|---|"
    );
    for (a, b) in all.iter().zip(&without) {
        debug_assert_eq!(a.claim, b.claim);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            a.claim,
            stat(a),
            yes_no(a),
            stat(b),
            yes_no(b)
        );
    }
    let _ = writeln!(md);
    Ok(())
}

fn write_numbers(md: &mut String, cfg: &Config, groups: &[Group]) -> Result<()> {
    let _ = writeln!(md, "## Numbers\n");
    let _ = writeln!(
        md,
        "The pattern columns (sigma_x, z, fabric) are over the valid runs; the checks (LW-wall difference, area error, non-converged steps, residual) over every run.\n"
    );
    let _ = writeln!(
        md,
        "| nu | prep | valid runs | mean sigma_x r/F_c | max | min | mean z | mean fabric a | max LW-wall rel. diff | max area err | non-converged steps | max residual |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for g in groups {
        let (v, _) = g.valid(cfg.overlap_budget);
        let why = if v.runs.is_empty() {
            "no valid run"
        } else {
            "a phase without samples"
        };
        let pattern = |q: &str| {
            if v.runs.is_empty() {
                Vec::new()
            } else {
                Group::ensemble(&v.patterns(q)).0
            }
        };
        let (p, z, fa) = (pattern("sigma_x"), pattern("z"), pattern("fabric"));
        // NaN (reported as not computable) for an empty or incomplete pattern.
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let max = |v: &[f64]| {
            if v.iter().any(|x| x.is_nan()) {
                f64::NAN
            } else {
                v.iter().copied().fold(f64::NAN, f64::max)
            }
        };
        let min = |v: &[f64]| -max(&v.iter().map(|x| -x).collect::<Vec<_>>());
        let mut lw_diff: f64 = 0.0;
        let mut area: f64 = 0.0;
        let mut res: f64 = 0.0;
        let mut nonconv = 0u64;
        let mut steps = 0u64;
        for r in &g.runs {
            // Period-averaged Love–Weber vs wall stress (trace parts), relative to the mean pressure.
            let (mut w, mut l) = (0.0, 0.0);
            for x in &r.rows {
                w += x.sigma_x + x.sigma_y;
                l += x.lw_xx + x.lw_yy;
                area = area.max(x.area_rel_err);
                res = res.max(x.residual);
                nonconv += x.nonconverged;
                steps += x.steps;
            }
            lw_diff = lw_diff.max(((l - w) / w).abs());
        }
        let lw = if lw_diff.is_finite() {
            format!("{lw_diff:.2e}")
        } else {
            "not computable (zero wall stress)".into()
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} of {} | {} | {} | {} | {} | {} | {lw} | {:.1e} | {} of {} | {:.2e} |",
            g.nu,
            g.prep,
            v.runs.len(),
            g.runs.len(),
            fmt_num(mean(&p), 4, why),
            fmt_num(max(&p), 4, why),
            fmt_num(min(&p), 4, why),
            fmt_num(mean(&z), 3, why),
            fmt_num(mean(&fa), 3, why),
            area,
            nonconv,
            steps,
            res
        );
    }
    let _ = writeln!(md);
    Ok(())
}

fn write_timing(cfg: &Config, dir: &Path, groups: &[Group]) -> Result<()> {
    let mut md = String::from(
        "# Timing (wall-clock; not part of the deterministic results)\n\n| run | prepare+compact s | knead s | steps | iterations/step |\n|---|---|---|---|---|\n",
    );
    let (mut tp, mut tk) = (0.0, 0.0);
    for g in groups {
        for r in &g.runs {
            let rec = &r.record;
            let steps = rec.compaction_steps + rec.knead_steps;
            let _ = writeln!(
                md,
                "| {} | {:.1} | {:.1} | {} | {:.1} |",
                rec.id,
                rec.prepare_s,
                rec.knead_s,
                steps,
                rec.iterations as f64 / steps.max(1) as f64
            );
            tp += rec.prepare_s;
            tk += rec.knead_s;
        }
    }
    let _ = writeln!(
        md,
        "\nWall time summed over the runs: {:.1} s preparation+compaction, {:.1} s kneading ({} of {} runs; runs computed side by side share the cores, so this is not CPU time).",
        tp,
        tk,
        groups.iter().map(|g| g.runs.len()).sum::<usize>(),
        cfg.run_list().len()
    );
    write_atomic(&dir.join("timing.md"), md.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{numerics_note, write_paper_quote};
    use crate::experiment::{Config, Preset};

    #[test]
    fn the_setup_line_quotes_the_paper_pairs_only_for_the_paper_numerics() {
        let paper = Config::preset(Preset::Paper);
        assert!(numerics_note(&paper, false).contains("first pairs at N = 1000"));
        assert!(numerics_note(&paper, true).contains("in the Verdicts section"));
        // A tighter tolerance or another solver is not what those pairs measured.
        let tighter = Config {
            knead_tol: Some(1e-6),
            ..paper.clone()
        };
        let other = Config {
            knead_solver: "apgd".into(),
            ..paper.clone()
        };
        let former = Config {
            knead_dt: None,
            ..paper.clone()
        };
        for cfg in [&tighter, &other, &former, &Config::preset(Preset::Quick)] {
            assert!(
                numerics_note(cfg, false)
                    .starts_with("numerical error: not measured on this configuration"),
                "{cfg:?}"
            );
        }
    }

    #[test]
    fn the_paper_quote_copies_the_committed_verdicts_or_says_why_there_are_none() {
        let d = std::env::temp_dir().join(format!("kneader-paper-quote-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("runs/ballistic-nu0.42-r000")).unwrap();
        std::fs::write(d.join("runs/ballistic-nu0.42-r000/run.toml"), "id = 1").unwrap();
        std::fs::create_dir_all(d.join("runs/.dla-nu0.42-r000.partial")).unwrap();
        let mut md = String::new();
        write_paper_quote(&mut md, &d, None);
        assert!(
            md.contains("No report of the paper preset") && md.contains("1 of its 80 runs"),
            "{md}"
        );
        std::fs::write(
            d.join("summary.md"),
            "# x\n\n- **Partial report: 4 of 80 runs finished** (...)\n\n| claim | statistic | numerical error | verdict |\n|---|---|---|---|\n| (a) nu = 0.42 | d = 1 | not measured | **holds** |\n\n## Next\n| other | table |\n",
        )
        .unwrap();
        // A current ensemble without a report quotes the superseded one, saying so.
        let empty = d.join("current");
        std::fs::create_dir_all(&empty).unwrap();
        let mut md = String::new();
        write_paper_quote(&mut md, &empty, Some(&d));
        assert!(
            md.contains("no report yet (0 of its 80 runs")
                && md.contains("the former step 4e-4")
                && md.contains("| (a) nu = 0.42 | d = 1 | not measured | **holds** |"),
            "{md}"
        );
        let mut md = String::new();
        write_paper_quote(&mut md, &d, Some(&empty));
        assert!(!md.contains("former step"), "{md}");
        assert!(
            md.contains("- **Partial report: 4 of 80 runs finished**"),
            "{md}"
        );
        assert!(
            md.contains("| (a) nu = 0.42 | d = 1 | not measured | **holds** |"),
            "{md}"
        );
        assert!(!md.contains("| other | table |"), "{md}");
        assert!(md.contains("(1 of 80 runs;"), "{md}");
        // A current report with a verdict "not computable" (fewer than 3 runs per
        // preparation) is quoted, and the superseded one after it.
        std::fs::write(
            empty.join("summary.md"),
            "# y\n\n| claim | statistic | numerical error | verdict |\n|---|---|---|---|\n| (a) nu = 0.42 | - | not measured | not computable: fewer than 3 valid runs |\n",
        )
        .unwrap();
        let mut md = String::new();
        write_paper_quote(&mut md, &empty, Some(&d));
        assert!(
            md.contains("has a report whose verdicts are not all computed yet")
                && md.contains("| (a) nu = 0.42 | - | not measured | not computable")
                && md.contains("### Kneaded at the former step 4e-4")
                && md.contains("| (a) nu = 0.42 | d = 1 | not measured | **holds** |"),
            "{md}"
        );
        let _ = std::fs::remove_dir_all(&d);
    }
}
