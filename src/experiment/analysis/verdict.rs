//! The verdicts on the paper's claims (§3), computed from the period patterns of the groups.
//!
//! - (a) *Same pattern for both preparations*: at each phase and for σ_x and σ_y,
//!   `z = |p_1 − p_2| / √(SE_1² + SE_2²)`; reported: the fraction of phases with z ≤ 2 and
//!   max z. Holds if the fraction is ≥ 0.9 (a fraction of 0.95 is expected for identical
//!   patterns with Gaussian errors; smoothing correlates neighbouring phases, so the fraction
//!   itself fluctuates).
//! - (b) *Transient shorter than one period*: for each period p the ensemble curve `c_p(m)` is
//!   compared with the pattern: `χ_p = RMS_m(c_p − pattern) / (SE √(1 ∓ 1/k))` with SE the
//!   standard error of a single period's ensemble mean pooled (RMS) over the k pattern periods
//!   and all phases, `−` for periods inside the pattern, `+` for the first (≈ 1 when period p is
//!   the periodic pattern plus noise, ≫ 1 in a transient), and `D_p = RMS_m(c_p − pattern) /
//!   (max − min of the pattern)`. Holds if χ_p ≤ 2 for every p ≥ 1, both preparations, σ_x and
//!   σ_y. χ_0 (the first period) is reported to show the transient itself.
//! - (c) *σ_y(t) = σ_x(t + T/2)*: per run the paired difference of the patterns
//!   `d(m) = σ_y(m) − σ_x(m + M/2)`, mean and SE over runs; fraction with |d| ≤ 2 SE and max
//!   |d|/SE per preparation. Holds if the fraction is ≥ 0.9 for each preparation.
//! - (d) *ν = 0.63 differs from ν = 0.42*: patterns of σ_x (both preparations pooled) on a common
//!   phase grid of 100 points (periodic linear interpolation). Amplitude `a = max − min` of the
//!   mean pattern, SE from the spread of the per-run amplitudes; shape `s = (p − mean p)/a`,
//!   `χ_shape = RMS(s_63 − s_42) / RMS(√(SE_s,63² + SE_s,42²))` with `SE_s = SE_p/a`. Holds if
//!   `|a_63 − a_42| > 2 √(SE_a,63² + SE_a,42²)` and `χ_shape > 2`. Needs both ν.
//!
//! A verdict is `None` ("not computable") when a statistic is not finite (e.g. SE with one run)
//! or, for (b), with fewer than three periods; (d) also when the preset does not run both ν.

use super::fmt_nu;
use super::group::Group;
use super::stats::{mean_se, resample, rms};
use crate::experiment::{Config, Prep};
use crate::output::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// Fraction of phases within 2 SE required by verdicts (a) and (c).
pub const FRACTION_REQUIRED: f64 = 0.9;
/// Largest χ of a period that counts as "periodic" in verdict (b).
pub const CHI_MAX: f64 = 2.0;

/// Result of a verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// Claim label.
    pub claim: String,
    /// Statistic, human readable.
    pub statistic: String,
    /// Holds? `None`: not computable / not run.
    pub holds: Option<bool>,
}

fn z_summary(z: &[f64]) -> (f64, f64) {
    if z.iter().any(|x| !x.is_finite()) {
        return (f64::NAN, f64::NAN);
    }
    let f = z.iter().filter(|&&x| x <= 2.0).count() as f64 / z.len().max(1) as f64;
    (f, z.iter().copied().fold(0.0, f64::max))
}

pub(super) fn verdict_a(b: &Group, d: &Group) -> Verdict {
    let mut z = Vec::new();
    for q in ["sigma_x", "sigma_y"] {
        let (pb, sb) = Group::ensemble(&b.patterns(q));
        let (pd, sd) = Group::ensemble(&d.patterns(q));
        z.extend(
            (0..pb.len()).map(|i| (pb[i] - pd[i]).abs() / (sb[i] * sb[i] + sd[i] * sd[i]).sqrt()),
        );
    }
    let (f, zmax) = z_summary(&z);
    Verdict {
        claim: format!(
            "(a) nu = {}: both preparations give the same period pattern",
            b.nu
        ),
        statistic: format!(
            "{:.1} % of {} phase values (sigma_x and sigma_y) within 2 SE; max abs(diff)/SE = {:.2}",
            100.0 * f,
            z.len(),
            zmax
        ),
        holds: f.is_finite().then_some(f >= FRACTION_REQUIRED),
    }
}

/// Verdict (b); its transient table goes to `curves/transient_nu<ν><suffix>.csv`.
pub(super) fn verdict_b(
    b: &Group,
    d: &Group,
    md: &mut String,
    curves_dir: &Path,
    suffix: &str,
) -> Verdict {
    let mut worst: f64 = 0.0;
    let mut ok = true;
    let mut table = String::from("prep,component,period,chi,rel_distance\n");
    let mut first = Vec::new();
    let _ = writeln!(
        md,
        "### Distance of each period to the periodic pattern, nu = {}\n",
        b.nu
    );
    let _ = writeln!(
        md,
        "chi_p = RMS(c_p - pattern) / (SE sqrt(1 -+ 1/k)), SE the single-period standard error pooled over periods 2.. and phases, k the number of periods in the pattern (about 1 if period p is periodic); D_p = RMS(c_p - pattern)/(max - min of pattern)\n"
    );
    let _ = writeln!(
        md,
        "| prep | component | period p | chi_p | D_p |\n|---|---|---|---|---|"
    );
    for g in [b, d] {
        for q in ["sigma_x", "sigma_y"] {
            let (pat, _) = Group::ensemble(&g.patterns(q));
            let amp = pat.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - pat.iter().copied().fold(f64::INFINITY, f64::min);
            // Noise level: the per-phase SE of one period's ensemble mean, pooled (RMS) over
            // the pattern's periods and phases (a 3-run SE alone is too noisy to normalise by).
            let np = g.periods() as i64;
            let pooled = rms((1..np).flat_map(|p| Group::ensemble(&g.period_curves(q, p)).1));
            let k = (np - 1) as f64;
            for p in 0..np {
                let (c, _) = Group::ensemble(&g.period_curves(q, p));
                let dist = rms((0..g.m).map(|i| c[i] - pat[i]));
                // Expected RMS of c_p − pattern for a periodic signal: SE √(1 ∓ 1/k) for a
                // period inside (p ≥ 1) / outside (p = 0) the k-period pattern.
                let f = if p >= 1 {
                    (1.0 - 1.0 / k).max(0.0).sqrt()
                } else {
                    (1.0 + 1.0 / k).sqrt()
                };
                let chi = dist / (pooled * f);
                let rel = dist / amp;
                let _ = writeln!(table, "{},{q},{},{chi},{rel}", g.prep, p + 1);
                let _ = writeln!(
                    md,
                    "| {} | {q} | {} | {chi:.2} | {:.3} |",
                    g.prep,
                    p + 1,
                    rel
                );
                if p == 0 {
                    first.push(chi);
                } else {
                    if !chi.is_finite() {
                        ok = false;
                    }
                    worst = worst.max(chi);
                }
            }
        }
    }
    let _ = writeln!(md);
    let _ = write_atomic(
        &curves_dir.join(format!("transient_nu{}{suffix}.csv", fmt_nu(b.nu))),
        table.as_bytes(),
    );
    // With fewer than two periods after the first, the pattern is that period itself (χ = 0).
    let computable = worst.is_finite() && b.periods() >= 3 && first.iter().all(|x| x.is_finite());
    Verdict {
        claim: format!(
            "(b) nu = {}: the transient is shorter than one period",
            b.nu
        ),
        statistic: format!(
            "max chi over periods 2..{} = {:.2} (limit {CHI_MAX}); first period chi = {}",
            b.periods(),
            worst,
            first
                .iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        holds: (computable && ok).then_some(worst <= CHI_MAX),
    }
}

pub(super) fn verdict_c(gs: &[&Group]) -> Verdict {
    let mut parts = Vec::new();
    let mut holds = Some(true);
    for g in gs {
        let (px, py) = (g.patterns("sigma_x"), g.patterns("sigma_y"));
        let m = g.m;
        let diffs: Vec<Vec<f64>> = px
            .iter()
            .zip(&py)
            .map(|(x, y)| (0..m).map(|i| y[i] - x[(i + m / 2) % m]).collect())
            .collect();
        let (dm, ds) = Group::ensemble(&diffs);
        let z: Vec<f64> = dm.iter().zip(&ds).map(|(a, s)| a.abs() / s).collect();
        let (f, zmax) = z_summary(&z);
        parts.push(format!(
            "{}: {:.1} % within 2 SE, max {:.2}",
            g.prep,
            100.0 * f,
            zmax
        ));
        holds = match (holds, f.is_finite()) {
            (Some(h), true) => Some(h && f >= FRACTION_REQUIRED),
            _ => None,
        };
    }
    Verdict {
        claim: format!("(c) nu = {}: sigma_y(t) = sigma_x(t + T/2)", gs[0].nu),
        statistic: parts.join("; "),
        holds,
    }
}

/// Pooled (both preparations) σ_x pattern on 100 phases: per-run resampled patterns.
fn pooled_patterns(groups: &[Group], nu: f64) -> Vec<Vec<f64>> {
    groups
        .iter()
        .filter(|g| g.nu == nu)
        .flat_map(|g| g.patterns("sigma_x").into_iter().map(|p| resample(&p)))
        .collect()
}

pub(super) fn verdict_d(cfg: &Config, groups: &[Group]) -> Verdict {
    let claim = "(d) nu = 0.63 differs from nu = 0.42 in amplitude and shape".to_string();
    let has = |nu: f64| cfg.nus.iter().any(|&x| (x - nu).abs() < 1e-9);
    if !(has(0.42) && has(0.63)) {
        return Verdict {
            claim,
            statistic: "not run in this preset (needs nu = 0.42 and 0.63)".into(),
            holds: None,
        };
    }
    let stats = |nu: f64| {
        let pr = pooled_patterns(groups, nu);
        let (m, se) = Group::ensemble(&pr);
        let amp = |p: &[f64]| {
            p.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - p.iter().copied().fold(f64::INFINITY, f64::min)
        };
        let a = amp(&m);
        let (_, ase) = mean_se(&pr.iter().map(|p| amp(p)).collect::<Vec<_>>());
        let mean = m.iter().sum::<f64>() / m.len() as f64;
        let shape: Vec<f64> = m.iter().map(|x| (x - mean) / a).collect();
        let sse: Vec<f64> = se.iter().map(|s| s / a).collect();
        (a, ase, shape, sse)
    };
    let (a42, e42, s42, se42) = stats(0.42);
    let (a63, e63, s63, se63) = stats(0.63);
    let za = (a63 - a42).abs() / (e42 * e42 + e63 * e63).sqrt();
    let chi = rms((0..100).map(|i| s63[i] - s42[i]))
        / rms((0..100).map(|i| (se42[i] * se42[i] + se63[i] * se63[i]).sqrt()));
    Verdict {
        claim,
        statistic: format!(
            "amplitude of sigma_x r/F_c: {a42:.4} +- {e42:.4} (0.42) vs {a63:.4} +- {e63:.4} (0.63), abs(diff)/SE = {za:.1}; shape distance chi = {chi:.1}"
        ),
        holds: (za.is_finite() && chi.is_finite()).then_some(za > 2.0 && chi > 2.0),
    }
}

/// The verdicts of `groups` (same order as the main table); `md` receives verdict (b)'s tables.
pub(super) fn all_verdicts(
    cfg: &Config,
    groups: &[Group],
    md: &mut String,
    curves_dir: &Path,
    suffix: &str,
) -> Vec<Verdict> {
    let mut v = Vec::new();
    for &nu in &cfg.nus {
        let find = |p| groups.iter().find(|g| g.nu == nu && g.prep == p);
        let (Some(b), Some(d)) = (find(Prep::Ballistic), find(Prep::Dla)) else {
            continue;
        };
        v.push(verdict_a(b, d));
        v.push(verdict_b(b, d, md, curves_dir, suffix));
        v.push(verdict_c(&[b, d]));
    }
    v.push(verdict_d(cfg, groups));
    v
}
