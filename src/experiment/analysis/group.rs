//! The runs of one (ν, preparation) on a common block grid, and the per-run curves and period
//! patterns the curves, figures and verdicts are computed from.
//!
//! - **Grid.** A sample row is the mean over a block of K steps; block `j` covers
//!   `[jKh, (j+1)Kh)`. With `M = S/K` blocks per period, block `j` is phase `m = j mod M` of period
//!   `p = ⌊j/M⌋` (p = −1 is the DLA's quarter period before t = 0).
//! - **Smoothing.** Each run's series is smoothed by a centred running mean over
//!   `w = max(1, round(0.05 M))` blocks (odd; 5 % of the period, paper), truncated at the ends
//!   (`stats.rs`; `w` is set when loading, `load.rs`).
//! - **Ensemble.** At each time, mean over the R runs and standard error `SE = s/√R` (s the
//!   sample standard deviation; undefined for R = 1).
//! - **Period pattern.** Per run, the mean over the periods p = 1..P−1 (after the first period,
//!   the transient) at each phase; then mean and SE over runs. Runs are independent, periods of
//!   one run are not, so errors come from the spread across runs.
//! - **Strut steps** (`notes/decisions/0003-strut-steps.md`): a step where a wall contact carries
//!   more than the strut force (its membrane indentation exceeds a tenth of the cohesive range)
//!   is counted per preparation, and every statistic is given twice: over all samples, and with
//!   the samples (blocks of K steps) that contain a strut step removed
//!   ([`Group::without_struts`]). Removed samples are missing values: the running mean, the
//!   period pattern and the ensemble mean are taken over the samples present (a phase with no
//!   sample left in any run is missing too). Without strut steps both versions are identical.

use super::stats::{mean_se, smooth};
use crate::experiment::{Prep, RunRecord};
use crate::knead::observe::SampleRow;

/// Quantities averaged and written in the time curves.
pub(super) const QUANTITIES: [&str; 8] = [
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

impl RunData {
    /// Largest disc–disc overlap (units of r) over the compaction and kneading samples.
    pub fn max_overlap(&self) -> f64 {
        self.compaction
            .iter()
            .chain(&self.rows)
            .map(|x| x.disc_overlap)
            .fold(0.0, f64::max)
    }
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
        let Some(n) = self.runs.first().map(|r| r.rows.len()).filter(|&n| n > 0) else {
            return 0;
        };
        let last = self.period_phase(n - 1);
        if last.1 == self.m - 1 {
            (last.0 + 1).max(0) as usize
        } else {
            last.0.max(0) as usize
        }
    }

    /// The group cut after its first `periods` periods p = 0..periods−1 (the DLA's lead-in
    /// p = −1 kept): what a shorter run from the same state has. The smoothing at the cut is
    /// then truncated as it is at a series' end, as in the shorter run.
    pub fn truncated(&self, periods: usize) -> Group {
        let mut g = self.clone();
        let end = periods as i64 * self.m as i64;
        for r in &mut g.runs {
            let keep = (end - r.j0).clamp(0, r.rows.len() as i64) as usize;
            r.rows.truncate(keep);
        }
        g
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

    /// The group restricted to its valid runs (largest overlap ≤ `budget`, module docs) and
    /// the runs left out, as (id, largest overlap). The group may be left with no run: callers
    /// check `runs.len()` before any statistic.
    pub fn valid(&self, budget: f64) -> (Group, Vec<(String, f64)>) {
        let mut g = self.clone();
        let mut out = Vec::new();
        g.runs.retain(|r| {
            let ov = r.max_overlap();
            // NaN overlap (unreadable) counts as invalid too.
            let ok = ov <= budget;
            if !ok {
                out.push((r.record.id.clone(), ov));
            }
            ok
        });
        (g, out)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::knead::observe::{COLUMNS, parse_series};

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

    #[test]
    fn a_group_cut_after_its_first_periods_keeps_whole_periods_and_the_lead_in() {
        // 12 samples, 4 per period: periods 0, 1, 2.
        let g = group(12, 9);
        assert_eq!(g.periods(), 3);
        let t = g.truncated(2);
        assert_eq!(t.periods(), 2);
        assert_eq!(t.runs[0].rows.len(), 8);
        // The spike (sample 9, period 2) is cut away.
        assert!(t.patterns("sigma_x")[0].iter().all(|&v| v == 1.0));
        // A DLA-like lead-in (first block at j0 = -1, phase 3 of period -1) stays.
        let mut d = group(13, 99);
        d.runs[0].j0 = -1;
        let t = d.truncated(2);
        assert_eq!(t.runs[0].rows.len(), 9);
        assert_eq!(t.periods(), 2);
        // Cutting at or beyond the length changes nothing.
        assert_eq!(g.truncated(5).runs[0].rows.len(), 12);
    }

    #[test]
    fn a_run_over_the_overlap_budget_is_left_out() {
        let mut g = group(12, 99);
        let mut second = g.runs[0].clone();
        second.record.id = "r2".into();
        // Run 0 overlaps by 2e-3 r in one compaction sample only, run 1 by 5e-4 r in kneading.
        let mut comp = g.runs[0].rows[0].clone();
        comp.disc_overlap = 2e-3;
        g.runs[0].compaction = vec![comp];
        second.rows[5].disc_overlap = 5e-4;
        g.runs.push(second);
        assert_eq!(g.runs[0].max_overlap(), 2e-3);
        let (v, out) = g.valid(1e-3);
        assert_eq!(v.runs.len(), 1);
        assert_eq!(v.runs[0].record.id, "r2");
        assert_eq!(out, vec![("r".to_string(), 2e-3)]);
        // At the budget itself a run is valid.
        assert_eq!(g.valid(2e-3).0.runs.len(), 2);
        assert_eq!(g.valid(1e-4).0.runs.len(), 0);
    }
}
