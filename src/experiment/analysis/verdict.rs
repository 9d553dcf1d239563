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
//! **Which runs, which phases.** Every verdict is computed over the *valid* runs only (largest
//! disc–disc overlap within the overlap budget, [`Group::valid`]); the runs left out are counted
//! in the statistic. A statistic over phases is taken over the phases where it is defined (a
//! phase whose samples were all removed, e.g. as strut samples, has no standard error) and the
//! phases left out are counted.
//!
//! A verdict is **not computable** (`holds == None`, with [`Verdict::why`] saying why) when a
//! preparation has fewer than two valid runs (no standard error), when no phase has a statistic,
//! for (b) with one period after the transient (the pattern *is* that period), and for (d) when
//! the preset does not run both ν. With two periods in the pattern (k = 2), χ of periods 2 and 3
//! are equal by construction (`c_p − pattern = ±(c_2 − c_3)/2`); the table and the statistic
//! say so.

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
    /// Statistic, human readable (never NaN: an undefined number is written as such).
    pub statistic: String,
    /// Holds? `None`: not computable / not run.
    pub holds: Option<bool>,
    /// Why the verdict is not computable (`Some` exactly when `holds` is `None`).
    pub why: Option<String>,
}

impl Verdict {
    fn computed(claim: String, statistic: String, holds: bool) -> Verdict {
        Verdict {
            claim,
            statistic,
            holds: Some(holds),
            why: None,
        }
    }

    fn not_computable(claim: String, statistic: String, why: String) -> Verdict {
        Verdict {
            claim,
            statistic,
            holds: None,
            why: Some(why),
        }
    }

    /// `holds`, `does not hold` or `not computable: <why>`.
    pub fn outcome(&self) -> String {
        match (self.holds, &self.why) {
            (Some(true), _) => "holds".into(),
            (Some(false), _) => "does not hold".into(),
            (None, Some(w)) => format!("not computable: {w}"),
            (None, None) => "not computable".into(),
        }
    }

    /// Append `note` (runs excluded) to the statistic.
    fn noted(mut self, note: &str) -> Verdict {
        if !note.is_empty() {
            self.statistic = if self.statistic.is_empty() {
                note.to_string()
            } else {
                format!("{}; {note}", self.statistic)
            };
        }
        self
    }
}

/// An overlap in units of r, three significant digits.
pub(super) fn fmt_r(x: f64) -> String {
    if !x.is_finite() {
        "undefined".into()
    } else if x >= 0.01 {
        format!("{x:.2}")
    } else {
        format!("{x:.2e}")
    }
}

/// The overlap budget as written in the presets (`1e-3`, `0.9`).
pub(super) fn fmt_budget(b: f64) -> String {
    if b >= 0.01 {
        format!("{b}")
    } else {
        format!("{b:e}")
    }
}

/// A number with `prec` decimals, or `not computable (why)` when it is not finite.
pub(super) fn fmt_num(x: f64, prec: usize, why: &str) -> String {
    if x.is_finite() {
        format!("{x:.prec$}")
    } else {
        format!("not computable ({why})")
    }
}

fn claim_a(nu: f64) -> String {
    format!("(a) nu = {nu}: both preparations give the same period pattern")
}
fn claim_b(nu: f64) -> String {
    format!("(b) nu = {nu}: the transient is shorter than one period")
}
fn claim_c(nu: f64) -> String {
    format!("(c) nu = {nu}: sigma_y(t) = sigma_x(t + T/2)")
}
const CLAIM_D: &str = "(d) nu = 0.63 differs from nu = 0.42 in amplitude and shape";

/// Fraction of the defined (non-NaN) z within 2, max z, and the number of NaN z left out;
/// `None` if no z is defined.
fn z_summary(z: &[f64]) -> Option<(f64, f64, usize)> {
    let def: Vec<f64> = z.iter().copied().filter(|x| !x.is_nan()).collect();
    if def.is_empty() {
        return None;
    }
    let f = def.iter().filter(|&&x| x <= 2.0).count() as f64 / def.len() as f64;
    Some((
        f,
        def.iter().copied().fold(0.0, f64::max),
        z.len() - def.len(),
    ))
}

/// RMS over the finite values (NaN if none).
fn rms_defined(v: impl Iterator<Item = f64>) -> f64 {
    rms(v.filter(|x| x.is_finite()))
}

fn left_out(n: usize) -> String {
    if n == 0 {
        String::new()
    } else {
        format!(" ({n} without a standard error left out)")
    }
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
    let claim = claim_a(b.nu);
    let Some((f, zmax, nan)) = z_summary(&z) else {
        return Verdict::not_computable(
            claim,
            String::new(),
            format!("none of {} phase values has a standard error", z.len()),
        );
    };
    Verdict::computed(
        claim,
        format!(
            "{:.1} % of {} phase values (sigma_x and sigma_y){} within 2 SE; max abs(diff)/SE = {:.2}",
            100.0 * f,
            z.len() - nan,
            left_out(nan),
            zmax
        ),
        f >= FRACTION_REQUIRED,
    )
}

/// Verdict (b); its transient table goes to `md` and `curves/transient_nu<ν><suffix>.csv`.
pub(super) fn verdict_b(
    b: &Group,
    d: &Group,
    md: &mut String,
    curves_dir: &Path,
    suffix: &str,
) -> Verdict {
    let np = b.periods() as i64;
    // k: periods in the pattern (after the first).
    let k = np - 1;
    let mut worst: f64 = 0.0;
    let mut undefined = Vec::new();
    let mut table = String::from("prep,component,period,chi,rel_distance\n");
    let mut first = Vec::new();
    let _ = writeln!(
        md,
        "### Distance of each period to the periodic pattern, nu = {}\n",
        b.nu
    );
    let _ = writeln!(
        md,
        "chi_p = RMS(c_p - pattern) / (SE sqrt(1 -+ 1/k)), SE the single-period standard error pooled over periods 2.. and phases, k = {k} the number of periods in the pattern (about 1 if period p is periodic); D_p = RMS(c_p - pattern)/(max - min of pattern){}\n",
        match k {
            1 =>
                ". With one period after the transient the pattern is that period: its chi is not computable",
            2 =>
                ". With two periods in the pattern, c_p - pattern = +-(c_2 - c_3)/2: chi and D of periods 2 and 3 are equal by construction (when no sample is missing)",
            _ => "",
        }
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
            // the pattern's periods and the phases where it is defined (a 3-run SE alone is
            // too noisy to normalise by).
            let pooled =
                rms_defined((1..np).flat_map(|p| Group::ensemble(&g.period_curves(q, p)).1));
            let rows: Vec<(f64, f64)> = (0..np)
                .map(|p| {
                    if p >= 1 && k == 1 {
                        return (f64::NAN, f64::NAN);
                    }
                    let (c, _) = Group::ensemble(&g.period_curves(q, p));
                    let dist = rms_defined((0..g.m).map(|i| c[i] - pat[i]));
                    // Expected RMS of c_p − pattern for a periodic signal: SE √(1 ∓ 1/k) for a
                    // period inside (p ≥ 1) / outside (p = 0) the k-period pattern.
                    let f = if p >= 1 {
                        (1.0 - 1.0 / k as f64).sqrt()
                    } else {
                        (1.0 + 1.0 / k as f64).sqrt()
                    };
                    (dist / (pooled * f), dist / amp)
                })
                .collect();
            // With k = 2 and no sample missing, c_p − pattern = ±(c_2 − c_3)/2: periods 2
            // and 3 agree (to rounding); say so rather than show it as two findings.
            let twins = k == 2 && (rows[1].0 - rows[2].0).abs() <= 1e-9 * rows[1].0.abs();
            for (p, &(chi, rel)) in rows.iter().enumerate() {
                let _ = writeln!(table, "{},{q},{},{chi},{rel}", g.prep, p + 1);
                let why = if p >= 1 && k == 1 {
                    "the pattern is this period"
                } else {
                    "no standard error"
                };
                let same = if twins && p >= 1 {
                    format!(" (= period {}, by construction)", 5 - (p + 1))
                } else {
                    String::new()
                };
                let _ = writeln!(
                    md,
                    "| {} | {q} | {} | {}{same} | {} |",
                    g.prep,
                    p + 1,
                    fmt_num(chi, 2, why),
                    fmt_num(rel, 3, why)
                );
                if p == 0 {
                    first.push(chi);
                } else if chi.is_finite() {
                    worst = worst.max(chi);
                } else {
                    undefined.push(format!("{} {q} period {}", g.prep, p + 1));
                }
            }
        }
    }
    let _ = writeln!(md);
    let _ = write_atomic(
        &curves_dir.join(format!("transient_nu{}{suffix}.csv", fmt_nu(b.nu))),
        table.as_bytes(),
    );
    let first = first
        .iter()
        .map(|&x| fmt_num(x, 2, "no standard error"))
        .collect::<Vec<_>>()
        .join(", ");
    let claim = claim_b(b.nu);
    if k < 1 {
        return Verdict::not_computable(
            claim,
            String::new(),
            "no complete period after the first".into(),
        );
    }
    if k == 1 {
        return Verdict::not_computable(
            claim,
            format!("first period chi = {first}"),
            format!(
                "one period after the transient ({} periods run; the pattern needs two after the first, periods >= 3)",
                np
            ),
        );
    }
    if !undefined.is_empty() {
        return Verdict::not_computable(
            claim,
            format!("first period chi = {first}"),
            format!("no standard error for {}", undefined.join(", ")),
        );
    }
    Verdict::computed(
        claim,
        format!(
            "max chi over periods 2..{np} = {worst:.2} (limit {CHI_MAX}){}; first period chi = {first}",
            if k == 2 {
                " (two periods in the pattern: the chi of periods 2 and 3 both measure c_2 - c_3, equal by construction)"
            } else {
                ""
            }
        ),
        worst <= CHI_MAX,
    )
}

pub(super) fn verdict_c(gs: &[&Group]) -> Verdict {
    let mut parts = Vec::new();
    let mut holds = true;
    let mut undefined = Vec::new();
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
        match z_summary(&z) {
            Some((f, zmax, nan)) => {
                parts.push(format!(
                    "{}: {:.1} % of {} phases{} within 2 SE, max {:.2}",
                    g.prep,
                    100.0 * f,
                    z.len() - nan,
                    left_out(nan),
                    zmax
                ));
                holds &= f >= FRACTION_REQUIRED;
            }
            None => undefined.push(format!(
                "{}: none of {} phases has a standard error",
                g.prep,
                z.len()
            )),
        }
    }
    let claim = claim_c(gs[0].nu);
    if undefined.is_empty() {
        Verdict::computed(claim, parts.join("; "), holds)
    } else {
        Verdict::not_computable(claim, parts.join("; "), undefined.join("; "))
    }
}

/// Pooled (both preparations) σ_x pattern on 100 phases: per-run resampled patterns of the
/// groups at ν (valid runs only, as given).
fn pooled_patterns(groups: &[Group], nu: f64) -> Vec<Vec<f64>> {
    groups
        .iter()
        .filter(|g| g.nu == nu && !g.runs.is_empty())
        .flat_map(|g| g.patterns("sigma_x").into_iter().map(|p| resample(&p)))
        .collect()
}

/// Verdict (d) over `groups` (valid runs only; `note` counts the runs left out).
pub(super) fn verdict_d(cfg: &Config, groups: &[Group], note: &str) -> Verdict {
    let claim = CLAIM_D.to_string();
    let has = |nu: f64| cfg.nus.iter().any(|&x| (x - nu).abs() < 1e-9);
    if !(has(0.42) && has(0.63)) {
        return Verdict::not_computable(
            claim,
            String::new(),
            "not run in this preset (needs nu = 0.42 and 0.63)".into(),
        );
    }
    for nu in [0.42, 0.63] {
        let n = pooled_patterns(groups, nu).len();
        if n < 2 {
            return Verdict::not_computable(
                claim,
                note.to_string(),
                format!("{n} valid run(s) at nu = {nu}, a standard error needs 2"),
            );
        }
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
    if !(za.is_finite() && chi.is_finite()) {
        return Verdict::not_computable(
            claim,
            note.to_string(),
            "a pooled sigma_x pattern has a phase without samples".into(),
        );
    }
    Verdict::computed(
        claim,
        format!(
            "amplitude of sigma_x r/F_c: {a42:.4} +- {e42:.4} (0.42) vs {a63:.4} +- {e63:.4} (0.63), abs(diff)/SE = {za:.1}; shape distance chi = {chi:.1}"
        ),
        za > 2.0 && chi > 2.0,
    )
    .noted(note)
}

/// The runs of `g` left out as invalid, in words (empty if none).
fn exclusion_note(valid: &Group, out: &[(String, f64)], budget: f64) -> String {
    if out.is_empty() {
        return String::new();
    }
    let worst = out.iter().map(|x| x.1).fold(0.0, f64::max);
    format!(
        "{} of {} {} runs left out as invalid (overlap up to {} r > budget {} r)",
        out.len(),
        out.len() + valid.runs.len(),
        valid.prep,
        fmt_r(worst),
        fmt_budget(budget)
    )
}

/// Why the preparations `(valid, left out)` have no verdict: fewer than two valid runs in one
/// of them (`None` if each has two).
fn too_few(sets: &[(&Group, &[(String, f64)])], budget: f64) -> Option<String> {
    if sets.iter().all(|(v, _)| v.runs.len() >= 2) {
        return None;
    }
    let counts: Vec<String> = sets
        .iter()
        .map(|(v, out)| {
            format!(
                "{} {} of {}",
                v.prep,
                v.runs.len(),
                v.runs.len() + out.len()
            )
        })
        .collect();
    let worst = sets
        .iter()
        .flat_map(|(_, out)| out.iter().map(|x| x.1))
        .fold(f64::NAN, f64::max);
    let mut why = format!(
        "fewer than 2 valid runs, a standard error needs 2 ({})",
        counts.join(", ")
    );
    if !worst.is_nan() {
        why = format!(
            "run invalid: overlap up to {} r > budget {} r; {why}",
            fmt_r(worst),
            fmt_budget(budget)
        );
    }
    Some(why)
}

/// The verdicts of `groups` (same order as the main table), over their valid runs (largest
/// overlap within `cfg.overlap_budget`); `md` receives verdict (b)'s tables.
pub(super) fn all_verdicts(
    cfg: &Config,
    groups: &[Group],
    md: &mut String,
    curves_dir: &Path,
    suffix: &str,
) -> Vec<Verdict> {
    let budget = cfg.overlap_budget;
    let mut v = Vec::new();
    let mut valid_all = Vec::new();
    let mut notes_all = Vec::new();
    for &nu in &cfg.nus {
        let find = |p| groups.iter().find(|g| g.nu == nu && g.prep == p);
        let (Some(b), Some(d)) = (find(Prep::Ballistic), find(Prep::Dla)) else {
            continue;
        };
        let ((vb, ob), (vd, od)) = (b.valid(budget), d.valid(budget));
        let notes: Vec<String> = [
            exclusion_note(&vb, &ob, budget),
            exclusion_note(&vd, &od, budget),
        ]
        .into_iter()
        .filter(|s| !s.is_empty())
        .collect();
        let note = notes.join("; ");
        notes_all.extend(notes);
        let few = too_few(&[(&vb, &ob[..]), (&vd, &od[..])], budget);
        if let Some(why) = few {
            let _ = writeln!(
                md,
                "### Distance of each period to the periodic pattern, nu = {nu}\n\nnot computable: {why}\n"
            );
            let _ = write_atomic(
                &curves_dir.join(format!("transient_nu{}{suffix}.csv", fmt_nu(nu))),
                b"prep,component,period,chi,rel_distance\n",
            );
            for claim in [claim_a(nu), claim_b(nu), claim_c(nu)] {
                v.push(Verdict::not_computable(claim, String::new(), why.clone()));
            }
        } else {
            v.push(verdict_a(&vb, &vd).noted(&note));
            v.push(verdict_b(&vb, &vd, md, curves_dir, suffix).noted(&note));
            v.push(verdict_c(&[&vb, &vd]).noted(&note));
        }
        valid_all.push(vb);
        valid_all.push(vd);
    }
    v.push(verdict_d(cfg, &valid_all, &notes_all.join("; ")));
    v
}
