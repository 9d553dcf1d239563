//! Work–precision figure: wall time against achieved residual, one curve per solver variant.
//!
//! For each variant and requested tolerance, the point is (median over problems of the achieved
//! residual, median over problems of the median solve time); the cross through it spans the
//! inter-quartile range over problems in both coordinates. Log–log axes; residuals below 1e-16
//! are drawn at 1e-16. Each curve has its own colour *and* marker (twelve colours, seven
//! markers: no two curves share both before the 84th), and the legend stands to the right of
//! the axes, outside the data. Written as SVG and PNG (plotters).

use super::error::CompareError;
use super::{Row, median, quantile};
use crate::plot::DrawError;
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

/// Twelve colours, distinct on white (Tableau 10, black, dark teal).
const COLOURS: [(u8, u8, u8); 12] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
    (0, 0, 0),
    (0, 90, 90),
];

/// Markers (filled circle, square, triangle, diamond, open circle, cross, open square).
const MARKERS: usize = 7;

fn colour(k: usize) -> RGBColor {
    let c = COLOURS[k % COLOURS.len()];
    RGBColor(c.0, c.1, c.2)
}

/// Draw marker `k` (of [`MARKERS`]) centred at `at` on `area`.
fn marker<DB, CT>(
    area: &DrawingArea<DB, CT>,
    at: CT::From,
    k: usize,
    col: RGBColor,
) -> Result<(), DrawError>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    CT: plotters::coord::CoordTranslate,
{
    let fill = col.filled();
    let line = col.stroke_width(2);
    let e = EmptyElement::at(at);
    match k % MARKERS {
        0 => area.draw(&(e + Circle::new((0, 0), 4, fill)))?,
        1 => area.draw(&(e + Rectangle::new([(-4, -4), (4, 4)], fill)))?,
        2 => area.draw(&(e + TriangleMarker::new((0, 0), 6, fill)))?,
        3 => area.draw(&(e + Polygon::new(vec![(0, -6), (6, 0), (0, 6), (-6, 0)], fill)))?,
        4 => area.draw(&(e + Circle::new((0, 0), 4, line)))?,
        5 => area.draw(&(e + Cross::new((0, 0), 5, line)))?,
        _ => area.draw(&(e + Rectangle::new([(-4, -4), (4, 4)], line)))?,
    }
    Ok(())
}

/// Width of the legend column for `cs` (pixels, 13 px font).
fn legend_width(cs: &[WpCurve]) -> u32 {
    let chars = cs
        .iter()
        .map(|c| c.label.chars().count())
        .max()
        .unwrap_or(0);
    60 + 8 * chars as u32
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
    let root = root.titled(title, ("sans-serif", 18))?;
    let (w, _) = root.dim_in_pixel();
    let (plot_area, legend_area) = root.split_horizontally(w.saturating_sub(legend_width(cs)));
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
    let mut chart = ChartBuilder::on(&plot_area)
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
        let thin = ShapeStyle {
            color: col.mix(0.5),
            filled: false,
            stroke_width: 1,
        };
        for p in &c.points {
            chart.draw_series(LineSeries::new(vec![(p[0], p[4]), (p[0], p[5])], thin))?;
            chart.draw_series(LineSeries::new(vec![(p[1], p[3]), (p[2], p[3])], thin))?;
        }
        chart.draw_series(LineSeries::new(
            c.points.iter().map(|p| (p[0], p[3])),
            col.stroke_width(2),
        ))?;
        for p in &c.points {
            marker(chart.plotting_area(), (p[0], p[3]), k, col)?;
        }
    }
    // The legend: its own column right of the axes, one row per curve (line, marker, name).
    let font = ("sans-serif", 13).into_font();
    for (k, c) in cs.iter().enumerate() {
        let col = colour(k);
        let y = 24 + 20 * k as i32;
        legend_area.draw(&PathElement::new(
            vec![(8, y), (40, y)],
            col.stroke_width(2),
        ))?;
        marker(&legend_area, (24, y), k, col)?;
        legend_area.draw(&Text::new(
            c.label.clone(),
            (48, y - 7),
            font.clone().color(&BLACK),
        ))?;
    }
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
        SVGBackend::new(&svg, (900 + legend_width(cs), 600)).into_drawing_area(),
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
        BitMapBackend::new(&png, (900 + legend_width(cs), 600)).into_drawing_area(),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_two_curves_share_colour_and_marker() {
        // Twelve curves (`--variants all` of nsgs,newton): twelve colours.
        let cols: Vec<RGBColor> = (0..12).map(colour).collect();
        for i in 0..12 {
            for j in 0..i {
                assert_ne!(cols[i], cols[j], "curves {i} and {j}");
            }
        }
        // The (colour, marker) pair repeats only after lcm(12, 7) = 84 curves.
        let pairs: Vec<(RGBColor, usize)> = (0..84).map(|k| (colour(k), k % MARKERS)).collect();
        for i in 0..84 {
            for j in 0..i {
                assert_ne!(pairs[i], pairs[j], "curves {i} and {j}");
            }
        }
    }
}
