//! `kneader experiment --preset limit`: the quasi-static plateau study (`notes/kneading.md` §2).
//!
//! Each **variant** is a complete small experiment (both preparations, R runs, one ν: 0.42 by
//! default, `--nu 0.63` for the denser packing) in its
//! own directory `DIR/<axis>-<value>/` with the usual layout, so the study resumes and can be
//! distributed like any experiment. The variants change one physical parameter at a time around
//! the defaults: the rate number I_c over three decades, the time step over ten-fold steps, the
//! solver tolerance over ten-fold steps.
//!
//! **Matched solver accuracy.** The stopping criterion is relative to the largest impulse, which
//! in a cohesive packing is the cohesion shift `F_c h = m r ε̇² h / I_c²`. A tolerance `tol` thus
//! allows velocity errors `≈ tol · F_c h / m`, i.e. in units of the kinematic velocity `ε̇ r`
//!
//! ```text
//!   κ = tol · ε̇ h / I_c²        (0.04 at the defaults I_c = 1e-3, h = 4e-4, tol = 1e-4).
//! ```
//!
//! At a fixed tol, one decade down in I_c makes the solve 100× less accurate kinematically, and
//! ten times dt makes it 10× less accurate: a study at fixed tol confounds the physics with the
//! solver error (at I_c = 1e-4, κ = 4 — the allowed velocity error is four times the driving
//! velocity). So a variant that would raise κ gets the tolerance that keeps κ at the default's,
//! `tol = tol_0 · min(1, (I_c/I_c0)² · h_0/h)`; variants that lower κ keep `tol_0`, since
//! `tol` is also the relative accuracy of the contact forces (`~tol F_c` per contact, against
//! forces ≈ 0.01–0.1 F_c). The tolerance of every variant is in the report.
//!
//! Two statistics of the smoothed period pattern (periods 2..P), per run, then mean and standard
//! error over the 2R runs of both preparations (which agree after the transient, claim (a)):
//!
//! ```text
//!   S = ⟨(σ_x + σ_y)/2⟩ r/F_c            mean pressure,
//!   D = ⟨s(φ) (σ_x − σ_y)/2⟩ r/F_c       deviatoric flow stress, s = +1 while x is compressed
//!                                          (first half period), −1 while it is stretched.
//! ```
//!
//! Kneading at constant volume is a pure-shear test, so D (the stress that resists the imposed
//! shape change) is the quantity a quasi-static flow rule fixes; S is what the packing's
//! dilatancy makes of it. For every ten-fold change of a parameter away from its default the
//! relative changes `Δ = X(variant)/X(default) − 1` are reported with their standard errors
//! (both SEs combined). The default is in the plateau along that axis if `|Δ| + 2 SE < 2 %`,
//! outside it if `|Δ| − 2 SE ≥ 2 %`; in between the study cannot resolve the question at this
//! R and N, and says so.

use super::batch::{self, BatchOptions, Jobs, Outcome};
use super::error::{ExperimentError, Result, chain};
use super::{Config, RunRecord, RunSpec, analysis, compute_run, open_dir, run_done};
use crate::output::write_atomic;
use crate::plot::stress::{Curve, PALETTE, Panel, write_figure};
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

/// Tolerance that keeps the kinematic accuracy `κ = tol ε̇ h / I_c²` of `base` at `(ic, dt)`,
/// never looser than `base.tol` (module docs).
pub fn matched_tol(base: &Config, ic: f64, dt: f64) -> f64 {
    let tol = base.tol * ((ic / base.ic).powi(2) * (base.dt / dt)).min(1.0);
    // Rounded to 12 significant digits, so that 1e-4 · (1e-4/1e-3)² is reported as 1e-6.
    format!("{tol:.11e}").parse().unwrap_or(tol)
}

/// The variants around `base`: I_c ∈ {1e-1, 1e-2, 1e-3, 1e-4}, dt ∈ {10, 1, 1/10} × default,
/// tol ∈ {10, 1, 1/10} × default; the I_c and dt variants at the matched tolerance
/// ([`matched_tol`]). The default configuration appears once per axis (one directory, computed
/// once).
pub fn variants(base: &Config) -> Vec<Variant> {
    let mut v = Vec::new();
    let mut push =
        |axis: &'static str, value: f64, cfg: Config| v.push(Variant { axis, value, cfg });
    // Three decades, the slow end one decade below the default: I_c = 1e-5 would need
    // tol = 1e-8 for the default's kinematic accuracy, beyond what NSGS reaches
    // (`notes/kneading.md` §2).
    for ic in [1e-1, 1e-2, 1e-3, 1e-4] {
        let tol = matched_tol(base, ic, base.dt);
        push(
            "ic",
            ic,
            Config {
                ic,
                tol,
                ..base.clone()
            },
        );
    }
    for dt in [base.dt * 10.0, base.dt, base.dt / 10.0] {
        let tol = matched_tol(base, base.ic, dt);
        push(
            "dt",
            dt,
            Config {
                dt,
                tol,
                ..base.clone()
            },
        );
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

/// The two statistics of a variant (module docs), each as (mean, SE) over the runs of both
/// preparations.
#[derive(Clone, Copy, Debug)]
pub struct Stats {
    /// Mean pressure S = ⟨(σ_x + σ_y)/2⟩ r/F_c.
    pub s: (f64, f64),
    /// Deviatoric flow stress D = ⟨s(φ) (σ_x − σ_y)/2⟩ r/F_c.
    pub d: (f64, f64),
    /// Runs.
    pub runs: usize,
}

/// S and D of the runs in `dir`.
pub fn period_average(cfg: &Config, dir: &Path) -> Result<Stats> {
    let groups = analysis::load(cfg, dir)?;
    let (mut s, mut d) = (Vec::new(), Vec::new());
    for g in &groups {
        let (px, py) = (g.patterns("sigma_x"), g.patterns("sigma_y"));
        let phases = g.phases();
        for (x, y) in px.iter().zip(&py) {
            let m = x.len() as f64;
            s.push(x.iter().zip(y).map(|(a, b)| 0.5 * (a + b)).sum::<f64>() / m);
            // x is compressed on the first half period (ε_x = A − φ), stretched on the second.
            let sign = |ph: f64| if ph < 0.5 { 1.0 } else { -1.0 };
            d.push(
                x.iter()
                    .zip(y)
                    .zip(&phases)
                    .map(|((a, b), &ph)| sign(ph) * 0.5 * (a - b))
                    .sum::<f64>()
                    / m,
            );
        }
    }
    Ok(Stats {
        s: analysis::mean_se(&s),
        d: analysis::mean_se(&d),
        runs: s.len(),
    })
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

/// The global run list of the study: every variant directory once (the default configuration
/// shares one), its runs in order, as (configuration, directory, run).
pub fn study_runs(base: &Config, root: &Path) -> Vec<(Config, PathBuf, RunSpec)> {
    let mut all = Vec::new();
    let mut seen = Vec::new();
    for v in &variants(base) {
        let d = variant_dir(root, base, v);
        if seen.contains(&d) {
            continue;
        }
        seen.push(d.clone());
        for spec in v.cfg.run_list() {
            all.push((v.cfg.clone(), d.clone(), spec));
        }
    }
    all
}

/// Is `dir` the root of a limit study (a `default/` experiment of preset `limit`)?
pub fn is_study(dir: &Path) -> bool {
    !dir.join("experiment.toml").exists()
        && Config::read(&dir.join("default")).is_ok_and(|c| c.preset == super::Preset::Limit)
}

/// Merge limit studies computed separately (`--runs` subsets, e.g. the tasks of a job array)
/// into `out`, variant directory by variant directory ([`super::aggregate`]), then write the
/// report. All must be the same study; every run must be present in one of them.
pub fn aggregate(sources: &[PathBuf], out: &Path) -> Result<()> {
    let Some(first) = sources.first() else {
        return Err(ExperimentError::NoLimitStudy);
    };
    let base = Config::read(&first.join("default"))?;
    let mut dirs: Vec<PathBuf> = study_runs(&base, Path::new(""))
        .into_iter()
        .map(|(_, d, _)| d)
        .collect();
    dirs.dedup();
    for d in &dirs {
        let parts: Vec<PathBuf> = sources.iter().map(|s| s.join(d)).collect();
        super::aggregate(&parts, &out.join(d))?;
    }
    let all = study_runs(&base, out);
    let missing: Vec<String> = all
        .iter()
        .filter(|(_, d, s)| !run_done(d, s))
        .map(|(_, d, s)| format!("{}/{}", d.display(), s.id()))
        .collect();
    if !missing.is_empty() {
        return Err(ExperimentError::StudyMissing {
            missing: missing.len(),
            total: all.len(),
            first: missing[0].clone(),
        });
    }
    report(out, &base, &variants(&base))
}

/// Run the study of `base` (a configuration of preset `limit`) in `root`: compute the runs
/// `runs` (default: all) of the global run list ([`study_runs`]) that are not done, then, if
/// none is missing, write the report. Returns the batch outcome; failed runs are an error
/// after the others finished.
pub fn run(
    base: &Config,
    root: &Path,
    runs: Option<&str>,
    opts: &BatchOptions,
) -> Result<Outcome<RunRecord>> {
    std::fs::create_dir_all(root)?;
    let all = study_runs(base, root);
    let mut seen: Vec<&PathBuf> = Vec::new();
    for (c, d, _) in &all {
        if !seen.contains(&d) {
            open_dir(c, d)?;
            seen.push(d);
        }
    }
    let range = match runs {
        Some(r) => super::parse_runs(r, all.len())?,
        None => 0..all.len(),
    };
    let done = |(_, d, s): &(Config, PathBuf, RunSpec)| run_done(d, s);
    eprintln!(
        "kneader experiment --preset limit: {} variants, {} runs in the list, {} runs to compute (of runs {}..{}) in {}",
        seen.len(),
        all.len(),
        all[range.clone()].iter().filter(|j| !done(j)).count(),
        range.start,
        range.end,
        root.display()
    );
    let jobs = Jobs {
        list: &all,
        range,
        done: &done,
        name: &|(_, d, s)| format!("{}/{}", d.display(), s.id()),
        units: &|(c, _, s)| c.knead_steps(s),
        unit_name: "steps",
    };
    let out = batch::run(&jobs, opts, |(c, d, s), p| {
        // The whole cause chain, as the binary prints it.
        compute_run(c, s, d, &|k| p.advance(k)).map_err(|e| chain(&e))
    })?;
    if !out.failed.is_empty() {
        return Err(ExperimentError::RunsFailed {
            count: out.failed.len(),
            failures: out.failures(),
        });
    }
    if out.missing > 0 {
        eprintln!(
            "kneader experiment --preset limit: {} of {} runs still missing in {}; compute them (--runs) and merge the study folders with `kneader aggregate A B --out C` (it writes the report)",
            out.missing,
            all.len(),
            root.display()
        );
        return Ok(out);
    }
    report(root, base, &variants(base))?;
    Ok(out)
}

/// Relative change `x/x0 − 1` and its standard error (both SEs combined).
fn rel_change((x, e): (f64, f64), (x0, e0): (f64, f64)) -> (f64, f64) {
    (
        x / x0 - 1.0,
        (x / x0).abs() * ((e / x).powi(2) + (e0 / x0).powi(2)).sqrt(),
    )
}

/// The verdict of one variant on one statistic.
#[derive(Clone, Copy, Debug, PartialEq)]
enum PlateauVerdict {
    /// The default configuration itself.
    Default,
    /// A change of this many decades (not a ten-fold change: no verdict).
    Decades(f64),
    /// The change is below [`PLATEAU_TOL`] by more than two standard errors.
    InPlateau,
    /// The change exceeds [`PLATEAU_TOL`] by more than two standard errors (|Δ|/SE given).
    Outside(f64),
    /// Neither, at this N and R (SE of Δ given).
    NotResolved(f64),
}

impl PlateauVerdict {
    fn of(is_default: bool, decades: f64, (rel, rel_se): (f64, f64)) -> Self {
        if is_default {
            Self::Default
        } else if (decades - 1.0).abs() > 1e-9 {
            Self::Decades(decades)
        } else if rel.abs() + 2.0 * rel_se < PLATEAU_TOL {
            Self::InPlateau
        } else if rel.abs() - 2.0 * rel_se >= PLATEAU_TOL {
            Self::Outside(rel.abs() / rel_se)
        } else {
            Self::NotResolved(rel_se)
        }
    }
}

impl std::fmt::Display for PlateauVerdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Default => write!(f, "default"),
            Self::Decades(d) => write!(f, "({d:.0}-decade change)"),
            Self::InPlateau => write!(f, "**in plateau**"),
            Self::Outside(k) => write!(f, "**outside plateau** ({k:.1} SE)"),
            Self::NotResolved(se) => write!(f, "not resolved (SE {:.0} %)", 100.0 * se),
        }
    }
}

fn report(root: &Path, base: &Config, vars: &[Variant]) -> Result<()> {
    let mut csv = String::from(
        "axis,value,tol,S,S_se,runs,rel_change,rel_change_se,D,D_se,D_rel_change,D_rel_change_se,iterations_per_step,nonconverged_steps,steps,nonconverged_sample_fraction,sample_median,sample_max\n",
    );
    let mut md =
        String::from("# Quasi-static plateau study (`kneader experiment --preset limit`)\n\n");
    let _ = writeln!(
        md,
        "Base: N = {}, nu = {}, {} runs per preparation, {} periods, I_c = {:e}, dt = {:e}, tol = {:e}, radius spread {}. \
         Over periods 2..{} of the smoothed pattern (mean over both preparations' runs, SE across runs): \
         S = <(sigma_x + sigma_y)/2> r/F_c (mean pressure), \
         D = <s (sigma_x - sigma_y)/2> r/F_c with s = +1 while x is compressed, -1 while stretched (deviatoric flow stress). \
         Delta = X/X_default - 1 (SE combines both SEs); in plateau if abs(Delta) + 2 SE < {} %, outside if abs(Delta) - 2 SE is above that, else not resolved. \
         The I_c and dt variants run at the tolerance that keeps the default's kinematic accuracy tol dt / I_c^2 (column tol; never looser than the default's). \
         The last three columns pool the samples (blocks of K steps) of all runs after the first period: \
         the share with a non-converged step, the median and the largest (sigma_x + sigma_y)/2 r/F_c; \
         S far above the median, carried by a few samples at non-converged steps, means near-infeasible steps (struts), not quasi-static stress.\n",
        base.n,
        base.nus[0],
        base.runs,
        base.periods,
        base.ic,
        base.dt,
        base.tol,
        base.radius_spread,
        base.periods,
        100.0 * PLATEAU_TOL
    );
    let st0 = period_average(base, &root.join("default"))?;
    let mut panels = Vec::new();
    // The verdicts of the ten-fold changes, per statistic, for the overall line.
    let mut tally: [Vec<(String, PlateauVerdict)>; 2] = [Vec::new(), Vec::new()];
    let mut tables = String::new();
    for axis in ["ic", "dt", "tol"] {
        let _ = writeln!(
            tables,
            "## {axis}\n\n| {axis} | tol | S | Delta S | D | Delta D | it/step | non-converged steps | samples with one | median sample | largest sample | verdict S | verdict D |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        let (mut xs, mut ys) = (Vec::new(), [(); 2].map(|_| (Vec::new(), Vec::new())));
        let default_value = match axis {
            "ic" => base.ic,
            "dt" => base.dt,
            _ => base.tol,
        };
        for v in vars.iter().filter(|v| v.axis == axis) {
            let d = variant_dir(root, base, v);
            let st = period_average(&v.cfg, &d)?;
            let (it, nc, steps) = counters(&v.cfg, &d)?;
            let (bad, med, max) = tail(&v.cfg, &d)?;
            let (rs, rd) = (rel_change(st.s, st0.s), rel_change(st.d, st0.d));
            let is_default = v.cfg == *base;
            let decades = (v.value / default_value).log10().abs();
            if !is_default && (decades - 1.0).abs() <= 1e-9 {
                let name = format!("{axis} {:e}", v.value);
                tally[0].push((name.clone(), PlateauVerdict::of(false, decades, rs)));
                tally[1].push((name, PlateauVerdict::of(false, decades, rd)));
            }
            let _ = writeln!(
                tables,
                "| {:e} | {:e} | {:.5} ± {:.5} | {:+.1} ± {:.1} % | {:.5} ± {:.5} | {:+.1} ± {:.1} % | {it:.0} | {nc} of {steps} | {:.1} % | {med:.5} | {max:.3} | {} | {} |",
                v.value,
                v.cfg.tol,
                st.s.0,
                st.s.1,
                100.0 * rs.0,
                100.0 * rs.1,
                st.d.0,
                st.d.1,
                100.0 * rd.0,
                100.0 * rd.1,
                100.0 * bad,
                PlateauVerdict::of(is_default, decades, rs),
                PlateauVerdict::of(is_default, decades, rd),
            );
            let _ = writeln!(
                csv,
                "{axis},{},{},{},{},{},{},{},{},{},{},{},{it},{nc},{steps},{bad},{med},{max}",
                v.value, v.cfg.tol, st.s.0, st.s.1, st.runs, rs.0, rs.1, st.d.0, st.d.1, rd.0, rd.1
            );
            xs.push(v.value.log10());
            for (k, (m, e)) in [st.s, st.d].into_iter().enumerate() {
                ys[k].0.push(m);
                ys[k].1.push(if e.is_finite() { e } else { 0.0 });
            }
        }
        let _ = writeln!(tables);
        // The statistics span decades along I_c: plot log10 there (band = SE / (X ln 10)),
        // if every value is positive.
        let log = axis == "ic" && ys.iter().all(|(m, _)| m.iter().all(|&x| x > 0.0));
        let curves = ys
            .into_iter()
            .zip(["S (mean pressure)", "D (deviatoric flow stress)"])
            .enumerate()
            .map(|(k, ((m, e), label))| {
                let (y, band) = if log {
                    (
                        m.iter().map(|x| x.log10()).collect(),
                        e.iter()
                            .zip(&m)
                            .map(|(e, x)| e / (x * std::f64::consts::LN_10))
                            .collect(),
                    )
                } else {
                    (m, e)
                };
                Curve {
                    label: label.into(),
                    x: xs.clone(),
                    y,
                    band: Some(band),
                    color: PALETTE[k],
                    dashed: false,
                }
            })
            .collect();
        panels.push(Panel {
            title: format!("period averages vs {axis}"),
            x_label: format!("log10 {axis}"),
            y_label: if log {
                "log10 (stress r / F_c)".into()
            } else {
                "stress r / F_c".into()
            },
            curves,
            vlines: vec![default_value.log10()],
        });
    }
    let _ = writeln!(
        md,
        "## Verdict\n\nCriterion: every ten-fold change of I_c, dt or tol moves the period average by < {} %.\n",
        100.0 * PLATEAU_TOL
    );
    for (name, t) in ["S", "D"].iter().zip(&tally) {
        let names = |pick: fn(&PlateauVerdict) -> bool| -> Vec<&str> {
            t.iter()
                .filter(|(_, v)| pick(v))
                .map(|(n, _)| n.as_str())
                .collect()
        };
        let outside = names(|v| matches!(v, PlateauVerdict::Outside(_)));
        let unresolved = names(|v| matches!(v, PlateauVerdict::NotResolved(_)));
        let overall = if !outside.is_empty() {
            format!(
                "**not met**: {} of {} changes outside the plateau ({}); {} not resolved",
                outside.len(),
                t.len(),
                outside.join(", "),
                unresolved.len()
            )
        } else if !unresolved.is_empty() {
            format!(
                "**not decided**: {} of {} changes not resolved at this N and R ({}), none outside",
                unresolved.len(),
                t.len(),
                unresolved.join(", ")
            )
        } else {
            format!("**met**: all {} changes in the plateau", t.len())
        };
        let _ = writeln!(md, "- {name}: {overall}");
    }
    let _ = writeln!(md);
    md.push_str(&tables);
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
    use crate::experiment::Preset;

    #[test]
    fn variants_change_one_parameter_tenfold_and_share_the_default() {
        let base = Config::preset(Preset::Quick);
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
            // besides the matched tolerance of the I_c and dt variants.
            let mut c = v.cfg.clone();
            match v.axis {
                "ic" => c.ic = base.ic,
                "dt" => c.dt = base.dt,
                _ => c.tol = base.tol,
            }
            if v.axis != "tol" {
                assert_eq!(v.cfg.tol, matched_tol(&base, v.cfg.ic, v.cfg.dt));
                c.tol = base.tol;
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

    #[test]
    fn matched_tolerance_keeps_the_kinematic_accuracy_and_is_never_looser() {
        let base = Config::preset(Preset::Quick);
        let tol = |axis, value| {
            variants(&base)
                .into_iter()
                .find(|v| v.axis == axis && v.value == value)
                .unwrap()
                .cfg
                .tol
        };
        assert_eq!((base.ic, base.tol), (1e-3, 1e-4));
        // One decade down in I_c: 100× tighter; ten times dt: 10× tighter (rounded, so that the
        // report shows 1e-6, not 1.0000000000000002e-6).
        assert_eq!(tol("ic", 1e-4), 1e-6);
        assert_eq!(tol("dt", base.dt * 10.0), 1e-5);
        // Faster rates and smaller steps are more accurate at the default tol; kept.
        assert_eq!(tol("ic", 1e-2), base.tol);
        assert_eq!(tol("ic", 1e-1), base.tol);
        assert_eq!(tol("dt", base.dt / 10.0), base.tol);
        assert_eq!(tol("ic", 1e-3), base.tol);
    }

    #[test]
    fn verdicts_need_two_standard_errors_either_way() {
        let v = |d, x, c| PlateauVerdict::of(d, x, c).to_string();
        assert_eq!(v(true, 0.0, (0.0, 0.5)), "default");
        assert_eq!(v(false, 2.0, (0.0, 0.0)), "(2-decade change)");
        assert_eq!(v(false, 1.0, (0.005, 0.005)), "**in plateau**");
        // |Δ| < 2 % but not by two SE: not resolved, not "in plateau".
        assert_eq!(v(false, 1.0, (0.005, 0.01)), "not resolved (SE 1 %)");
        // dt × 10 of the N = 200 study: +906 % ± 388 %.
        assert_eq!(v(false, 1.0, (9.06, 3.88)), "**outside plateau** (2.3 SE)");
        assert_eq!(v(false, 1.0, (-0.14, 0.38)), "not resolved (SE 38 %)");
    }
}
