//! Work–precision figure: wall time against achieved residual, one curve per solver variant.
//!
//! For each variant and requested tolerance, the point is (median over problems of the achieved
//! residual, median over problems of the median solve time); the cross through it spans the
//! inter-quartile range over problems in both coordinates. Log–log axes; residuals below 1e-16
//! are drawn at 1e-16. Written as SVG and PNG (plotters).

use super::error::CompareError;
use super::{Row, median, quantile};
use crate::plot::DrawError;
use crate::plot::stress::PALETTE;
use plotters::prelude::*;
use std::path::Path;

/// One curve: label and points (x median, x q25, x q75, y median, y q25, y q75).
#[derive(Clone, Debug, PartialEq)]
pub struct WpCurve {
    /// Legend.
    pub label: String,
    /// Points.
    pub points: Vec<[f64; 6]>,
}

const FLOOR: f64 = 1e-16;

/// Curves of `rows` for the residual picked by `x` (e.g. `|r| r.residual_exact`), grouped by
/// solver label in first-appearance order, points in first-appearance order of the tolerance.
pub fn curves(rows: &[Row], x: fn(&Row) -> f64) -> Vec<WpCurve> {
    let mut labels: Vec<String> = Vec::new();
    for r in rows {
        if !labels.contains(&r.solver) {
            labels.push(r.solver.clone());
        }
    }
    labels
        .into_iter()
        .map(|l| {
            let mut tols: Vec<f64> = Vec::new();
            for r in rows.iter().filter(|r| r.solver == l) {
                if !tols.contains(&r.tol) {
                    tols.push(r.tol);
                }
            }
            let points = tols
                .iter()
                .filter_map(|&t| {
                    let g: Vec<&Row> = rows
                        .iter()
                        .filter(|r| r.solver == l && r.tol == t && r.time_s.is_finite())
                        .collect();
                    if g.is_empty() {
                        return None;
                    }
                    let xs: Vec<f64> = g.iter().map(|r| x(r).max(FLOOR)).collect();
                    let ys: Vec<f64> = g.iter().map(|r| r.time_s).collect();
                    Some([
                        median(&xs),
                        quantile(&xs, 0.25),
                        quantile(&xs, 0.75),
                        median(&ys),
                        quantile(&ys, 0.25),
                        quantile(&ys, 0.75),
                    ])
                })
                .filter(|p| p.iter().all(|v| v.is_finite()))
                .collect();
            WpCurve { label: l, points }
        })
        .filter(|c| !c.points.is_empty())
        .collect()
}

fn colour(k: usize) -> RGBColor {
    let extra = [(0, 150, 170), (170, 0, 120), (120, 120, 0), (0, 0, 0)];
    let c = if k < PALETTE.len() {
        PALETTE[k]
    } else {
        extra[(k - PALETTE.len()) % extra.len()]
    };
    RGBColor(c.0, c.1, c.2)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    cs: &[WpCurve],
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for c in cs {
        for p in &c.points {
            x0 = x0.min(p[1]);
            x1 = x1.max(p[2]);
            y0 = y0.min(p[4]);
            y1 = y1.max(p[5]);
        }
    }
    let (x0, x1) = (x0 / 3.0, x1 * 3.0);
    let (y0, y1) = (y0 / 2.0, y1 * 2.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    for (k, c) in cs.iter().enumerate() {
        let col = colour(k);
        let style = ShapeStyle {
            color: col.to_rgba(),
            filled: true,
            stroke_width: 2,
        };
        chart
            .draw_series(LineSeries::new(
                c.points.iter().map(|p| (p[0], p[3])),
                style,
            ))?
            .label(c.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        chart.draw_series(c.points.iter().map(|p| Circle::new((p[0], p[3]), 3, style)))?;
        let thin = ShapeStyle {
            color: col.mix(0.6),
            filled: false,
            stroke_width: 1,
        };
        for p in &c.points {
            chart.draw_series(LineSeries::new(vec![(p[0], p[4]), (p[0], p[5])], thin))?;
            chart.draw_series(LineSeries::new(vec![(p[1], p[3]), (p[2], p[3])], thin))?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()?;
    Ok(root.present()?)
}

/// Write `stem.svg` and `stem.png`.
pub fn write(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    cs: &[WpCurve],
) -> Result<(), CompareError> {
    if cs.is_empty() {
        return Err(CompareError::NoPoints {
            stem: stem.to_path_buf(),
        });
    }
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    draw(
        SVGBackend::new(&svg, (900, 600)).into_drawing_area(),
        title,
        x_label,
        y_label,
        cs,
    )
    .map_err(|message| CompareError::Plot {
        path: svg.clone(),
        message,
    })?;
    draw(
        BitMapBackend::new(&png, (900, 600)).into_drawing_area(),
        title,
        x_label,
        y_label,
        cs,
    )
    .map_err(|message| CompareError::Plot {
        path: png.clone(),
        message,
    })?;
    Ok(())
}
