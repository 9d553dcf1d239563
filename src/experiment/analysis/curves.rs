//! The curve files `curves/{time,compaction,period}_<prep>_nu<ν>.csv` and the curves they share
//! with the figures (the transient tables `curves/transient_nu<ν>*.csv` are written by verdict
//! (b), `verdict.rs`).
//!
//! - **Time curves**: at each sample of the kneading series, ensemble mean and SE over runs of
//!   the smoothed series of every quantity in [`QUANTITIES`].
//! - **Compaction curves**: each run's compaction is aligned at its end (t relative to the
//!   kneading start t_0 of the preparation) and sampled on the block grid
//!   `t_rel = −b K h`, b = ⌈max compaction time / K h⌉ … 0, by linear interpolation of σ_x, σ_y
//!   and `ν(t) = ν · (L_x L_y at kneading start) / (L_x L_y)(t)`; a run whose compaction ended
//!   before `t_rel` (≤ 0) contributes its last stresses and its final ν, a run whose compaction
//!   started after `t_rel` none; mean and SE over the runs present.
//! - **Period curves**: ensemble mean and SE of the period patterns of σ_x, σ_y, z and the fabric
//!   at the block centres, with the imposed strain ε_x at that phase.

use super::fmt_nu;
use super::group::{Group, QUANTITIES, RunData};
use super::stats::mean_se;
use crate::experiment::Config;
use crate::experiment::error::Result;
use crate::knead::observe::SampleRow;
use crate::output::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// Write the time, compaction and period curves of every group to `curves_dir`.
pub(super) fn write_curves(cfg: &Config, groups: &[Group], curves_dir: &Path) -> Result<()> {
    for g in groups {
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
    Ok(())
}

/// Ensemble mean/SE over runs of the smoothed series of `q`.
pub(super) fn time_ensemble(g: &Group, q: &str) -> (Vec<f64>, Vec<f64>) {
    let sm = g.smoothed(q);
    (0..sm[0].len())
        .map(|i| mean_se(&sm.iter().map(|s| s[i]).collect::<Vec<_>>()))
        .unzip()
}

/// Compaction curves aligned at their end (t relative to the kneading start t_0 of the
/// preparation), resampled on the block grid; rows `[t, t/T, ν, runs, σx, SE, σy, SE]`.
pub(super) fn compaction_curve(g: &Group) -> Vec<[f64; 8]> {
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
