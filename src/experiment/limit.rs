//! `kneader experiment --preset limit`: the quasi-static plateau study (design.md §1).
//!
//! Each **variant** is a complete small experiment (both preparations, R runs, ν = 0.42) in its
//! own directory `DIR/<axis>-<value>/` with the usual layout, so the study resumes and can be
//! distributed like any experiment. The variants change one parameter at a time around the
//! defaults: the rate number I_c over three decades, the time step over ten-fold steps, the
//! solver tolerance over ten-fold steps.
//!
//! The statistic is the **period average** `S = ⟨(σ_x + σ_y)/2⟩ r/F_c`: per run the mean of the
//! smoothed period pattern (periods 2..P) over all phases, then mean and standard error over the
//! 2R runs of both preparations (which agree after the transient, claim (a)). For every
//! ten-fold change of a parameter away from its default the relative change
//! `Δ = S(variant)/S(default) − 1` is reported with its standard error; the default is in the
//! plateau along that axis if |Δ| < 2 %. When the standard error of Δ itself exceeds 2 % the
//! study cannot resolve the question at this R and N, and says so.

use super::{Config, analysis, compute_run, open_dir, run_done};
use crate::output::write_atomic;
use crate::plot::stress::{Curve, PALETTE, Panel, write_figure};
use anyhow::{Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Largest relative change of the period average accepted as "in the plateau".
pub const PLATEAU_TOL: f64 = 0.02;

/// One variant of the study.
#[derive(Clone, Debug)]
pub struct Variant {
    /// Axis: `ic`, `dt` or `tol`.
    pub axis: &'static str,
    /// Value of the parameter on that axis.
    pub value: f64,
    /// The configuration.
    pub cfg: Config,
}

impl Variant {
    /// Directory name.
    pub fn dir_name(&self) -> String {
        format!("{}-{:e}", self.axis, self.value)
    }
}

/// The variants around `base`: I_c ∈ {1e-1, 1e-2, 1e-3, 1e-4}, dt ∈ {10, 1, 1/10} × default,
/// tol ∈ {10, 1, 1/10} × default. The default configuration appears once per axis (one
/// directory, computed once).
pub fn variants(base: &Config) -> Vec<Variant> {
    let mut v = Vec::new();
    let mut push =
        |axis: &'static str, value: f64, cfg: Config| v.push(Variant { axis, value, cfg });
    // Three decades, the slow end one decade below the default: I_c = 1e-5 costs ~15× the
    // default per step and left 68 % of the samples with non-converged steps at N = 60
    // (`notes/kneading.md` §2), without telling more about the plateau.
    for ic in [1e-1, 1e-2, 1e-3, 1e-4] {
        push("ic", ic, Config { ic, ..base.clone() });
    }
    for dt in [base.dt * 10.0, base.dt, base.dt / 10.0] {
        push("dt", dt, Config { dt, ..base.clone() });
    }
    for tol in [base.tol * 10.0, base.tol, base.tol / 10.0] {
        push(
            "tol",
            tol,
            Config {
                tol,
                ..base.clone()
            },
        );
    }
    v
}

/// Directory of a variant: the default configuration shares one directory.
fn variant_dir(root: &Path, base: &Config, v: &Variant) -> PathBuf {
    if v.cfg == *base {
        root.join("default")
    } else {
        root.join(v.dir_name())
    }
}

/// Period average S and its SE over the runs of both preparations.
pub fn period_average(cfg: &Config, dir: &Path) -> Result<(f64, f64, usize)> {
    let groups = analysis::load(cfg, dir)?;
    let mut per_run = Vec::new();
    for g in &groups {
        let (px, py) = (g.patterns("sigma_x"), g.patterns("sigma_y"));
        for (x, y) in px.iter().zip(&py) {
            let m = x.len() as f64;
            per_run.push(x.iter().zip(y).map(|(a, b)| 0.5 * (a + b)).sum::<f64>() / m);
        }
    }
    let (m, se) = analysis::mean_se(&per_run);
    Ok((m, se, per_run.len()))
}

/// The tail of the stress samples of a variant, pooled over runs and both preparations, after
/// the first period: the fraction of samples (blocks of K steps) with a non-converged step,
/// the median and the largest sample of (σ_x + σ_y)/2 r/F_c. A period average far above the
/// median, carried by a few samples at non-converged steps, is the signature of near-infeasible
/// steps (struts, `notes/kneading.md` §3) rather than of the quasi-static stress.
pub fn tail(cfg: &Config, dir: &Path) -> Result<(f64, f64, f64)> {
    let groups = analysis::load(cfg, dir)?;
    let mut v = Vec::new();
    let mut bad = 0usize;
    for g in &groups {
        for r in &g.runs {
            for row in r.rows.iter().filter(|row| row.t_over_t >= 1.0) {
                v.push(0.5 * (row.sigma_x + row.sigma_y));
                bad += usize::from(row.nonconverged > 0);
            }
        }
    }
    if v.is_empty() {
        return Ok((f64::NAN, f64::NAN, f64::NAN));
    }
    v.sort_by(f64::total_cmp);
    let median = v[v.len() / 2];
    Ok((bad as f64 / v.len() as f64, median, v[v.len() - 1]))
}

/// Run the study (the `limit` preset of `kneader experiment`).
pub fn run_cli(a: &crate::cli::experiment::Args) -> Result<()> {
    let mut base = Config::preset("quick")?;
    base.preset = "limit".into();
    base.n = a.n.unwrap_or(60);
    base.runs = a.repetitions.unwrap_or(3);
    base.periods = a.periods.unwrap_or(3);
    if a.nu.is_some() || a.dt.is_some() || a.tol.is_some() || a.ic.is_some() || a.cohesion.is_some()
    {
        bail!(
            "--preset limit varies nu, dt, tol and I_c itself; give only --n, --repetitions, --periods, --seed, --focus, --threads"
        );
    }
    if let Some(s) = a.seed {
        base.seed = s;
    }
    if let Some(f) = a.focus {
        base.focus = f;
    }
    base.validate()?;
    let root = &a.out;
    std::fs::create_dir_all(root)?;
    let vars = variants(&base);
    let mut jobs = Vec::new();
    let mut seen = Vec::new();
    for v in &vars {
        let d = variant_dir(root, &base, v);
        if seen.contains(&d) {
            continue;
        }
        seen.push(d.clone());
        open_dir(&v.cfg, &d)?;
        for spec in v.cfg.run_list() {
            if !run_done(&d, &spec) {
                jobs.push((v.cfg.clone(), d.clone(), spec));
            }
        }
    }
    eprintln!(
        "kneader experiment --preset limit: {} variants, {} runs to compute in {}",
        seen.len(),
        jobs.len(),
        root.display()
    );
    let total: u64 = jobs.iter().map(|(c, _, s)| c.knead_steps(s)).sum();
    let pb = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total)
    };
    pb.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} steps ({eta} left)")
            .expect("template"),
    );
    let work = || -> Vec<String> {
        jobs.par_iter()
            .filter_map(|(c, d, s)| {
                let progress = |k: u64| pb.inc(k);
                compute_run(c, s, d, &progress)
                    .err()
                    .map(|e| format!("{}/{}: {e:#}", d.display(), s.id()))
            })
            .collect()
    };
    let failed = match a.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t.max(1))
            .build()?
            .install(work),
        None => work(),
    };
    pb.finish_and_clear();
    if !failed.is_empty() {
        bail!(
            "{} run(s) failed (rerun to retry): {}",
            failed.len(),
            failed.join(" | ")
        );
    }
    report(root, &base, &vars)
}

fn report(root: &Path, base: &Config, vars: &[Variant]) -> Result<()> {
    let mut csv = String::from(
        "axis,value,S,S_se,runs,rel_change,rel_change_se,iterations_per_step,nonconverged_steps,steps,nonconverged_sample_fraction,sample_median,sample_max\n",
    );
    let mut md =
        String::from("# Quasi-static plateau study (`kneader experiment --preset limit`)\n\n");
    let _ = writeln!(
        md,
        "Base: N = {}, nu = 0.42, {} runs per preparation, {} periods, I_c = {:e}, dt = {:e}, tol = {:e}, radius spread {}. \
         S = period average of (sigma_x + sigma_y)/2 in units F_c/r over periods 2..{} (mean over both preparations' runs, SE across runs). \
         Delta = S/S_default - 1; plateau if abs(Delta) < {} %. \
         The last three columns pool the samples (blocks of K steps) of all runs after the first period: \
         the share with a non-converged step, the median and the largest (sigma_x + sigma_y)/2 r/F_c; \
         S far above the median, carried by a few samples at non-converged steps, means near-infeasible steps (struts), not quasi-static stress.\n",
        base.n,
        base.runs,
        base.periods,
        base.ic,
        base.dt,
        base.tol,
        base.radius_spread,
        base.periods,
        100.0 * PLATEAU_TOL
    );
    let d0 = root.join("default");
    let (s0, e0, _) = period_average(base, &d0)?;
    let mut panels = Vec::new();
    for axis in ["ic", "dt", "tol"] {
        let _ = writeln!(
            md,
            "## {axis}\n\n| {axis} | S | SE | Delta | SE(Delta) | it/step | non-converged steps | samples with one | median sample | largest sample | verdict |\n|---|---|---|---|---|---|---|---|---|---|---|"
        );
        let (mut xs, mut ys, mut bs) = (Vec::new(), Vec::new(), Vec::new());
        for v in vars.iter().filter(|v| v.axis == axis) {
            let d = variant_dir(root, base, v);
            let (s, e, n) = period_average(&v.cfg, &d)?;
            let (it, nc, steps) = counters(&v.cfg, &d)?;
            let (bad, med, max) = tail(&v.cfg, &d)?;
            let rel = s / s0 - 1.0;
            let rel_se = (s / s0) * ((e / s).powi(2) + (e0 / s0).powi(2)).sqrt();
            let is_default = v.cfg == *base;
            let ratio = (v.value
                / match axis {
                    "ic" => base.ic,
                    "dt" => base.dt,
                    _ => base.tol,
                })
            .log10()
            .abs();
            let verdict = if is_default {
                "default".to_string()
            } else if (ratio - 1.0).abs() > 1e-9 {
                format!("({:.0}-decade change)", ratio)
            } else if rel_se >= PLATEAU_TOL {
                format!(
                    "not resolved (SE of Delta {:.1} % >= {:.0} %)",
                    100.0 * rel_se,
                    100.0 * PLATEAU_TOL
                )
            } else if rel.abs() < PLATEAU_TOL {
                "**in plateau**".into()
            } else {
                "**outside plateau**".into()
            };
            let _ = writeln!(
                md,
                "| {:e} | {s:.5} | {e:.5} | {:+.1} % | {:.1} % | {it:.0} | {nc} of {steps} | {:.1} % | {med:.5} | {max:.3} | {verdict} |",
                v.value,
                100.0 * rel,
                100.0 * rel_se,
                100.0 * bad
            );
            let _ = writeln!(
                csv,
                "{axis},{},{s},{e},{n},{rel},{rel_se},{it},{nc},{steps},{bad},{med},{max}",
                v.value
            );
            xs.push(v.value.log10());
            let e = if e.is_finite() { e } else { 0.0 };
            if axis == "ic" {
                // S spans decades along I_c: plot log10 S, band = SE / (S ln 10).
                ys.push(s.log10());
                bs.push(e / (s * std::f64::consts::LN_10));
            } else {
                ys.push(s);
                bs.push(e);
            }
        }
        let _ = writeln!(md);
        panels.push(Panel {
            title: format!("period average vs {axis}"),
            x_label: format!("log10 {axis}"),
            y_label: if axis == "ic" {
                "log10 S, S = <(sigma_x + sigma_y)/2> r / F_c".into()
            } else {
                "S = <(sigma_x + sigma_y)/2> r / F_c".into()
            },
            curves: vec![Curve {
                label: String::new(),
                x: xs,
                y: ys,
                band: Some(bs),
                color: PALETTE[0],
                dashed: false,
            }],
            vlines: vec![
                match axis {
                    "ic" => base.ic,
                    "dt" => base.dt,
                    _ => base.tol,
                }
                .log10(),
            ],
        });
    }
    write_figure(&root.join("limit"), &panels, (480, 400))?;
    write_atomic(&root.join("limit.csv"), csv.as_bytes())?;
    write_atomic(&root.join("limit.md"), md.as_bytes())?;
    eprint!("{md}");
    Ok(())
}

/// Mean iterations per step, non-converged steps, steps of a variant (from the run records).
fn counters(cfg: &Config, dir: &Path) -> Result<(f64, u64, u64)> {
    let groups = analysis::load(cfg, dir)?;
    let (mut it, mut nc, mut steps) = (0u64, 0u64, 0u64);
    for g in &groups {
        for r in &g.runs {
            it += r.record.iterations;
            nc += r.record.nonconverged;
            steps += r.record.compaction_steps + r.record.knead_steps;
        }
    }
    Ok((it as f64 / steps.max(1) as f64, nc, steps))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variants_change_one_parameter_tenfold_and_share_the_default() {
        let base = Config::preset("quick").unwrap();
        let vars = variants(&base);
        let values = |axis| -> Vec<f64> {
            vars.iter()
                .filter(|v| v.axis == axis)
                .map(|v| v.value)
                .collect()
        };
        assert_eq!(values("ic"), vec![1e-1, 1e-2, 1e-3, 1e-4]);
        assert_eq!(values("dt"), vec![base.dt * 10.0, base.dt, base.dt / 10.0]);
        assert_eq!(
            values("tol"),
            vec![base.tol * 10.0, base.tol, base.tol / 10.0]
        );
        for v in &vars {
            // Exactly one field differs from the base (or none, for the default).
            let mut c = v.cfg.clone();
            match v.axis {
                "ic" => c.ic = base.ic,
                "dt" => c.dt = base.dt,
                _ => c.tol = base.tol,
            }
            assert_eq!(c, base, "{}", v.dir_name());
        }
        // The default configuration is one directory, computed once: 8 directories in all.
        let root = Path::new("/x");
        let mut dirs: Vec<PathBuf> = vars.iter().map(|v| variant_dir(root, &base, v)).collect();
        dirs.sort();
        dirs.dedup();
        assert_eq!(dirs.len(), 8);
        assert!(dirs.contains(&root.join("default")));
    }
}
