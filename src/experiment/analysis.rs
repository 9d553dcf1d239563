//! Statistics, verdicts, curves, figures and `summary.md` of a finished experiment.
//!
//! Everything here is computed from the run files only (see the module docs of
//! [`crate::experiment`]), in a fixed order, so the results are bit-identical however the runs
//! were computed.
//!
//! ## Statistics
//! - **Grid.** A sample row is the mean over a block of K steps; block `j` covers
//!   `[jKh, (j+1)Kh)`. With `M = S/K` blocks per period, block `j` is phase `m = j mod M` of period
//!   `p = ⌊j/M⌋` (p = −1 is the DLA's quarter period before t = 0).
//! - **Smoothing.** Each run's series is smoothed by a centred running mean over
//!   `w = max(1, round(0.05 M))` blocks (odd; 5 % of the period, paper), truncated at the ends.
//! - **Ensemble.** At each time, mean over the R runs and standard error `SE = s/√R` (s the
//!   sample standard deviation; undefined for R = 1).
//! - **Period pattern.** Per run, the mean over the periods p = 1..P−1 (after the first period,
//!   the transient) at each phase; then mean and SE over runs. Runs are independent, periods of
//!   one run are not, so errors come from the spread across runs.
//!
//! - **Strut steps** (`notes/decisions/0003-strut-steps.md`): a step where a wall contact carries
//!   more than the strut force (its membrane indentation exceeds a tenth of the cohesive range)
//!   is counted per preparation, and every statistic is given twice: over all samples, and with
//!   the samples (blocks of K steps) that contain a strut step removed. Removed samples are
//!   missing values: the running mean, the period pattern and the ensemble mean are taken over
//!   the samples present (a phase with no sample left in any run is missing too). Without strut
//!   steps both versions are identical.
//!
//! ## Verdicts (paper §3)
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

use super::{Config, Prep, RunRecord, RunSpec, run_done};
use crate::knead::observe::{SampleRow, parse_series};
use crate::output::write_atomic;
use crate::plot::stress::{Curve, PALETTE, Panel, write_figure};
use anyhow::{Context, Result, bail};
use std::fmt::Write as _;
use std::path::Path;

/// Fraction of phases within 2 SE required by verdicts (a) and (c).
pub const FRACTION_REQUIRED: f64 = 0.9;
/// Largest χ of a period that counts as "periodic" in verdict (b).
pub const CHI_MAX: f64 = 2.0;

/// Quantities averaged and written in the time curves.
const QUANTITIES: [&str; 8] = [
    "sigma_x",
    "sigma_y",
    "lw_xx",
    "lw_yy",
    "lw_xy",
    "z",
    "fabric",
    "fabric_dev",
];

fn get(r: &SampleRow, q: &str) -> f64 {
    match q {
        "sigma_x" => r.sigma_x,
        "sigma_y" => r.sigma_y,
        "lw_xx" => r.lw_xx,
        "lw_yy" => r.lw_yy,
        "lw_xy" => r.lw_xy,
        "z" => r.z,
        "fabric" => r.fabric,
        "fabric_dev" => r.fabric_dev,
        _ => f64::NAN,
    }
}

/// Centred running mean over `w` samples (w odd), truncated at the ends; missing (NaN) samples
/// are skipped (NaN if the window has none).
pub fn smooth(x: &[f64], w: usize) -> Vec<f64> {
    let h = w / 2;
    (0..x.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(h), (i + h + 1).min(x.len()));
            let (s, n) = x[a..b]
                .iter()
                .filter(|v| !v.is_nan())
                .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
            if n == 0 { f64::NAN } else { s / n as f64 }
        })
        .collect()
}

/// Mean and standard error `s/√n` of values (SE NaN for n < 2); missing (NaN) values are
/// skipped.
pub fn mean_se(v: &[f64]) -> (f64, f64) {
    let v: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
    let v = &v[..];
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, f64::NAN);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (s / n as f64).sqrt()
    }
}

/// One run's data on the block grid.
#[derive(Clone, Debug)]
pub struct RunData {
    /// The run record.
    pub record: RunRecord,
    /// Kneading rows.
    pub rows: Vec<SampleRow>,
    /// Compaction rows.
    pub compaction: Vec<SampleRow>,
    /// Block index of `rows[0]`.
    pub j0: i64,
}

/// The runs of one (ν, preparation).
#[derive(Clone, Debug)]
pub struct Group {
    /// Volume fraction.
    pub nu: f64,
    /// Preparation.
    pub prep: Prep,
    /// Runs in repetition order.
    pub runs: Vec<RunData>,
    /// Blocks per period M.
    pub m: usize,
    /// Period T.
    pub period: f64,
    /// Block duration K h.
    pub block: f64,
    /// Smoothing window (blocks).
    pub window: usize,
}

impl Group {
    /// Smoothed series of quantity `q` for every run.
    pub fn smoothed(&self, q: &str) -> Vec<Vec<f64>> {
        self.runs
            .iter()
            .map(|r| {
                smooth(
                    &r.rows.iter().map(|x| get(x, q)).collect::<Vec<_>>(),
                    self.window,
                )
            })
            .collect()
    }

    /// Period index and phase of row `i`.
    fn period_phase(&self, i: usize) -> (i64, usize) {
        let j = self.runs[0].j0 + i as i64;
        (
            j.div_euclid(self.m as i64),
            j.rem_euclid(self.m as i64) as usize,
        )
    }

    /// Number of complete periods p ≥ 0 in the series.
    pub fn periods(&self) -> usize {
        let n = self.runs[0].rows.len();
        let last = self.period_phase(n - 1);
        if last.1 == self.m - 1 {
            (last.0 + 1).max(0) as usize
        } else {
            last.0.max(0) as usize
        }
    }

    /// Per-run curve of quantity `q` (smoothed) in period p: `[run][phase]`.
    pub fn period_curves(&self, q: &str, p: i64) -> Vec<Vec<f64>> {
        let sm = self.smoothed(q);
        sm.iter()
            .map(|s| {
                let mut c = vec![f64::NAN; self.m];
                for (i, &v) in s.iter().enumerate() {
                    let (pp, ph) = self.period_phase(i);
                    if pp == p {
                        c[ph] = v;
                    }
                }
                c
            })
            .collect()
    }

    /// Per-run period pattern of `q` (mean over periods 1..P−1 of the samples present):
    /// `[run][phase]`.
    pub fn patterns(&self, q: &str) -> Vec<Vec<f64>> {
        let np = self.periods() as i64;
        let mut acc = vec![vec![(0.0, 0usize); self.m]; self.runs.len()];
        for p in 1..np {
            for (a, c) in acc.iter_mut().zip(self.period_curves(q, p)) {
                for (x, y) in a.iter_mut().zip(c) {
                    if !y.is_nan() {
                        x.0 += y;
                        x.1 += 1;
                    }
                }
            }
        }
        acc.into_iter()
            .map(|a| {
                a.into_iter()
                    .map(|(s, n)| if n == 0 { f64::NAN } else { s / n as f64 })
                    .collect()
            })
            .collect()
    }

    /// Strut steps of the kneading series, summed over runs, and the samples containing one.
    pub fn strut_counts(&self) -> (u64, u64) {
        let rows = self.runs.iter().flat_map(|r| &r.rows);
        rows.fold((0, 0), |(s, b), x| {
            (s + x.strut_steps, b + (x.strut_steps > 0) as u64)
        })
    }

    /// The group with every sample that contains a strut step removed (its observables set
    /// missing, NaN; module docs).
    pub fn without_struts(&self) -> Group {
        let mut g = self.clone();
        for r in &mut g.runs {
            for x in r.rows.iter_mut().filter(|x| x.strut_steps > 0) {
                for v in [
                    &mut x.sigma_x,
                    &mut x.sigma_y,
                    &mut x.lw_xx,
                    &mut x.lw_yy,
                    &mut x.lw_xy,
                    &mut x.lw_yx,
                    &mut x.sigma_x_raw,
                    &mut x.sigma_y_raw,
                    &mut x.z,
                    &mut x.z_wall,
                    &mut x.fabric,
                    &mut x.fabric_dev,
                    &mut x.fabric_xy,
                ] {
                    *v = f64::NAN;
                }
            }
        }
        g
    }

    /// Ensemble mean and SE at each phase of per-run curves.
    pub fn ensemble(curves: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
        let m = curves.first().map_or(0, |c| c.len());
        (0..m)
            .map(|ph| mean_se(&curves.iter().map(|c| c[ph]).collect::<Vec<_>>()))
            .unzip()
    }

    /// Phase (t/T in [0, 1)) of the block centres.
    pub fn phases(&self) -> Vec<f64> {
        (0..self.m)
            .map(|m| (m as f64 + 0.5) / self.m as f64)
            .collect()
    }
}

/// Load every run of the configuration from `dir` (all must be finished).
pub fn load(cfg: &Config, dir: &Path) -> Result<Vec<Group>> {
    let specs = cfg.run_list();
    let missing: Vec<String> = specs
        .iter()
        .filter(|s| !run_done(dir, s))
        .map(|s| s.id())
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} of {} runs missing in {} (first: {})",
            missing.len(),
            specs.len(),
            dir.display(),
            missing[0]
        );
    }
    let mut groups = Vec::new();
    for &nu in &cfg.nus {
        let settings = cfg.knead_settings(nu)?;
        let period = settings.signal.period();
        let h = settings.dt();
        let block = cfg.every as f64 * h;
        let m = settings.steps_per_period / cfg.every;
        for prep in Prep::ALL {
            let mut runs = Vec::new();
            for spec in specs.iter().filter(|s| s.nu == nu && s.prep == prep) {
                runs.push(load_run(dir, spec, block)?);
            }
            let (n0, j0) = (runs[0].rows.len(), runs[0].j0);
            if let Some(r) = runs.iter().find(|r| r.rows.len() != n0 || r.j0 != j0) {
                bail!(
                    "run {} has a different time grid than run {}",
                    r.record.id,
                    runs[0].record.id
                );
            }
            let window = {
                let w = (0.05 * m as f64).round().max(1.0) as usize;
                if w.is_multiple_of(2) { w + 1 } else { w }
            };
            groups.push(Group {
                nu,
                prep,
                runs,
                m,
                period,
                block,
                window,
            });
        }
    }
    Ok(groups)
}

fn load_run(dir: &Path, spec: &RunSpec, block: f64) -> Result<RunData> {
    let d = dir.join("runs").join(spec.id());
    let read = |f: &str| -> Result<Vec<SampleRow>> {
        let p = d.join(f);
        let s =
            std::fs::read_to_string(&p).with_context(|| format!("{}: cannot read", p.display()))?;
        parse_series(&s).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))
    };
    let rt = std::fs::read_to_string(d.join("run.toml"))
        .with_context(|| format!("{}/run.toml: cannot read", d.display()))?;
    let record: RunRecord =
        toml::from_str(&rt).with_context(|| format!("{}/run.toml: malformed", d.display()))?;
    let rows = read("series.csv")?;
    let compaction = read("compaction.csv")?;
    if rows.is_empty() {
        bail!("{}/series.csv has no rows", d.display());
    }
    let r0 = &rows[0];
    // Block index from the end of the first block.
    let t_end = r0.t + 0.5 * r0.steps as f64 * (block / spec_every(&rows));
    let j0 = (t_end / block).round() as i64 - 1;
    Ok(RunData {
        record,
        rows,
        compaction,
        j0,
    })
}

/// Steps of a full block (the most frequent block length).
fn spec_every(rows: &[SampleRow]) -> f64 {
    rows.iter().map(|r| r.steps).max().unwrap_or(1) as f64
}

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

fn yes_no(h: Option<bool>) -> &'static str {
    match h {
        Some(true) => "**holds**",
        Some(false) => "**does not hold**",
        None => "not computable",
    }
}

fn z_summary(z: &[f64]) -> (f64, f64) {
    if z.iter().any(|x| !x.is_finite()) {
        return (f64::NAN, f64::NAN);
    }
    let f = z.iter().filter(|&&x| x <= 2.0).count() as f64 / z.len().max(1) as f64;
    (f, z.iter().copied().fold(0.0, f64::max))
}

/// Periodic linear interpolation of a pattern given at phases (k + 0.5)/M onto 100 points.
fn resample(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    (0..100)
        .map(|i| {
            let x = (i as f64 + 0.5) / 100.0 * m as f64 - 0.5;
            let k = x.floor();
            let f = x - k;
            let a = (k as i64).rem_euclid(m as i64) as usize;
            let b = (a + 1) % m;
            p[a] * (1.0 - f) + p[b] * f
        })
        .collect()
}

fn fmt_nu(nu: f64) -> String {
    format!("{nu:.2}")
}

/// Write curves, figures and summary.md for the finished experiment in `dir`; returns the
/// verdicts.
pub fn analyze(cfg: &Config, dir: &Path) -> Result<Vec<Verdict>> {
    let groups = load(cfg, dir)?;
    let curves_dir = dir.join("curves");
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&curves_dir)?;
    std::fs::create_dir_all(&fig_dir)?;
    let mut md = String::new();
    let mut verdicts = Vec::new();
    let _ = writeln!(md, "# Kneading experiment: preset `{}`\n", cfg.preset);
    write_config(&mut md, cfg, &groups);

    // ---- time curves and compaction curves ----
    for g in &groups {
        let tag = format!("{}_nu{}", g.prep, fmt_nu(g.nu));
        let mut csv = String::from("t,t_over_T,eps_x");
        for q in QUANTITIES {
            let _ = write!(csv, ",{q}_mean,{q}_se");
        }
        csv.push('\n');
        let ens: Vec<(Vec<f64>, Vec<f64>)> =
            QUANTITIES.iter().map(|q| time_ensemble(g, q)).collect();
        for (i, r) in g.runs[0].rows.iter().enumerate() {
            let _ = write!(csv, "{},{},{}", r.t, r.t_over_t, r.eps_x);
            for (m, s) in &ens {
                let _ = write!(csv, ",{},{}", m[i], s[i]);
            }
            csv.push('\n');
        }
        write_atomic(&curves_dir.join(format!("time_{tag}.csv")), csv.as_bytes())?;
        let comp = compaction_curve(g);
        let mut csv =
            String::from("t,t_over_T,nu,runs,sigma_x_mean,sigma_x_se,sigma_y_mean,sigma_y_se\n");
        for c in &comp {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{},{}",
                c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
            );
        }
        write_atomic(
            &curves_dir.join(format!("compaction_{tag}.csv")),
            csv.as_bytes(),
        )?;
        let mut csv = String::from(
            "phase,eps_x,sigma_x_mean,sigma_x_se,sigma_y_mean,sigma_y_se,z_mean,z_se,fabric_mean,fabric_se\n",
        );
        let pats: Vec<(Vec<f64>, Vec<f64>)> = ["sigma_x", "sigma_y", "z", "fabric"]
            .iter()
            .map(|q| Group::ensemble(&g.patterns(q)))
            .collect();
        let sig = cfg.signal(g.nu)?;
        for (m, ph) in g.phases().iter().enumerate() {
            let _ = write!(csv, "{ph},{}", sig.eps_x(ph * g.period));
            for (a, s) in &pats {
                let _ = write!(csv, ",{},{}", a[m], s[m]);
            }
            csv.push('\n');
        }
        write_atomic(
            &curves_dir.join(format!("period_{tag}.csv")),
            csv.as_bytes(),
        )?;
    }

    // ---- figures ----
    for &nu in &cfg.nus {
        let gs: Vec<&Group> = groups.iter().filter(|g| g.nu == nu).collect();
        let panels: Vec<Panel> = gs.iter().map(|g| fig3_panel(g)).collect();
        write_figure(
            &fig_dir.join(format!("fig3_nu{}", fmt_nu(nu))),
            &panels,
            (760, 460),
        )?;
        let shift: Vec<Panel> = gs.iter().map(|g| shift_panel(g)).collect();
        write_figure(
            &fig_dir.join(format!("shift_nu{}", fmt_nu(nu))),
            &shift,
            (560, 420),
        )?;
        for g in &gs {
            for (name, fig) in [
                (
                    "compacted",
                    if g.prep == Prep::Ballistic {
                        "fig2c"
                    } else {
                        "fig2d"
                    },
                ),
                (
                    "cycle1",
                    if g.prep == Prep::Ballistic {
                        "fig2e"
                    } else {
                        "fig2f"
                    },
                ),
            ] {
                for ext in ["svg", "png"] {
                    let src = dir
                        .join("runs")
                        .join(&g.runs[0].record.id)
                        .join(name)
                        .join(format!("snapshot.{ext}"));
                    let dst = fig_dir.join(format!("{fig}_{}_nu{}.{ext}", g.prep, fmt_nu(nu)));
                    std::fs::copy(&src, &dst)
                        .with_context(|| format!("cannot copy {}", src.display()))?;
                }
            }
            // The movie of run 0, when it was asked for (`--movie`).
            let movie = dir
                .join("runs")
                .join(&g.runs[0].record.id)
                .join(crate::views::MOVIE_NAME);
            if movie.is_file() {
                let dst = fig_dir.join(format!("movie_{}_nu{}.png", g.prep, fmt_nu(nu)));
                std::fs::copy(&movie, &dst)
                    .with_context(|| format!("cannot copy {}", movie.display()))?;
            }
        }
    }
    let panels: Vec<Panel> = cfg.nus.iter().map(|&nu| fig5_panel(&groups, nu)).collect();
    write_figure(&fig_dir.join("fig5"), &panels, (620, 460))?;

    // ---- verdicts ----
    let _ = writeln!(md, "## Verdicts\n");
    let _ = writeln!(
        md,
        "Computed from the period patterns (mean over periods 2..{} of each run, after the first period), \
         smoothed over {} blocks (5 % of the period); errors are standard errors across the {} runs per preparation. \
         Definitions: `src/experiment/analysis.rs` (module docs) and `notes/kneading.md`.\n",
        cfg.periods, groups[0].window, cfg.runs
    );
    for &nu in &cfg.nus {
        let b = groups
            .iter()
            .find(|g| g.nu == nu && g.prep == Prep::Ballistic)
            .expect("group");
        let d = groups
            .iter()
            .find(|g| g.nu == nu && g.prep == Prep::Dla)
            .expect("group");
        let v = verdict_a(b, d);
        verdicts.push(v.clone());
        let vb = verdict_b(b, d, &mut md, &curves_dir, "");
        verdicts.push(vb);
        verdicts.push(verdict_c(&[b, d]));
    }
    verdicts.push(verdict_d(cfg, &groups));
    let _ = writeln!(md, "\n| claim | statistic | verdict |\n|---|---|---|");
    for v in &verdicts {
        let _ = writeln!(
            md,
            "| {} | {} | {} |",
            v.claim,
            v.statistic,
            yes_no(v.holds)
        );
    }
    let _ = writeln!(md);
    write_struts(&mut md, cfg, &groups, &verdicts, &curves_dir)?;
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

fn write_config(md: &mut String, cfg: &Config, groups: &[Group]) {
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
         sigma r/F_c is reported at this I_c (with dt and tol, not the quasi-static limit: at nu = 0.63 the plateau study finds ten-fold finer dt or tol moving the period average by 10-33 %: notes/kneading.md section 2)",
        cfg.ic,
        crate::knead::physics::cohesion_of_ic(cfg.ic)
    );
    for g in groups.iter().filter(|g| g.prep == Prep::Ballistic) {
        let _ = writeln!(
            md,
            "- nu = {}: amplitude {} ({}), period T = {:.4}, {} steps per period (dt = {:.3e}), {} blocks of {} steps per period",
            g.nu,
            cfg.amplitude(g.nu).unwrap_or(f64::NAN),
            cfg.strain,
            g.period,
            g.m * cfg.every,
            g.block / cfg.every as f64,
            g.m,
            cfg.every
        );
    }
    let _ = writeln!(
        md,
        "- solver {} tol {:e} (max-norm exact-law residual), seed {}\n",
        cfg.solver, cfg.tol, cfg.seed
    );
}

/// Ensemble mean/SE over runs of the smoothed series of `q`.
fn time_ensemble(g: &Group, q: &str) -> (Vec<f64>, Vec<f64>) {
    let sm = g.smoothed(q);
    (0..sm[0].len())
        .map(|i| mean_se(&sm.iter().map(|s| s[i]).collect::<Vec<_>>()))
        .unzip()
}

/// Compaction curves aligned at their end (t relative to the kneading start t_0 of the
/// preparation), resampled on the block grid; rows `[t, t/T, ν, runs, σx, SE, σy, SE]`.
fn compaction_curve(g: &Group) -> Vec<[f64; 8]> {
    let t0 = g.runs[0].record.t_start;
    let tmax = g
        .runs
        .iter()
        .map(|r| r.record.compaction_time)
        .fold(0.0, f64::max);
    let nb = (tmax / g.block).ceil() as usize;
    let mut out = Vec::with_capacity(nb + 1);
    for b in (0..=nb).rev() {
        let t_rel = -(b as f64) * g.block;
        let mut sx = Vec::new();
        let mut sy = Vec::new();
        let mut nus = Vec::new();
        for r in &g.runs {
            if let Some((x, y, nu)) = interp_compaction(r, t_rel) {
                sx.push(x);
                sy.push(y);
                nus.push(nu);
            }
        }
        if sx.is_empty() {
            continue;
        }
        let (mx, ex) = mean_se(&sx);
        let (my, ey) = mean_se(&sy);
        let t = t0 + t_rel;
        out.push([
            t,
            t / g.period,
            mean_se(&nus).0,
            sx.len() as f64,
            mx,
            ex,
            my,
            ey,
        ]);
    }
    out
}

/// Smoothed compaction stresses and ν of one run at time `t_rel` (≤ 0) by linear
/// interpolation; None outside the run's compaction.
fn interp_compaction(r: &RunData, t_rel: f64) -> Option<(f64, f64, f64)> {
    let c = &r.compaction;
    if c.is_empty() || t_rel < c[0].t || t_rel > c[c.len() - 1].t + 1e-12 {
        if c.last().is_some_and(|l| t_rel > l.t && t_rel <= 0.0) {
            let l = c.last()?;
            return Some((l.sigma_x, l.sigma_y, r.record.nu));
        }
        return None;
    }
    let k = c.partition_point(|x| x.t <= t_rel).clamp(1, c.len() - 1);
    let (a, b) = (&c[k - 1], &c[k]);
    let f = if b.t > a.t {
        (t_rel - a.t) / (b.t - a.t)
    } else {
        0.0
    };
    let nu_of = |x: &SampleRow| r.record.nu * (r.rows[0].lx * r.rows[0].ly) / (x.lx * x.ly);
    Some((
        a.sigma_x + f * (b.sigma_x - a.sigma_x),
        a.sigma_y + f * (b.sigma_y - a.sigma_y),
        nu_of(a) + f * (nu_of(b) - nu_of(a)),
    ))
}

fn fig3_panel(g: &Group) -> Panel {
    let comp = compaction_curve(g);
    let mut curves = Vec::new();
    for (q, c, qi) in [("sigma_x", 0, 4), ("sigma_y", 1, 6)] {
        let (m, s) = time_ensemble(g, q);
        let mut x: Vec<f64> = comp.iter().map(|r| r[1]).collect();
        let mut y: Vec<f64> = comp.iter().map(|r| r[qi]).collect();
        let mut b: Vec<f64> = comp
            .iter()
            .map(|r| {
                if r[qi + 1].is_finite() {
                    r[qi + 1]
                } else {
                    0.0
                }
            })
            .collect();
        x.extend(g.runs[0].rows.iter().map(|r| r.t_over_t));
        y.extend(m);
        b.extend(s.iter().map(|v| if v.is_finite() { *v } else { 0.0 }));
        curves.push(Curve {
            label: q.to_string(),
            x,
            y,
            band: Some(b),
            color: PALETTE[c],
            dashed: false,
        });
    }
    let mut vlines = vec![0.0];
    if g.prep == Prep::Dla {
        vlines.push(-0.25);
    }
    Panel {
        title: format!(
            "{}, nu = {} (mean of {} runs)",
            g.prep.label(),
            g.nu,
            g.runs.len()
        ),
        x_label: "t / T".into(),
        y_label: "sigma r / F_c".into(),
        curves,
        vlines,
    }
}

fn fig5_panel(groups: &[Group], nu: f64) -> Panel {
    let mut curves = Vec::new();
    for g in groups.iter().filter(|g| g.nu == nu) {
        for (q, c) in [("sigma_x", 0), ("sigma_y", 1)] {
            let (m, s) = Group::ensemble(&g.patterns(q));
            curves.push(Curve {
                label: format!("{q}, {}", g.prep),
                x: g.phases(),
                y: m,
                band: Some(
                    s.iter()
                        .map(|v| if v.is_finite() { *v } else { 0.0 })
                        .collect(),
                ),
                color: PALETTE[c],
                dashed: g.prep == Prep::Dla,
            });
        }
    }
    Panel {
        title: format!("one period after the transient, nu = {nu}"),
        x_label: "t / T (mod 1)".into(),
        y_label: "sigma r / F_c".into(),
        curves,
        vlines: vec![0.5],
    }
}

fn shift_panel(g: &Group) -> Panel {
    let (sy, ey) = Group::ensemble(&g.patterns("sigma_y"));
    let (sx, ex) = Group::ensemble(&g.patterns("sigma_x"));
    let m = g.m;
    let sh = |v: &[f64]| (0..m).map(|i| v[(i + m / 2) % m]).collect::<Vec<_>>();
    let z = |v: &[f64]| {
        v.iter()
            .map(|x| if x.is_finite() { *x } else { 0.0 })
            .collect::<Vec<_>>()
    };
    Panel {
        title: format!("{}, nu = {}", g.prep, g.nu),
        x_label: "t / T (mod 1)".into(),
        y_label: "sigma r / F_c".into(),
        curves: vec![
            Curve {
                label: "sigma_y(t)".into(),
                x: g.phases(),
                y: sy,
                band: Some(z(&ey)),
                color: PALETTE[1],
                dashed: false,
            },
            Curve {
                label: "sigma_x(t + T/2)".into(),
                x: g.phases(),
                y: sh(&sx),
                band: Some(z(&sh(&ex))),
                color: PALETTE[0],
                dashed: true,
            },
        ],
        vlines: vec![],
    }
}

fn verdict_a(b: &Group, d: &Group) -> Verdict {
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
fn verdict_b(b: &Group, d: &Group, md: &mut String, curves_dir: &Path, suffix: &str) -> Verdict {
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

fn verdict_c(gs: &[&Group]) -> Verdict {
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

fn verdict_d(cfg: &Config, groups: &[Group]) -> Verdict {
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
fn all_verdicts(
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

/// The strut-step section: counts per preparation, and the verdicts without the samples that
/// contain strut steps (module docs).
fn write_struts(
    md: &mut String,
    cfg: &Config,
    groups: &[Group],
    all: &[Verdict],
    curves_dir: &Path,
) -> Result<()> {
    let _ = writeln!(
        md,
        "## Strut steps
"
    );
    let _ = writeln!(
        md,
        "A strut step is a step where a wall contact carries more than {} F_c, i.e. its membrane indentation (wall stiffness {:e} F_c/r) exceeds a tenth of the cohesive range: its stress is set by the wall compliance, not by the rigid discs (notes/decisions/0003-strut-steps.md). Rule: the samples (blocks of {} steps) containing one are removed from the statistics below.
",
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
        cfg.every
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
    let without = all_verdicts(cfg, &filtered, &mut scratch, curves_dir, "_without_struts");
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
            a.statistic,
            yes_no(a.holds),
            b.statistic,
            yes_no(b.holds)
        );
    }
    let _ = writeln!(md);
    Ok(())
}

fn write_numbers(md: &mut String, cfg: &Config, groups: &[Group]) -> Result<()> {
    let _ = writeln!(md, "## Numbers\n");
    let _ = writeln!(
        md,
        "| nu | prep | mean sigma_x r/F_c | max | min | mean z | mean fabric a | max LW-wall rel. diff | max area err | non-converged steps | max residual |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for g in groups {
        let (p, _) = Group::ensemble(&g.patterns("sigma_x"));
        let (z, _) = Group::ensemble(&g.patterns("z"));
        let (fa, _) = Group::ensemble(&g.patterns("fabric"));
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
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
        let _ = writeln!(
            md,
            "| {} | {} | {:.4} | {:.4} | {:.4} | {:.3} | {:.3} | {:.2e} | {:.1e} | {} of {} | {:.2e} |",
            g.nu,
            g.prep,
            mean(&p),
            p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            p.iter().copied().fold(f64::INFINITY, f64::min),
            mean(&z),
            mean(&fa),
            lw_diff,
            area,
            nonconv,
            steps,
            res
        );
    }
    let _ = writeln!(md);
    let _ = cfg;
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
        "\nTotal CPU time of the runs: {:.1} s preparation+compaction, {:.1} s kneading ({} runs).",
        tp,
        tk,
        cfg.run_list().len()
    );
    write_atomic(&dir.join("timing.md"), md.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::knead::observe::COLUMNS;

    /// One run of `n` samples with σ_x = 1, except sample `spike` (σ_x = 100, 3 strut steps).
    fn group(n: usize, spike: usize) -> Group {
        let mut csv = COLUMNS.join(",") + "\n";
        for i in 0..n {
            let (sx, struts) = if i == spike { (100.0, 3) } else { (1.0, 0) };
            let mut row: Vec<String> = COLUMNS.iter().map(|_| "0".to_string()).collect();
            row[6] = sx.to_string();
            row[22] = "converged".into();
            row[32] = struts.to_string();
            csv += &(row.join(",") + "\n");
        }
        let rows = parse_series(&csv).unwrap();
        let record: RunRecord = toml::from_str(
            "id = 'r'\nindex = 0\nprep = 'ballistic'\nnu = 0.42\nk = 1\nseed = 1\n\
             nu_initial = 0.4\ncompaction_time = 0.0\ncompaction_steps = 0\nt_start = 0.0\n\
             knead_steps = 0\niterations = 0\nnonconverged = 0\nprepare_s = 0.0\nknead_s = 0.0\n",
        )
        .unwrap();
        Group {
            nu: 0.42,
            prep: Prep::Ballistic,
            runs: vec![RunData {
                record,
                rows,
                compaction: vec![],
                j0: 0,
            }],
            m: 4,
            period: 1.0,
            block: 0.25,
            window: 1,
        }
    }

    #[test]
    fn strut_samples_are_counted_and_removed_from_the_statistics() {
        let g = group(12, 6);
        assert_eq!(g.strut_counts(), (3, 1));
        // With the spike, phase 2 of the pattern (mean of periods 1 and 2) carries it; without it, every
        // phase is 1 (the removed sample is missing, not zero).
        let with = g.patterns("sigma_x");
        assert_eq!(with[0][2], 50.5);
        let without = g.without_struts();
        assert_eq!(without.strut_counts(), (3, 1));
        assert!(without.patterns("sigma_x")[0].iter().all(|&v| v == 1.0));
        assert_eq!(without.runs[0].rows.len(), 12);
    }
}
