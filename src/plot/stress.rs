//! # Line charts of stresses against time (the paper's Figs. 3 and 5)
//!
//! A figure is a row of [`Panel`]s; each panel holds [`Curve`]s (solid or dashed lines,
//! optionally with an error band `y ± band`, drawn as a translucent polygon) and vertical
//! marker lines (e.g. t = 0, the start of constant-volume kneading). [`write_figure`] writes the
//! same figure as SVG and PNG (plotters, sans-serif font).

use super::{DrawError, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One line.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Legend label (no legend entry if empty).
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// Half-width of an error band around `y` (same length), if any.
    pub band: Option<Vec<f64>>,
    /// Colour (RGB).
    pub color: (u8, u8, u8),
    /// Dashed instead of solid.
    pub dashed: bool,
}

/// One panel.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The curves.
    pub curves: Vec<Curve>,
    /// Vertical dotted lines at these x.
    pub vlines: Vec<f64>,
}

/// Colours for curves: σ_x blue, σ_y red, then others.
pub const PALETTE: [(u8, u8, u8); 6] = [
    (31, 90, 180),
    (200, 50, 40),
    (30, 140, 60),
    (120, 60, 160),
    (220, 140, 20),
    (90, 90, 90),
];

/// `(min, max)` of one axis.
type Span = (f64, f64);

fn range_of(panel: &Panel) -> Result<(Span, Span), PlotError> {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for c in &panel.curves {
        if c.x.len() != c.y.len() || c.band.as_ref().is_some_and(|b| b.len() != c.y.len()) {
            return Err(PlotError::Input(format!(
                "curve '{}': x, y, band lengths differ",
                c.label
            )));
        }
        for (k, (&x, &y)) in c.x.iter().zip(&c.y).enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            let b = c
                .band
                .as_ref()
                .map_or(0.0, |b| if b[k].is_finite() { b[k] } else { 0.0 });
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y - b);
            y1 = y1.max(y + b);
        }
    }
    if !(x0.is_finite() && y0.is_finite()) {
        return Err(PlotError::Input(format!(
            "panel '{}' has no finite points",
            panel.title
        )));
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = if y1 > y0 { 0.05 * (y1 - y0) } else { 1.0 };
    Ok(((x0, x1), (y0 - pad, y1 + pad)))
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawError> {
    let ((x0, x1), (y0, y1)) = range_of(panel)?;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()?;
    for &v in &panel.vlines {
        chart.draw_series(DashedLineSeries::new(
            vec![(v, y0), (v, y1)],
            4,
            4,
            BLACK.mix(0.5).stroke_width(1),
        ))?;
    }
    for c in &panel.curves {
        let col = RGBColor(c.color.0, c.color.1, c.color.2);
        if let Some(b) = &c.band {
            let mut poly: Vec<(f64, f64)> = Vec::with_capacity(2 * c.x.len());
            for k in 0..c.x.len() {
                poly.push((c.x[k], c.y[k] + b[k]));
            }
            for k in (0..c.x.len()).rev() {
                poly.push((c.x[k], c.y[k] - b[k]));
            }
            chart.draw_series(std::iter::once(Polygon::new(poly, col.mix(0.18).filled())))?;
        }
        let pts: Vec<(f64, f64)> =
            c.x.iter()
                .copied()
                .zip(c.y.iter().copied())
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
        let style = col.stroke_width(2);
        let series = if c.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 7, 5, style))?
        } else {
            chart.draw_series(LineSeries::new(pts, style))?
        };
        if !c.label.is_empty() {
            // Two segments, contiguous for a solid line, with a gap for a dashed one.
            let gap = if c.dashed { (7, 13) } else { (10, 10) };
            series.label(c.label.as_str()).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (gap.0, 0)], style)
                    + PathElement::new(vec![(gap.1, 0), (20, 0)], style)
            });
        }
    }
    if panel.curves.iter().any(|c| !c.label.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

fn draw_all<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    panels: &[Panel],
) -> Result<(), DrawError> {
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, panels.len()));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p)?;
    }
    Ok(root.present()?)
}

/// Write `stem.svg` and `stem.png` with the panels side by side (each `panel_px` wide).
pub fn write_figure(stem: &Path, panels: &[Panel], panel_px: (u32, u32)) -> Result<(), PlotError> {
    if panels.is_empty() {
        return Err(PlotError::Input("no panels".into()));
    }
    for p in panels {
        range_of(p)?;
    }
    let size = (panel_px.0 * panels.len() as u32, panel_px.1);
    // Append (not replace) the extension: stems like `fig3_nu0.42` contain dots.
    let svg = std::path::PathBuf::from(format!("{}.svg", stem.display()));
    let png = std::path::PathBuf::from(format!("{}.png", stem.display()));
    draw_all(SVGBackend::new(&svg, size).into_drawing_area(), panels)
        .map_err(|e| PlotError::Io(svg.display().to_string(), e.to_string()))?;
    draw_all(BitMapBackend::new(&png, size).into_drawing_area(), panels)
        .map_err(|e| PlotError::Io(png.display().to_string(), e.to_string()))?;
    Ok(())
}
