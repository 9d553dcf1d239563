//! The numerical error of the verdicts, measured on paired ensembles (`kneader numerics`).
//!
//! **Why ensembles.** The kneading is chaotic: after a period, two runs from one compacted
//! state at tol 1e-4 and 1e-6 differ sample by sample by 30–55 %. No step-wise reference can
//! say what the numerics do to a verdict; what can be measured is how the *ensemble
//! statistics* move when the same compacted states are kneaded with tighter numerics.
//!
//! **Pairs.** A reference experiment has the base's configuration except for the kneading's
//! step, solver or tolerance (`--knead-dt`, `--knead-solver`, `--knead-tol`): its runs start
//! from bit-identical compacted states (checked on the compaction samples), so run r of the
//! reference and run r of the base form a pair. Only pairs where both runs are valid (largest
//! overlap within the base's budget) are used; the statistics need [`super::MIN_RUNS`] pairs
//! per preparation. The base may itself knead with other numerics than it compacts with (a
//! kneading step finer than the compaction's, `--knead-dt`): a reference then differs from the
//! base's kneading numerics, and still compacts as the base does.
//!
//! **The error of a verdict.** Each verdict compares curves (`verdict.rs`); a bias `b(m)` of the
//! compared difference curve moves its RMS distance by at most `RMS(b)`, so the numerical error
//! `ε` of a claim is a bound on the RMS of the change, under the tighter numerics, of the curve
//! the claim's statistic is the RMS of. With `Δ_r = c_r(ref) − c_r(base)` the per-pair change of
//! that curve:
//!
//! - (a): the difference of the preparations' patterns (σ_x and σ_y): `x = msd_two(Δ_ball,
//!   Δ_dla) / a²`, the mean squared change of `p̄_ball − p̄_dla` less its noise;
//! - (b): per preparation, component and period p ≥ 2, the deviation `c_p − pattern`:
//!   `x = msd_paired(Δ) / a²`; the largest over them;
//! - (c): per preparation, `σ_y(m) − σ_x(m + M/2)`: `x = msd_paired(Δ) / a²`; the larger;
//! - (d): the amplitude ratio `a_63/a_42 − 1`: `ε = |Δ| + k·SE` of its paired change; the
//!   shape difference `s_63 − s_42` (`s = (p − mean p)/a`, `a` the base amplitude):
//!   `x = msd_two(Δs_63, Δs_42)`.
//!
//! `a` is the base's pattern amplitude (as in the verdicts), the SE a delete-one jackknife over
//! pairs, and the bound of a squared statistic is `ε = √max(0, x + k·SE)` with `k` = [`K_SE`]:
//! the change is at most ε at about two standard errors. With few pairs the bound is mostly
//! noise, and it shrinks as `R^(−1/4)`; it is an upper bound, not an estimate of the error.
//!
//! **Shorter references.** A reference may knead fewer periods than the base (at least 3,
//! so that it has a pattern and a period after it): the pairs then compare the base's first
//! periods with the reference's, the base cut where the reference ends
//! ([`Group::truncated`]). The bias so measured is that of the pattern over periods 2..P of
//! the reference, applied to the base's verdicts over all its periods: a tighter step or
//! tolerance changes the dynamics from the first step on, so a bias that is present shows in
//! the first periods; a drift that builds up only later would not.
//!
//! **Partial ensembles** (`kneader numerics --partial`): the runs finished so far in the
//! base and in each reference (at least one per ν and preparation), paired by run id; a ν
//! with fewer than [`super::MIN_RUNS`] pairs per preparation has its errors not measured.
//!
//! **Several references.** A tighter tolerance and a finer step measure two parts of the error;
//! the verdicts use their sum ([`NumericalErrors::sum`]).
//!
//! **Period averages.** `numerics.md` also reports, per (ν, preparation, period), the paired
//! change of the period averages `S = ⟨(σ_x + σ_y)/2⟩` and `D = ⟨σ_x − σ_y⟩` (mean ± SE over
//! pairs, and relative to the base mean of |S|).

use super::decision::{K_SE, amplitude, jackknife, msd_paired, msd_two};
use super::fmt_nu;
use super::group::Group;
use super::load::{load_finished, load_with};
use super::stats::{mean_se, resample};
use crate::experiment::error::{ExperimentError, Result};
use crate::experiment::{Config, Prep};
use crate::output::write_atomic;
use crate::plot::stress::{Curve, PALETTE, Panel, write_figure};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// File name of the measured errors in an experiment folder.
pub const NUMERICS_FILE: &str = "numerics.toml";

/// The numerical errors of the claims at one ν (units of the pattern amplitude; `None`: not
/// measured, e.g. too few valid pairs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ClaimErrors {
    /// Volume fraction.
    pub nu: f64,
    /// Claim (a).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
    /// Claim (b).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<f64>,
    /// Claim (c).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c: Option<f64>,
    /// Pairs per preparation at this ν (the fewest of the preparations; 0 where a partial
    /// reference has no run yet). Absent in files written before it was kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pairs: Option<usize>,
}

/// The numerical errors of every claim, from one reference or summed over several.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NumericalErrors {
    /// What was measured, in words (the report quotes it).
    pub source: String,
    /// Pairs per preparation (the fewest).
    pub pairs: usize,
    /// Per ν.
    pub nu: Vec<ClaimErrors>,
    /// Claim (d), amplitude ratio (fraction).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d_amplitude: Option<f64>,
    /// Claim (d), shape distance (fraction of the amplitude).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d_shape: Option<f64>,
}

fn add(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    Some(a? + b?)
}

impl NumericalErrors {
    /// "3 pairs per preparation", or per ν where they differ ("pairs per preparation: 0 at
    /// nu = 0.42, 3 at nu = 0.63") as with a partial reference.
    pub fn pairs_text(&self) -> String {
        let per: Vec<(f64, usize)> = self
            .nu
            .iter()
            .filter_map(|c| c.pairs.map(|p| (c.nu, p)))
            .collect();
        if per.len() < 2 || per.iter().all(|&(_, p)| p == per[0].1) {
            return format!("{} pairs per preparation", self.pairs);
        }
        let list: Vec<String> = per
            .iter()
            .map(|(nu, p)| format!("{p} at nu = {nu}"))
            .collect();
        format!("pairs per preparation: {}", list.join(", "))
    }

    /// The errors at ν (none if not measured there).
    pub fn at(&self, nu: f64) -> Option<&ClaimErrors> {
        self.nu.iter().find(|c| (c.nu - nu).abs() < 1e-9)
    }

    /// The sum of the errors of several references (module docs): a claim's error is measured
    /// only if every reference measured it.
    pub fn sum(parts: &[NumericalErrors]) -> NumericalErrors {
        let mut it = parts.iter();
        let Some(first) = it.next() else {
            return NumericalErrors::default();
        };
        let mut s = first.clone();
        for p in it {
            for c in &mut s.nu {
                let o = p.at(c.nu);
                c.a = add(c.a, o.and_then(|o| o.a));
                c.b = add(c.b, o.and_then(|o| o.b));
                c.c = add(c.c, o.and_then(|o| o.c));
                c.pairs = match (c.pairs, o.and_then(|o| o.pairs)) {
                    (Some(x), Some(y)) => Some(x.min(y)),
                    _ => None,
                };
            }
            s.d_amplitude = add(s.d_amplitude, p.d_amplitude);
            s.d_shape = add(s.d_shape, p.d_shape);
            s.pairs = s.pairs.min(p.pairs);
        }
        s.source = parts
            .iter()
            .map(|p| p.source.as_str())
            .collect::<Vec<_>>()
            .join(" + ");
        s
    }
}

/// `numerics.toml`: the base configuration it was measured on, the summed errors the verdicts
/// use, and each reference's part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NumericsFile {
    /// The base experiment's `experiment.toml` (the errors apply to that configuration only).
    pub base_config: String,
    /// The errors the verdicts use (the sum over the references).
    pub total: NumericalErrors,
    /// Each reference's errors.
    pub reference: Vec<NumericalErrors>,
}

impl NumericsFile {
    /// Read `path` (`None` if there is no such file).
    pub fn read(path: &Path) -> Result<Option<NumericsFile>> {
        if !path.is_file() {
            return Ok(None);
        }
        let s = std::fs::read_to_string(path).map_err(|source| ExperimentError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        toml::from_str(&s)
            .map(Some)
            .map_err(|e| ExperimentError::ConfigParse {
                path: path.to_path_buf(),
                reason: crate::scene::toml_error_line(&s, &e),
            })
    }
}

/// The numerical errors for the report of `cfg` in `dir`: `dir/numerics.toml`, or else the
/// committed measurement `notes/numerics/<preset>/numerics.toml` of the source tree, used only
/// when it was measured on exactly this configuration (the runs are then bit-identical).
/// Returns the errors and where they came from.
pub fn find(cfg: &Config, dir: &Path) -> Result<Option<(NumericalErrors, String)>> {
    let own = dir.join(NUMERICS_FILE);
    let committed = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("notes/numerics")
        .join(cfg.preset.as_str())
        .join(NUMERICS_FILE);
    let text = cfg.to_toml();
    for p in [own, committed] {
        if let Some(f) = NumericsFile::read(&p)?
            && f.base_config == text
        {
            // The committed file is named from the source tree's root, as the notes name it.
            let shown = p
                .strip_prefix(env!("CARGO_MANIFEST_DIR"))
                .unwrap_or(&p)
                .display()
                .to_string();
            return Ok(Some((f.total, shown)));
        }
    }
    Ok(None)
}

/// Per-run σ_x and σ_y patterns, concatenated.
fn both(g: &Group) -> Vec<Vec<f64>> {
    g.patterns("sigma_x")
        .into_iter()
        .zip(g.patterns("sigma_y"))
        .map(|(mut x, y)| {
            x.extend(y);
            x
        })
        .collect()
}

fn diff(r: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<Vec<f64>> {
    r.iter()
        .zip(b)
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p - q).collect())
        .collect()
}

/// `√max(0, x + k·SE)`: the bound of a squared statistic (module docs); `None` if undefined.
fn bound(x: f64, se: f64) -> Option<f64> {
    let b = (x + K_SE * se).max(0.0).sqrt();
    b.is_finite().then_some(b)
}

/// The largest of the defined values (`None` if one is undefined: the claim's error is then
/// not measured).
fn worst(v: &[Option<f64>]) -> Option<f64> {
    v.iter().try_fold(0.0f64, |m, x| x.map(|x| m.max(x)))
}

/// A base group and its reference restricted to the pairs valid in both.
struct Pair {
    base: Group,
    refg: Group,
    /// The reference has no finished run of this group yet (a partial reference).
    missing: bool,
}

/// Pair the groups of `base` and `refg` (same ν and preparation) by run id, checking that the
/// compactions are bit-identical; keep the pairs valid in both.
fn pair(base: &Group, refg: &Group, budget: f64) -> Result<Pair> {
    let mut b = base.clone();
    let mut r = refg.clone();
    b.runs.clear();
    r.runs.clear();
    for x in &base.runs {
        let Some(y) = refg.runs.iter().find(|y| y.record.id == x.record.id) else {
            continue;
        };
        if x.compaction != y.compaction {
            return Err(ExperimentError::Numerics(format!(
                "run {}: the reference's compaction differs from the base's, so they do not knead the same compacted state (a reference changes only --knead-dt, --knead-solver, --knead-tol)",
                x.record.id
            )));
        }
        if x.max_overlap() <= budget && y.max_overlap() <= budget {
            b.runs.push(x.clone());
            r.runs.push(y.clone());
        }
    }
    Ok(Pair {
        base: b,
        refg: r,
        missing: false,
    })
}

/// The errors of the reference groups `refg` against the base groups `base` of `cfg` (module
/// docs), paired by run id, and the table of period averages (markdown). `source` says what the
/// reference changes. An error if a pair's compactions differ.
pub fn errors_between(
    cfg: &Config,
    base: &[Group],
    refg: &[Group],
    source: &str,
) -> Result<(NumericalErrors, String)> {
    // A (ν, preparation) the reference has no run of yet (a partial reference) has no pair.
    let pairs: Vec<Pair> = base
        .iter()
        .map(
            |g| match refg.iter().find(|h| h.nu == g.nu && h.prep == g.prep) {
                Some(h) => pair(g, h, cfg.overlap_budget),
                None => {
                    let mut none = g.clone();
                    none.runs.clear();
                    Ok(Pair {
                        base: none.clone(),
                        refg: none,
                        missing: true,
                    })
                }
            },
        )
        .collect::<Result<_>>()?;
    let mut md = String::new();
    let e = errors_of(cfg, &pairs, source.to_string(), &mut md);
    Ok((e, md))
}

/// The errors of one reference against the base (module docs), and its details for the report.
fn errors_of(cfg: &Config, pairs: &[Pair], source: String, md: &mut String) -> NumericalErrors {
    let enough = |p: &Pair| p.base.runs.len() >= super::MIN_RUNS;
    let mut out = NumericalErrors {
        source,
        pairs: pairs.iter().map(|p| p.base.runs.len()).min().unwrap_or(0),
        ..Default::default()
    };
    let _ = writeln!(
        md,
        "| nu | prep | period | pairs | base <S> | change of <S> (+- SE) | change of <D> (+- SE) |\n|---|---|---|---|---|---|---|"
    );
    for &nu in &cfg.nus {
        let at: Vec<&Pair> = pairs.iter().filter(|p| p.base.nu == nu).collect();
        for p in &at {
            if p.base.runs.is_empty() {
                let _ = writeln!(
                    md,
                    "| {nu} | {} | - | 0 | {} | - | - |",
                    p.base.prep,
                    if p.missing {
                        "no reference run yet"
                    } else {
                        "no pair with both runs valid"
                    }
                );
            } else {
                period_averages(p, md);
            }
        }
        let mut ce = ClaimErrors {
            nu,
            pairs: at.iter().map(|p| p.base.runs.len()).min(),
            ..Default::default()
        };
        let find = |prep| at.iter().find(|p| p.base.prep == prep);
        if let (Some(b), Some(d)) = (find(Prep::Ballistic), find(Prep::Dla))
            && enough(b)
            && enough(d)
        {
            ce.a = error_a(b, d);
            ce.b = worst(&[error_b(b), error_b(d)]);
            ce.c = worst(&[error_c(b), error_c(d)]);
        }
        out.nu.push(ce);
    }
    let _ = writeln!(md);
    let pooled = |nu: f64| -> Vec<(Vec<f64>, Vec<f64>)> {
        pairs
            .iter()
            // A group with no pair yet (a partial reference) adds nothing.
            .filter(|p| p.base.nu == nu && !p.base.runs.is_empty())
            .flat_map(|p| {
                p.base
                    .patterns("sigma_x")
                    .into_iter()
                    .zip(p.refg.patterns("sigma_x"))
                    .map(|(b, r)| (resample(&b), resample(&r)))
            })
            .collect()
    };
    let has = |nu: f64| cfg.nus.iter().any(|&x| (x - nu).abs() < 1e-9);
    if has(0.42) && has(0.63) {
        let sets = vec![pooled(0.42), pooled(0.63)];
        if sets.iter().all(|s| s.len() >= super::MIN_RUNS) {
            let (x, se) = (ratio_change(&sets), jackknife(&sets, ratio_change));
            let e = x.abs() + K_SE * se;
            out.d_amplitude = e.is_finite().then_some(e);
            let x = shape_change(&sets);
            out.d_shape = bound(x, jackknife(&sets, shape_change));
        }
    }
    out
}

/// `a_63/a_42 − 1` of the reference less that of the base (pooled σ_x patterns as pairs).
fn ratio_change(s: &[Vec<(Vec<f64>, Vec<f64>)>]) -> f64 {
    let amp = |v: &[(Vec<f64>, Vec<f64>)], refr: bool| {
        let c: Vec<Vec<f64>> = v
            .iter()
            .map(|(b, r)| if refr { r.clone() } else { b.clone() })
            .collect();
        amplitude(&Group::ensemble(&c).0)
    };
    (amp(&s[1], true) / amp(&s[0], true)) - (amp(&s[1], false) / amp(&s[0], false))
}

/// Mean squared change of the shape difference `s_63 − s_42` less its noise (module docs).
fn shape_change(s: &[Vec<(Vec<f64>, Vec<f64>)>]) -> f64 {
    let delta = |v: &[(Vec<f64>, Vec<f64>)]| -> Vec<Vec<f64>> {
        let base: Vec<Vec<f64>> = v.iter().map(|x| x.0.clone()).collect();
        let a = amplitude(&Group::ensemble(&base).0);
        let shape = |c: &[f64]| -> Vec<f64> {
            let m = c.iter().sum::<f64>() / c.len() as f64;
            c.iter().map(|x| (x - m) / a).collect()
        };
        v.iter()
            .map(|(b, r)| {
                shape(r)
                    .into_iter()
                    .zip(shape(b))
                    .map(|(p, q)| p - q)
                    .collect()
            })
            .collect()
    };
    msd_two(&delta(&s[1]), &delta(&s[0])).0
}

fn base_amp(curves: &[Vec<f64>]) -> f64 {
    amplitude(&Group::ensemble(curves).0)
}

fn error_a(b: &Pair, d: &Pair) -> Option<f64> {
    let (bb, db) = (both(&b.base), both(&d.base));
    let (ma, _) = Group::ensemble(&bb);
    let (mb, _) = Group::ensemble(&db);
    let avg: Vec<f64> = ma.iter().zip(&mb).map(|(x, y)| 0.5 * (x + y)).collect();
    let a2 = amplitude(&avg).powi(2);
    let sets = vec![diff(&both(&b.refg), &bb), diff(&both(&d.refg), &db)];
    let stat = |s: &[Vec<Vec<f64>>]| msd_two(&s[0], &s[1]).0 / a2;
    bound(stat(&sets), jackknife(&sets, stat))
}

fn error_b(p: &Pair) -> Option<f64> {
    let np = p.base.periods() as i64;
    if np < 3 {
        return None;
    }
    let mut v = Vec::new();
    for q in ["sigma_x", "sigma_y"] {
        let (pb, pr) = (p.base.patterns(q), p.refg.patterns(q));
        let a2 = base_amp(&pb).powi(2);
        for per in 1..np {
            let devb = diff(&p.base.period_curves(q, per), &pb);
            let devr = diff(&p.refg.period_curves(q, per), &pr);
            let sets = vec![diff(&devr, &devb)];
            let stat = |s: &[Vec<Vec<f64>>]| msd_paired(&s[0]).0 / a2;
            v.push(bound(stat(&sets), jackknife(&sets, stat)));
        }
    }
    worst(&v)
}

fn error_c(p: &Pair) -> Option<f64> {
    let shift = |g: &Group| -> Vec<Vec<f64>> {
        let m = g.m;
        g.patterns("sigma_x")
            .into_iter()
            .zip(g.patterns("sigma_y"))
            .map(|(x, y)| (0..m).map(|i| y[i] - x[(i + m / 2) % m]).collect())
            .collect()
    };
    let a2 = base_amp(&both(&p.base)).powi(2);
    let sets = vec![diff(&shift(&p.refg), &shift(&p.base))];
    let stat = |s: &[Vec<Vec<f64>>]| msd_paired(&s[0]).0 / a2;
    bound(stat(&sets), jackknife(&sets, stat))
}

/// Mean over the defined values of a curve.
fn avg(c: &[f64]) -> f64 {
    let v: Vec<f64> = c.iter().copied().filter(|x| x.is_finite()).collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// The period-average rows of one pair of groups.
fn period_averages(p: &Pair, md: &mut String) {
    let np = p.base.periods() as i64;
    for per in 0..np {
        let sd = |g: &Group| -> Vec<(f64, f64)> {
            g.period_curves("sigma_x", per)
                .iter()
                .zip(g.period_curves("sigma_y", per))
                .map(|(x, y)| {
                    let (ax, ay) = (avg(x), avg(&y));
                    (0.5 * (ax + ay), ax - ay)
                })
                .collect()
        };
        let (b, r) = (sd(&p.base), sd(&p.refg));
        let ds: Vec<f64> = r.iter().zip(&b).map(|(x, y)| x.0 - y.0).collect();
        let dd: Vec<f64> = r.iter().zip(&b).map(|(x, y)| x.1 - y.1).collect();
        let s0 = mean_se(&b.iter().map(|x| x.0.abs()).collect::<Vec<_>>()).0;
        let (ms, es) = mean_se(&ds);
        let (mdd, ed) = mean_se(&dd);
        let rel = |x: f64| format!("{:+.1} %", 100.0 * x / s0);
        // One pair has no SE: say so rather than print NaN.
        let change = |m: f64, e: f64| {
            if e.is_finite() {
                format!(
                    "{m:+.4} +- {e:.4} ({} +- {})",
                    rel(m),
                    rel(e).trim_start_matches('+')
                )
            } else {
                format!("{m:+.4} ({}; one pair, no SE)", rel(m))
            }
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {s0:.4} | {} | {} |",
            p.base.nu,
            p.base.prep,
            per + 1,
            p.base.runs.len(),
            change(ms, es),
            change(mdd, ed),
        );
    }
}

/// The figure `numerics_nu<ν>`: per preparation, the σ_x and σ_y patterns of the base (solid,
/// ±SE) and of each reference (dashed).
fn figure(fig: &Path, nu: f64, base: &[Group], refs: &[(String, Vec<Group>)]) -> Result<()> {
    let mut panels = Vec::new();
    for prep in Prep::ALL {
        let Some(g) = base.iter().find(|g| g.nu == nu && g.prep == prep) else {
            continue;
        };
        let mut curves = Vec::new();
        for (q, c) in [("sigma_x", 0), ("sigma_y", 1)] {
            let (m, s) = Group::ensemble(&g.patterns(q));
            curves.push(Curve {
                label: format!("{q}, base"),
                x: g.phases(),
                y: m,
                band: Some(
                    s.iter()
                        .map(|v| if v.is_finite() { *v } else { 0.0 })
                        .collect(),
                ),
                color: PALETTE[c],
                dashed: false,
            });
            for (k, (label, rg)) in refs.iter().enumerate() {
                if let Some(h) = rg.iter().find(|h| h.nu == nu && h.prep == prep) {
                    curves.push(Curve {
                        label: format!("{q}, {label}"),
                        x: h.phases(),
                        y: Group::ensemble(&h.patterns(q)).0,
                        band: None,
                        color: PALETTE[(2 + 2 * k + c) % PALETTE.len()],
                        dashed: true,
                    });
                }
            }
        }
        panels.push(Panel {
            title: format!(
                "{}, nu = {nu}: pattern under tighter numerics",
                prep.label()
            ),
            x_label: "t / T (mod 1)".into(),
            y_label: "sigma r / F_c".into(),
            curves,
            vlines: vec![0.5],
        });
    }
    write_figure(
        &fig.join(format!("numerics_nu{}", fmt_nu(nu))),
        &panels,
        (620, 460),
    )?;
    Ok(())
}

/// A reference's legend label: what it changes (`dt 1e-4`, `nsgs-f3-c10-p0.003 1e-6`).
fn short_label(base: &Config, r: &Config) -> String {
    let mut parts = Vec::new();
    if r.knead_solver_spec().ok() != base.knead_solver_spec().ok() {
        let solver = if r.knead_solver.is_empty() {
            r.solver.label()
        } else {
            r.knead_solver.clone()
        };
        parts.push(format!("{solver} {:e}", r.knead_tol.unwrap_or(r.tol)));
    }
    if r.knead_dt_requested() != base.knead_dt_requested() {
        parts.push(format!("dt {:e}", r.knead_dt_requested()));
    }
    parts.join(", ")
}

/// Fewest periods a shorter reference kneads (a pattern over periods 2.., and a period after
/// the first to test (b) on).
pub const MIN_REFERENCE_PERIODS: usize = 3;

/// What a reference changes, in words (`knead_tol: - vs 1e-6` and the like).
fn describe(base: &Config, r: &Config) -> Result<String> {
    let mut diffs = base.differences(r);
    if r.periods != base.periods {
        if r.periods > base.periods || r.periods < MIN_REFERENCE_PERIODS {
            return Err(ExperimentError::Numerics(format!(
                "the reference kneads {} periods and the base {}: a reference may be shorter than the base, but needs at least {MIN_REFERENCE_PERIODS} periods and at most the base's",
                r.periods, base.periods
            )));
        }
        diffs.retain(|d| !d.starts_with("periods:"));
    }
    let allowed = ["knead_dt", "knead_solver", "knead_tol"];
    if let Some(d) = diffs
        .iter()
        .find(|d| !allowed.iter().any(|a| d.starts_with(&format!("{a}:"))))
    {
        return Err(ExperimentError::Numerics(format!(
            "the reference differs from the base in more than the kneading's numerics ({d}); give the base's settings and change only --knead-dt, --knead-solver, --knead-tol"
        )));
    }
    if diffs.is_empty() {
        return Err(ExperimentError::Numerics(
            "the reference has the base's settings: it would measure nothing (give it --knead-dt, --knead-solver or --knead-tol)".into(),
        ));
    }
    let solver = r.knead_solver_spec().map(|s| s.label()).unwrap_or_default();
    let over = if r.periods < base.periods {
        format!(
            ", over its first {} of the base's {} periods",
            r.periods, base.periods
        )
    } else {
        String::new()
    };
    Ok(format!(
        "kneaded with {solver} at tol {:e}, dt {:e}{over}",
        r.knead_tol.unwrap_or(r.tol),
        r.knead_dt_requested()
    ))
}

/// Measure the numerical error of the base experiment in `base_dir` against the references
/// `refs` (module docs); writes `out/numerics.toml`, `out/numerics.md` and the figures
/// `out/figures/numerics_nu*`, and returns the file's contents. With `partial`, the runs
/// finished so far (module docs).
pub fn measure(base_dir: &Path, refs: &[&Path], out: &Path, partial: bool) -> Result<NumericsFile> {
    let cfg = Config::read(base_dir)?;
    let base = load_with(&cfg, base_dir, partial)?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Numerical error of the verdicts: `{}` against tighter numerics\n",
        base_dir.display()
    );
    let _ = writeln!(
        md,
        "Each reference kneads the base's compacted states (bit-identical compactions, checked) with tighter numerics; run r of the reference and of the base form a pair. The error of a claim is a bound, at {K_SE} standard errors over pairs, on the RMS change of the curve its statistic measures, in units of the pattern amplitude (`src/experiment/analysis/numerics.rs`); the verdicts use the sum over the references.\n"
    );
    let mut parts = Vec::new();
    let mut ref_groups = Vec::new();
    let mut shortest = cfg.periods;
    for r in refs {
        let rc = Config::read(r)?;
        let what = describe(&cfg, &rc)?;
        let rg = if partial {
            load_finished(&rc, r)?
        } else {
            load_with(&rc, r, false)?
        };
        shortest = shortest.min(rc.periods);
        let base: Vec<Group> = base.iter().map(|g| g.truncated(rc.periods)).collect();
        let _ = writeln!(md, "## Reference `{}`: {what}\n", r.display());
        let unconv: u64 = rg
            .iter()
            .flat_map(|g| &g.runs)
            .map(|x| x.record.nonconverged)
            .sum();
        let steps: u64 = rg
            .iter()
            .flat_map(|g| &g.runs)
            .map(|x| x.record.knead_steps)
            .sum();
        // Wall times over the runs both have; the base's scaled to the reference's periods.
        let ids: Vec<&str> = rg
            .iter()
            .flat_map(|g| &g.runs)
            .map(|x| x.record.id.as_str())
            .collect();
        let paired = |x: &&super::group::RunData| ids.contains(&x.record.id.as_str());
        let cpu_b: f64 = base
            .iter()
            .flat_map(|g| &g.runs)
            .filter(paired)
            .map(|x| x.record.knead_s)
            .sum::<f64>()
            * rc.periods as f64
            / cfg.periods as f64;
        let cpu_r: f64 = rg
            .iter()
            .flat_map(|g| &g.runs)
            .filter(|x| {
                base.iter()
                    .flat_map(|g| &g.runs)
                    .any(|y| y.record.id == x.record.id)
            })
            .map(|x| x.record.knead_s)
            .sum();
        let scaled = if rc.periods < cfg.periods {
            format!(" (scaled to {} of its {} periods)", rc.periods, cfg.periods)
        } else {
            String::new()
        };
        let _ = writeln!(
            md,
            "- {unconv} of its {steps} kneading steps did not converge; kneading wall time over the paired runs {cpu_r:.0} s against the base's {cpu_b:.0} s{scaled} ({:.1}x)\n",
            cpu_r / cpu_b
        );
        let (e, table) = errors_between(&cfg, &base, &rg, &what)?;
        md.push_str(&table);
        write_errors(&mut md, &e);
        parts.push(e);
        ref_groups.push((short_label(&cfg, &rc), rg));
    }
    let total = NumericalErrors::sum(&parts);
    let _ = writeln!(md, "## The numerical error the verdicts use (sum)\n");
    write_errors(&mut md, &total);
    std::fs::create_dir_all(out.join("figures"))?;
    let base: Vec<Group> = base.iter().map(|g| g.truncated(shortest)).collect();
    for &nu in &cfg.nus {
        figure(&out.join("figures"), nu, &base, &ref_groups)?;
        let _ = writeln!(
            md,
            "![patterns, nu = {nu}](figures/numerics_nu{}.png)\n",
            fmt_nu(nu)
        );
    }
    let file = NumericsFile {
        base_config: cfg.to_toml(),
        total,
        reference: parts,
    };
    let text = toml::to_string(&file).map_err(|e| ExperimentError::Numerics(e.to_string()))?;
    write_atomic(&out.join("numerics.md"), md.as_bytes())?;
    write_atomic(&out.join(NUMERICS_FILE), text.as_bytes())?;
    Ok(file)
}

fn fmt_eps(x: Option<f64>) -> String {
    x.map_or("not measured".into(), |e| format!("{:.1} %", 100.0 * e))
}

fn write_errors(md: &mut String, e: &NumericalErrors) {
    let _ = writeln!(
        md,
        "| claim | numerical error (bound, % of the amplitude) |\n|---|---|"
    );
    for c in &e.nu {
        let _ = writeln!(md, "| (a) nu = {} | {} |", c.nu, fmt_eps(c.a));
        let _ = writeln!(md, "| (b) nu = {} | {} |", c.nu, fmt_eps(c.b));
        let _ = writeln!(md, "| (c) nu = {} | {} |", c.nu, fmt_eps(c.c));
    }
    let _ = writeln!(
        md,
        "| (d) amplitude ratio | {} |\n| (d) shape | {} |\n\n{} (the fewest of the two preparations).\n",
        fmt_eps(e.d_amplitude),
        fmt_eps(e.d_shape),
        e.pairs_text()
    );
}
