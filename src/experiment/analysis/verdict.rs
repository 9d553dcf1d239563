//! The verdicts on the paper's claims (§3), computed from the period patterns of the groups.
//!
//! Each claim is a statistic of the valid runs with a standard error and a margin, and reads
//! **holds**, **does not hold** (the effect is resolved and contradicts the claim) or **not
//! resolved at N = n, R = r runs** with the runs that would resolve it; the rule, the noise-free
//! squared distances and the margin are in `decision.rs`. In short: with `k` = 2, `SE` the
//! jackknife standard error over runs, `ε` the numerical error (not measured yet: then the
//! decision rests on `k·SE` alone and the report says so) and the effect `e` the distance of the
//! statistic to the margin, a claim is decided when `k·SE + ε < e`; otherwise
//! `R_needed = ⌈R (k·SE/e')²⌉` runs per preparation would resolve it, `e'` the effect less the
//! numerical error (`= e` while it is not measured), because the SE of a mean over independent
//! runs falls as `1/√R` (at `R_needed` runs `k·SE` is `e'`). Distances of curves are in units of the pattern's amplitude `a` (max − min of the
//! ensemble-mean pattern), the margin of sameness is δ = 10 % of it.
//!
//! - (a) *Same pattern for both preparations*: the mean squared difference of the two
//!   preparations' ensemble patterns (σ_x and σ_y, all phases), less its noise,
//!   `mean_m[(p̄_1 − p̄_2)² − SE_1² − SE_2²] / a²`; holds when its root is resolved below δ.
//! - (b) *Transient shorter than one period*: per preparation, component and period p ≥ 2, the
//!   per-run deviation `c_{r,p}(m) − pattern_r(m)` of the period from the run's pattern, its
//!   ensemble mean squared less its noise, over `a²`; holds when every period's is resolved
//!   below δ. The first period's is reported (the transient itself); `D_p = RMS_m(c̄_p −
//!   pattern)/a` is shown too, noise included.
//! - (c) *σ_y(t) = σ_x(t + T/2)*: per preparation, the per-run difference
//!   `d(m) = σ_y(m) − σ_x(m + M/2)`, its ensemble mean squared less its noise, over `a²`; holds
//!   when both preparations' are resolved below δ.
//! - (d) *ν = 0.63 differs from ν = 0.42*: the σ_x patterns of both preparations pooled, on a
//!   common phase grid of 100 points (periodic linear interpolation). Amplitude: `a_63/a_42 − 1`,
//!   resolved outside ±δ; shape `s = (p̄ − mean p̄)/a`: `mean[(s_63 − s_42)² − SE_s,63² −
//!   SE_s,42²]` with `SE_s = SE_p/a`, its root resolved above δ. Holds when both differ; needs
//!   both ν.
//!
//! **Which runs, which phases.** Every verdict is computed over the *valid* runs only (largest
//! disc–disc overlap within the overlap budget, [`Group::valid`]); the runs left out are counted
//! in the statistic. A statistic over phases is taken over the phases where it is defined (a
//! phase whose samples were all removed, e.g. as strut samples, has no standard error) and the
//! phases left out are counted.
//!
//! A verdict is **not computable** (with the reason) when a preparation has fewer than
//! [`MIN_RUNS`] valid runs (the jackknife of a squared distance leaves one run out and needs two
//! left), when no phase has a statistic, for (b) with one period after the transient (the
//! pattern *is* that period), and for (d) when the preset does not run both ν. With two periods
//! in the pattern (3 periods run), periods 2 and 3 deviate from it by `±(c_2 − c_3)/2`: their statistics
//! are equal by construction; the table and the statistic say so.

use super::decision::{
    Claim, Decision, K_SE, SAME_MARGIN, Test, all_of, amplitude, jackknife, msd_paired, msd_two,
};
use super::fmt_nu;
use super::group::Group;
use super::numerics::NumericalErrors;
use super::stats::{resample, rms};
use crate::experiment::{Config, Prep};
use crate::output::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// Fewest valid runs per preparation a verdict needs (module docs).
pub const MIN_RUNS: usize = 3;

/// Result of a verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// Claim label.
    pub claim: String,
    /// Statistic, human readable (never NaN: an undefined number is written as such).
    pub statistic: String,
    /// The decision.
    pub decision: Decision,
    /// Discs per sample (the N of "not resolved at N").
    pub n: usize,
    /// Numerical error of the statistics (units of the pattern amplitude); `None`: not
    /// measured, and the decision rests on the statistical error alone.
    pub numerical: Option<f64>,
}

impl Verdict {
    fn new(claim: String, statistic: String, decision: Decision, n: usize) -> Verdict {
        Verdict {
            claim,
            statistic,
            decision,
            n,
            numerical: None,
        }
    }

    /// With the numerical error `eps` its tests were decided with.
    fn with_numerical(mut self, eps: Option<f64>) -> Verdict {
        self.numerical = eps;
        self
    }

    fn not_computable(claim: String, statistic: String, why: String, n: usize) -> Verdict {
        Verdict::new(claim, statistic, Decision::NotComputable(why), n)
    }

    /// Whether a statistic with an error was computed (decided or not resolved).
    pub fn computed(&self) -> bool {
        !matches!(self.decision, Decision::NotComputable(_))
    }

    /// `holds`, `does not hold`, `not resolved at N = n, R = r runs: ...` or
    /// `not computable: <why>`.
    pub fn outcome(&self) -> String {
        match &self.decision {
            Decision::Holds => "holds".into(),
            Decision::DoesNotHold => "does not hold".into(),
            Decision::NotResolved {
                runs,
                runs_needed: Some(r),
                ..
            } => format!(
                "not resolved at N = {}, R = {runs} runs: about {r} runs per preparation would resolve it",
                self.n
            ),
            Decision::NotResolved {
                runs,
                runs_needed: None,
                ..
            } => format!(
                "not resolved at N = {}, R = {runs} runs: more runs cannot resolve it at these numerics (the numerical error is not smaller than the effect)",
                self.n
            ),
            Decision::NotComputable(w) => format!("not computable: {w}"),
        }
    }

    /// The numerical-error term: `not measured` or its size.
    pub fn numerical_error(&self) -> String {
        match self.numerical {
            None => "not measured".into(),
            Some(e) => format!("{} of the amplitude", pct(e)),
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

/// A fraction as a percentage, one decimal.
fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// A squared-distance test as `RMS (2 SE: lo-hi)`, in % of the amplitude.
fn fmt_test(t: &Test) -> String {
    if !t.x.is_finite() {
        return "not computable (no phase with a standard error)".into();
    }
    if !t.se.is_finite() {
        return format!("{} (no standard error)", pct(t.value()));
    }
    let (lo, hi) = t.interval();
    format!(
        "{} ({} SE: {}-{})",
        pct(t.value()),
        K_SE,
        pct(lo).trim_end_matches(" %"),
        pct(hi)
    )
}

/// The decision of one test, in a few words (transient table).
fn short(d: &Decision) -> String {
    match d {
        Decision::Holds => "holds".into(),
        Decision::DoesNotHold => "does not hold".into(),
        Decision::NotResolved {
            runs_needed: Some(r),
            ..
        } => format!("not resolved (about {r} runs)"),
        Decision::NotResolved { .. } => "not resolved".into(),
        Decision::NotComputable(_) => "not computable".into(),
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

/// The runs of `g` as items of `curves(run)` per run, for the jackknife.
type Runs = Vec<Vec<Vec<f64>>>;

/// Per-run σ_x and σ_y patterns of `g`, one concatenated curve per run.
fn both_components(g: &Group) -> Vec<Vec<f64>> {
    let (px, py) = (g.patterns("sigma_x"), g.patterns("sigma_y"));
    px.into_iter()
        .zip(py)
        .map(|(mut x, y)| {
            x.extend(y);
            x
        })
        .collect()
}

/// Mean squared difference of two sets of per-run curves less its noise, over the squared
/// amplitude of their average ensemble pattern.
fn rel_msd_two(g: &[Vec<Vec<f64>>]) -> f64 {
    let (q, _) = msd_two(&g[0], &g[1]);
    let (ma, _) = Group::ensemble(&g[0]);
    let (mb, _) = Group::ensemble(&g[1]);
    let avg: Vec<f64> = ma.iter().zip(&mb).map(|(a, b)| 0.5 * (a + b)).collect();
    q / amplitude(&avg).powi(2)
}

pub(super) fn verdict_a(b: &Group, d: &Group, n: usize, eps: Option<f64>) -> Verdict {
    let runs = vec![both_components(b), both_components(d)];
    let total = runs[0].first().map_or(0, |c| c.len());
    let claim = claim_a(b.nu);
    let (_, used) = msd_two(&runs[0], &runs[1]);
    if used == 0 {
        return Verdict::not_computable(
            claim,
            String::new(),
            format!("none of {total} phase values has a standard error"),
            n,
        );
    }
    let x = rel_msd_two(&runs);
    let se = jackknife(&runs, rel_msd_two);
    let amp = {
        let (ma, _) = Group::ensemble(&runs[0]);
        let (mb, _) = Group::ensemble(&runs[1]);
        amplitude(
            &ma.iter()
                .zip(&mb)
                .map(|(a, b)| 0.5 * (a + b))
                .collect::<Vec<_>>(),
        )
    };
    let t = Test::squared(
        x,
        se,
        SAME_MARGIN,
        Claim::Same,
        b.runs.len().min(d.runs.len()),
    )
    .with_numerical(eps);
    Verdict::new(
        claim,
        format!(
            "RMS difference of the two patterns less noise (sigma_x and sigma_y, {used} phase values{}): {} of the amplitude {amp:.4} F_c/r, margin {}",
            left_out(total - used),
            fmt_test(&t),
            pct(SAME_MARGIN)
        ),
        t.decide(),
        n,
    )
    .with_numerical(eps)
}

/// Mean squared deviation of the runs' period curves `item[0]` from their patterns `item[1]`,
/// less its noise, over the squared amplitude of the ensemble pattern.
fn rel_msd_period(g: &[Runs]) -> f64 {
    let dev: Vec<Vec<f64>> = g[0]
        .iter()
        .map(|it| it[0].iter().zip(&it[1]).map(|(c, p)| c - p).collect())
        .collect();
    let pats: Vec<Vec<f64>> = g[0].iter().map(|it| it[1].clone()).collect();
    msd_paired(&dev).0 / amplitude(&Group::ensemble(&pats).0).powi(2)
}

/// Verdict (b); its transient table goes to `md` and `curves/transient_nu<ν><suffix>.csv`.
pub(super) fn verdict_b(
    b: &Group,
    d: &Group,
    md: &mut String,
    curves_dir: Option<&Path>,
    suffix: &str,
    n: usize,
    eps: Option<f64>,
) -> Verdict {
    let np = b.periods() as i64;
    // k: periods in the pattern (after the first).
    let k = np - 1;
    // The claim's tests: periods 2..np, both components, both preparations.
    let family = (4 * k.max(0)) as usize;
    let mut table = String::from("prep,component,period,rel_distance,excess,excess_se\n");
    let mut first = Vec::new();
    let mut decisions = Vec::new();
    // The period that deviates most: (root, description, test).
    let mut worst: Option<(f64, String, Test)> = None;
    let mut against: Option<String> = None;
    let _ = writeln!(
        md,
        "### Distance of each period to the periodic pattern, nu = {}\n",
        b.nu
    );
    let _ = writeln!(
        md,
        "D_p = RMS(c_p - pattern)/a, noise included; excess = the RMS deviation of period p from the pattern with the noise taken out (root of the mean squared deviation less its noise, in units of the pattern amplitude a, {K_SE} SE interval; notes: `src/experiment/analysis/decision.rs`); periods 2.. are tested against the margin {}, a period above it only at {:.2} SE, the level at which one false \"does not hold\" among the claim's {family} tests is as rare as for one test at {K_SE} SE; {k} periods in the pattern{}\n",
        pct(SAME_MARGIN),
        super::decision::k_against(family),
        match k {
            1 =>
                ". With one period after the transient the pattern is that period: its deviation is not computable",
            2 =>
                ". With two periods in the pattern, c_p - pattern = +-(c_2 - c_3)/2: the excess of periods 2 and 3 is equal by construction (when no sample is missing)",
            _ => "",
        }
    );
    let _ = writeln!(
        md,
        "| prep | component | period p | D_p | excess | test |\n|---|---|---|---|---|---|"
    );
    for g in [b, d] {
        for q in ["sigma_x", "sigma_y"] {
            let pats = g.patterns(q);
            let (pat, _) = Group::ensemble(&pats);
            let amp = amplitude(&pat);
            let rows: Vec<(f64, Option<Test>)> = (0..np)
                .map(|p| {
                    if p >= 1 && k == 1 {
                        return (f64::NAN, None);
                    }
                    let curves = g.period_curves(q, p);
                    let (c, _) = Group::ensemble(&curves);
                    let rel = rms_defined((0..g.m).map(|i| c[i] - pat[i])) / amp;
                    let runs: Vec<Runs> = vec![
                        curves
                            .into_iter()
                            .zip(pats.iter().cloned())
                            .map(|(c, p)| vec![c, p])
                            .collect(),
                    ];
                    let x = rel_msd_period(&runs);
                    let se = jackknife(&runs, rel_msd_period);
                    let t = Test::squared(x, se, SAME_MARGIN, Claim::Same, g.runs.len())
                        .with_numerical(eps)
                        .with_family(family);
                    (rel, Some(t))
                })
                .collect();
            // With k = 2 and no sample missing, c_p − pattern = ±(c_2 − c_3)/2: periods 2
            // and 3 agree (to rounding); say so rather than show it as two findings.
            let twins = k == 2
                && match (&rows[1].1, &rows[2].1) {
                    (Some(a), Some(c)) => (a.x - c.x).abs() <= 1e-9 * a.x.abs(),
                    _ => false,
                };
            for (p, (rel, t)) in rows.iter().enumerate() {
                let why = if p >= 1 && k == 1 {
                    "the pattern is this period"
                } else {
                    "no standard error"
                };
                let (x, se) = t.as_ref().map_or((f64::NAN, f64::NAN), |t| (t.x, t.se));
                let _ = writeln!(table, "{},{q},{},{rel},{x},{se}", g.prep, p + 1);
                let same = if twins && p >= 1 {
                    format!(" (= period {}, by construction)", 5 - (p + 1))
                } else {
                    String::new()
                };
                let (excess, test) = match t {
                    None => (format!("not computable ({why})"), "-".to_string()),
                    Some(t) if p == 0 => (fmt_test(t), "transient, not tested".into()),
                    Some(t) => (fmt_test(t), short(&t.decide())),
                };
                let _ = writeln!(
                    md,
                    "| {} | {q} | {} | {} | {excess}{same} | {test} |",
                    g.prep,
                    p + 1,
                    fmt_num(*rel, 3, why),
                );
                let Some(t) = t else { continue };
                if p == 0 {
                    first.push(format!("{} {q} {}", g.prep, pct(t.value())));
                    continue;
                }
                let dec = t.decide();
                if let Decision::NotComputable(_) = dec {
                    decisions.push(Decision::NotComputable(format!(
                        "no standard error for {} {q} period {}",
                        g.prep,
                        p + 1
                    )));
                } else {
                    if dec == Decision::DoesNotHold && against.is_none() {
                        against = Some(format!("{} {q} period {}: {}", g.prep, p + 1, fmt_test(t)));
                    }
                    decisions.push(dec);
                }
                if t.value().is_finite() && worst.as_ref().is_none_or(|w| t.value() > w.0) {
                    worst = Some((
                        t.value(),
                        format!("{} {q} period {}", g.prep, p + 1),
                        t.clone(),
                    ));
                }
            }
        }
    }
    let _ = writeln!(md);
    if let Some(dir) = curves_dir {
        let _ = write_atomic(
            &dir.join(format!("transient_nu{}{suffix}.csv", fmt_nu(b.nu))),
            table.as_bytes(),
        );
    }
    let first = format!("first period: {}", first.join(", "));
    let claim = claim_b(b.nu);
    if k < 1 {
        return Verdict::not_computable(
            claim,
            String::new(),
            "no complete period after the first".into(),
            n,
        );
    }
    if k == 1 {
        return Verdict::not_computable(
            claim,
            first,
            format!(
                "one period after the transient ({np} periods run; the pattern needs two after the first, periods >= 3)"
            ),
            n,
        );
    }
    let mut worst = worst.map_or_else(
        || "no period has a deviation".to_string(),
        |(_, at, t)| format!("largest excess {} of the amplitude ({at})", fmt_test(&t)),
    );
    // The largest estimate need not be the resolved one: name the test that decides.
    if let Some(a) = against {
        worst = format!("{worst}; resolved above the margin: {a}");
    }
    Verdict::new(
        claim,
        format!(
            "deviation of periods 2..{np} from the pattern, noise removed: {worst}, margin {}{}; {first}",
            pct(SAME_MARGIN),
            if k == 2 {
                " (two periods in the pattern: periods 2 and 3 both measure c_2 - c_3, equal by construction)"
            } else {
                ""
            }
        ),
        all_of(&decisions),
        n,
    )
    .with_numerical(eps)
}

/// Mean squared `σ_y(m) − σ_x(m + M/2)` of the runs (`item = [σ_x, σ_y]` patterns) less its
/// noise, over the squared amplitude of their ensemble patterns.
fn rel_msd_shift(g: &[Runs]) -> f64 {
    let d: Vec<Vec<f64>> = g[0]
        .iter()
        .map(|it| {
            let (x, y) = (&it[0], &it[1]);
            let m = x.len();
            (0..m).map(|i| y[i] - x[(i + m / 2) % m]).collect()
        })
        .collect();
    let both: Vec<Vec<f64>> = g[0].iter().map(|it| it.concat()).collect();
    msd_paired(&d).0 / amplitude(&Group::ensemble(&both).0).powi(2)
}

pub(super) fn verdict_c(gs: &[&Group], n: usize, eps: Option<f64>) -> Verdict {
    let mut parts = Vec::new();
    let mut decisions = Vec::new();
    let mut undefined = Vec::new();
    for g in gs {
        let runs: Vec<Runs> = vec![
            g.patterns("sigma_x")
                .into_iter()
                .zip(g.patterns("sigma_y"))
                .map(|(x, y)| vec![x, y])
                .collect(),
        ];
        let m = g.m;
        let d: Vec<Vec<f64>> = runs[0]
            .iter()
            .map(|it| (0..m).map(|i| it[1][i] - it[0][(i + m / 2) % m]).collect())
            .collect();
        let (_, used) = msd_paired(&d);
        if used == 0 {
            undefined.push(format!(
                "{}: none of {m} phases has a standard error",
                g.prep
            ));
            continue;
        }
        let t = Test::squared(
            rel_msd_shift(&runs),
            jackknife(&runs, rel_msd_shift),
            SAME_MARGIN,
            Claim::Same,
            g.runs.len(),
        )
        .with_numerical(eps)
        .with_family(gs.len());
        parts.push(format!(
            "{}: {} over {used} phases{}",
            g.prep,
            fmt_test(&t),
            left_out(m - used)
        ));
        decisions.push(t.decide());
    }
    let claim = claim_c(gs[0].nu);
    let stat = format!(
        "RMS of sigma_y(t) - sigma_x(t + T/2) less noise, in units of the amplitude: {}; margin {}",
        parts.join("; "),
        pct(SAME_MARGIN)
    );
    if undefined.is_empty() {
        Verdict::new(claim, stat, all_of(&decisions), n).with_numerical(eps)
    } else {
        Verdict::not_computable(claim, parts.join("; "), undefined.join("; "), n)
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

/// `a_63/a_42 − 1` of the pooled patterns `[0.42, 0.63]`.
fn amplitude_ratio(g: &[Vec<Vec<f64>>]) -> f64 {
    let a = |p: &[Vec<f64>]| amplitude(&Group::ensemble(p).0);
    a(&g[1]) / a(&g[0]) - 1.0
}

/// Mean squared difference of the shapes `(p̄ − mean p̄)/a` of the pooled patterns
/// `[0.42, 0.63]`, less its noise (`SE_s = SE_p/a`).
fn shape_msd(g: &[Vec<Vec<f64>>]) -> f64 {
    let shape = |p: &[Vec<f64>]| {
        let (m, se) = Group::ensemble(p);
        let a = amplitude(&m);
        let mean = m.iter().sum::<f64>() / m.len() as f64;
        let s: Vec<f64> = m.iter().map(|x| (x - mean) / a).collect();
        let ss: Vec<f64> = se.iter().map(|x| x / a).collect();
        (s, ss)
    };
    let (s42, e42) = shape(&g[0]);
    let (s63, e63) = shape(&g[1]);
    let v: Vec<f64> = (0..s42.len().min(s63.len()))
        .map(|i| (s63[i] - s42[i]).powi(2) - e42[i] * e42[i] - e63[i] * e63[i])
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Verdict (d) over `groups` (valid runs only; `note` counts the runs left out).
pub(super) fn verdict_d(
    cfg: &Config,
    groups: &[Group],
    note: &str,
    eps: Option<&NumericalErrors>,
) -> Verdict {
    let (eps_amp, eps_shape) = eps.map_or((None, None), |e| (e.d_amplitude, e.d_shape));
    let claim = CLAIM_D.to_string();
    let n = cfg.n;
    let has = |nu: f64| cfg.nus.iter().any(|&x| (x - nu).abs() < 1e-9);
    if !(has(0.42) && has(0.63)) {
        return Verdict::not_computable(
            claim,
            String::new(),
            "not run in this preset (needs nu = 0.42 and 0.63)".into(),
            n,
        );
    }
    let runs: Vec<Vec<Vec<f64>>> =
        vec![pooled_patterns(groups, 0.42), pooled_patterns(groups, 0.63)];
    for (nu, r) in [0.42, 0.63].iter().zip(&runs) {
        if r.len() < MIN_RUNS {
            return Verdict::not_computable(
                claim,
                note.to_string(),
                format!(
                    "{} valid run(s) at nu = {nu}, the error needs {MIN_RUNS}",
                    r.len()
                ),
                n,
            );
        }
    }
    let per_prep = groups
        .iter()
        .filter(|g| has(g.nu))
        .map(|g| g.runs.len())
        .min()
        .unwrap_or(0);
    let amp = Test::linear(
        amplitude_ratio(&runs),
        jackknife(&runs, amplitude_ratio),
        SAME_MARGIN,
        Claim::Differ,
        per_prep,
    )
    .with_numerical(eps_amp)
    .with_family(2);
    let shape = Test::squared(
        shape_msd(&runs),
        jackknife(&runs, shape_msd),
        SAME_MARGIN,
        Claim::Differ,
        per_prep,
    )
    .with_numerical(eps_shape)
    .with_family(2);
    if !(amp.x.is_finite() && shape.x.is_finite()) {
        return Verdict::not_computable(
            claim,
            note.to_string(),
            "a pooled sigma_x pattern has a phase without samples".into(),
            n,
        );
    }
    let a = |p: &[Vec<f64>]| amplitude(&Group::ensemble(p).0);
    let (lo, hi) = amp.interval();
    Verdict::new(
        claim,
        format!(
            "amplitude of sigma_x r/F_c {:.4} (0.42) vs {:.4} (0.63): a_63/a_42 - 1 = {:+.1} % ({K_SE} SE: {:+.1}..{:+.1} %), margin +-{}; shape distance less noise {} of the amplitude, margin {}",
            a(&runs[0]),
            a(&runs[1]),
            100.0 * amp.x,
            100.0 * lo,
            100.0 * hi,
            pct(SAME_MARGIN),
            fmt_test(&shape),
            pct(SAME_MARGIN)
        ),
        all_of(&[amp.decide(), shape.decide()]),
        n,
    )
    .with_numerical(eps_amp.zip(eps_shape).map(|(a, b)| a.max(b)))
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

/// Why the preparations `(valid, left out)` have no verdict: fewer than [`MIN_RUNS`] valid runs
/// in one of them (`None` if each has enough).
fn too_few(sets: &[(&Group, &[(String, f64)])], budget: f64) -> Option<String> {
    if sets.iter().all(|(v, _)| v.runs.len() >= MIN_RUNS) {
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
        "fewer than {MIN_RUNS} valid runs, the error of a statistic needs {MIN_RUNS} (its jackknife leaves one out) ({})",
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

/// The verdicts of `groups` (same order as the report's table: (a), (b), (c) per ν, then
/// (d)) over their valid runs, computed as the report does but writing nothing.
pub fn verdicts_of(cfg: &Config, groups: &[Group]) -> Vec<Verdict> {
    all_verdicts(cfg, groups, &mut String::new(), None, "", None)
}

/// [`verdicts_of`] with the numerical errors `eps` (`kneader numerics`).
pub fn verdicts_with(cfg: &Config, groups: &[Group], eps: &NumericalErrors) -> Vec<Verdict> {
    all_verdicts(cfg, groups, &mut String::new(), None, "", Some(eps))
}

/// The verdicts of `groups` (same order as the main table), over their valid runs (largest
/// overlap within `cfg.overlap_budget`); `md` receives verdict (b)'s tables, `curves_dir` (if
/// any) their CSV files.
pub(super) fn all_verdicts(
    cfg: &Config,
    groups: &[Group],
    md: &mut String,
    curves_dir: Option<&Path>,
    suffix: &str,
    eps: Option<&NumericalErrors>,
) -> Vec<Verdict> {
    let budget = cfg.overlap_budget;
    let n = cfg.n;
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
            if let Some(dir) = curves_dir {
                let _ = write_atomic(
                    &dir.join(format!("transient_nu{}{suffix}.csv", fmt_nu(nu))),
                    b"prep,component,period,rel_distance,excess,excess_se\n",
                );
            }
            for claim in [claim_a(nu), claim_b(nu), claim_c(nu)] {
                v.push(Verdict::not_computable(
                    claim,
                    String::new(),
                    why.clone(),
                    n,
                ));
            }
        } else {
            let e = eps.and_then(|e| e.at(nu));
            let (ea, eb, ec) = (
                e.and_then(|e| e.a),
                e.and_then(|e| e.b),
                e.and_then(|e| e.c),
            );
            v.push(verdict_a(&vb, &vd, n, ea).noted(&note));
            v.push(verdict_b(&vb, &vd, md, curves_dir, suffix, n, eb).noted(&note));
            v.push(verdict_c(&[&vb, &vd], n, ec).noted(&note));
        }
        valid_all.push(vb);
        valid_all.push(vd);
    }
    v.push(verdict_d(cfg, &valid_all, &notes_all.join("; "), eps));
    v
}
