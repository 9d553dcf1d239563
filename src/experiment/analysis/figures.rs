//! The figures `figures/*.{svg,png}`: Fig. 3 (σ_x, σ_y vs t/T incl. compaction, mean over runs
//! with SE band), Fig. 5 (one period after the transient, both preparations), the shift figure of
//! claim (c) (σ_y(t) with σ_x(t + T/2)), and copies of run 0's snapshots (Fig. 2 c–f) and movie.
//!
//! Bands are ±SE; where the SE is not finite (one run), the band is drawn with zero width.

use super::curves::{compaction_curve, time_ensemble};
use super::fmt_nu;
use super::group::Group;
use crate::experiment::error::{ExperimentError, Result};
use crate::experiment::{Config, Prep};
use crate::plot::stress::{Curve, PALETTE, Panel, write_figure};
use std::path::Path;

/// Write every figure of the experiment in `dir` to `fig_dir`.
pub(super) fn write_figures(
    cfg: &Config,
    dir: &Path,
    groups: &[Group],
    fig_dir: &Path,
) -> Result<()> {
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
                    if !src.is_file() {
                        // A run record keeps the PNG snapshots of run 0 only (`aggregate --records`).
                        eprintln!(
                            "kneader: no {fig}_{}_nu{}.{ext}: {} has no {name}/snapshot.{ext} (a run record keeps run 0's PNGs only)",
                            g.prep,
                            fmt_nu(nu),
                            g.runs[0].record.id
                        );
                        continue;
                    }
                    std::fs::copy(&src, &dst).map_err(|source| ExperimentError::Copy {
                        path: src.clone(),
                        source,
                    })?;
                }
            }
            // The movie of run 0, when it was asked for (`--movie`).
            let movie = dir
                .join("runs")
                .join(&g.runs[0].record.id)
                .join(crate::views::MOVIE_NAME);
            if movie.is_file() {
                let dst = fig_dir.join(format!("movie_{}_nu{}.png", g.prep, fmt_nu(nu)));
                std::fs::copy(&movie, &dst).map_err(|source| ExperimentError::Copy {
                    path: movie.clone(),
                    source,
                })?;
            }
        }
    }
    let panels: Vec<Panel> = cfg.nus.iter().map(|&nu| fig5_panel(groups, nu)).collect();
    write_figure(&fig_dir.join("fig5"), &panels, (620, 460))?;
    Ok(())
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
