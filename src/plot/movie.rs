//! # A movie of one kneading period (animated PNG)
//!
//! [`MovieRecorder`] keeps a [`Frame`] every `m` steps of a step window (one period after the
//! transient: `t ∈ [T, 2T]`, about [`FRAMES_PER_PERIOD`] frames); [`write_apng`] renders them
//! after the run, one picture per frame:
//!
//! - left: the discs and the force network ([`super::network`]) in a fixed view (the union of
//!   the boxes over the period, so the scale stays put while the box changes shape), with one
//!   force scale for all frames (the largest of the frames' own scales, so the moment of the
//!   strongest forces is drawn like a picture of its own and quiet moments show as hairlines),
//!   the legend beside it;
//! - right, the inset: the strain `ε_x` and the wall stresses `σ_x, σ_y` (σ r / F_c, block
//!   means of `series.csv`) against t/T **so far**, on axes fixed to the whole period.
//!
//! The file is an APNG (animated PNG, `png` crate; every browser plays it, viewers without
//! APNG support show the first frame), looped forever, with one 256-colour palette (NeuQuant,
//! `color_quant`) for all frames, written to a temporary name and renamed.

use super::network::Network;
use super::snapshot::{SnapshotOptions, decorate, raster};
use super::{DrawError, PlotError};
use crate::engine::world::World;
use crate::knead::frame::Frame;
use crate::prepare::{DiscInit, Rect};
use plotters::prelude::*;
use std::path::Path;

/// Frames per period aimed at.
pub const FRAMES_PER_PERIOD: usize = 100;
/// Display time of one frame (ms).
pub const FRAME_MS: u16 = 80;
/// Width of the inset column (px).
const INSET_W: u32 = 400;

/// Collects frames of a step window.
#[derive(Debug, Clone)]
pub struct MovieRecorder {
    first: i64,
    last: i64,
    every: i64,
    /// Frames recorded, in time order.
    pub frames: Vec<Frame>,
}

impl MovieRecorder {
    /// Record steps `first..=last` every `every` steps (`every ≥ 1`).
    pub fn new(first: i64, last: i64, every: usize) -> MovieRecorder {
        MovieRecorder {
            first,
            last,
            every: every.max(1) as i64,
            frames: Vec::new(),
        }
    }

    /// The recorder of period `p` (steps `p S ..= (p+1) S`) of a run with `S` steps per period.
    pub fn period(p: i64, steps_per_period: usize) -> MovieRecorder {
        let s = steps_per_period as i64;
        MovieRecorder::new(
            p * s,
            (p + 1) * s,
            (steps_per_period / FRAMES_PER_PERIOD).max(1),
        )
    }

    /// After step `n`: keep the frame if it is in the window and on the grid.
    pub fn after_step(&mut self, w: &World, n: i64) {
        if n >= self.first && n <= self.last && (n - self.first) % self.every == 0 {
            self.frames.push(Frame::of_world(w));
        }
    }
}

/// The curves of the inset (same length; reduced stresses).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MovieCurves {
    /// t / T.
    pub t_over_t: Vec<f64>,
    /// Natural strain ε_x.
    pub eps_x: Vec<f64>,
    /// σ_x r / F_c.
    pub sigma_x: Vec<f64>,
    /// σ_y r / F_c.
    pub sigma_y: Vec<f64>,
}

fn span(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (a, b) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !a.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if b > a { 0.06 * (b - a) } else { 1.0 };
    (a - pad, b + pad)
}

/// Write the movie of `frames` (times in units of 1/|ε̇|, `period` T) to `path` (APNG).
pub fn write_apng(
    path: &Path,
    frames: &[Frame],
    curves: &MovieCurves,
    period: f64,
    title: &str,
) -> Result<(), PlotError> {
    let err = |e: String| PlotError::Io(path.display().to_string(), e);
    if frames.is_empty() {
        return Err(PlotError::Input("movie without frames".into()));
    }
    let n = curves.t_over_t.len();
    if [
        curves.eps_x.len(),
        curves.sigma_x.len(),
        curves.sigma_y.len(),
    ] != [n; 3]
    {
        return Err(PlotError::Input("movie curves of different lengths".into()));
    }
    // One view and one force scale for all frames.
    let mut view: Option<Rect> = None;
    for f in frames {
        let b = f
            .bbox()
            .ok_or_else(|| PlotError::Input("movie frame without a box".into()))?;
        view = Some(match view {
            None => b,
            Some(v) => Rect {
                xmin: v.xmin.min(b.xmin),
                xmax: v.xmax.max(b.xmax),
                ymin: v.ymin.min(b.ymin),
                ymax: v.ymax.max(b.ymax),
            },
        });
    }
    let scale = frames
        .iter()
        .map(|f| Network::of_frame(f).scale_used())
        .fold(0.0, f64::max);
    let (t0, t1) = span(
        frames
            .iter()
            .map(|f| f.time / period)
            .chain(curves.t_over_t.iter().copied()),
    );
    let eps_range = span(curves.eps_x.iter().copied());
    let sig_range = span(curves.sigma_x.iter().chain(&curves.sigma_y).copied());

    let opts_of = |f: &Frame| {
        let mut net = Network::of_frame(f);
        net.scale = Some(scale);
        SnapshotOptions {
            view,
            ..SnapshotOptions::force_chains(
                format!("{title}, t/T = {:.3}", f.time / period),
                520,
                net,
            )
        }
    };
    let discs_of = |f: &Frame| -> Vec<DiscInit> {
        f.discs
            .iter()
            .map(|d| DiscInit {
                x: d.x,
                y: d.y,
                r: d.r,
            })
            .collect()
    };
    // Canvas size from the first frame's layout (the same for all: one view, one size).
    let (_, _, (pw, ph)) = raster(
        &discs_of(&frames[0]),
        &frames[0].bbox().expect("box"),
        &opts_of(&frames[0]),
        None,
    )?;
    let (w, h) = (pw + INSET_W, ph.max(480));

    let render = |f: &Frame| -> Result<Vec<u8>, PlotError> {
        let opts = opts_of(f);
        let (mut buf, l, _) = raster(&discs_of(f), &f.bbox().expect("box"), &opts, Some((w, h)))?;
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            decorate(&root, &l, &opts).map_err(|e| err(e.to_string()))?;
            let inset = root.clone().shrink((pw as i32, 10), (INSET_W - 10, h - 20));
            let now = f.time / period;
            draw_inset(&inset, curves, now, (t0, t1), eps_range, sig_range)
                .map_err(|e| err(e.to_string()))?;
            root.present().map_err(|e| err(e.to_string()))?;
        }
        Ok(buf)
    };
    // One 256-colour palette (NeuQuant) from the first and the last frame: indexed frames are
    // about a third of RGB ones, and APNG has one global palette.
    let mut sample = Vec::new();
    for f in [&frames[0], &frames[frames.len() - 1]] {
        for p in render(f)?.chunks_exact(3) {
            sample.extend_from_slice(&[p[0], p[1], p[2], 255]);
        }
    }
    let nq = color_quant::NeuQuant::new(10, 256, &sample);
    drop(sample);
    let mut cache: std::collections::HashMap<[u8; 3], u8> = std::collections::HashMap::new();

    let tmp = path.with_extension(format!("partial-{}", std::process::id()));
    let file = std::fs::File::create(&tmp).map_err(|e| err(e.to_string()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Indexed);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_palette(nq.color_map_rgb());
    enc.set_compression(png::Compression::Default);
    enc.set_animated(frames.len() as u32, 0)
        .map_err(|e| err(e.to_string()))?;
    enc.set_frame_delay(FRAME_MS, 1000)
        .map_err(|e| err(e.to_string()))?;
    let mut writer = enc.write_header().map_err(|e| err(e.to_string()))?;
    for f in frames {
        let buf = render(f)?;
        let idx: Vec<u8> = buf
            .chunks_exact(3)
            .map(|p| {
                let key = [p[0], p[1], p[2]];
                *cache
                    .entry(key)
                    .or_insert_with(|| nq.index_of(&[p[0], p[1], p[2], 255]) as u8)
            })
            .collect();
        writer
            .write_image_data(&idx)
            .map_err(|e| err(e.to_string()))?;
    }
    writer.finish().map_err(|e| err(e.to_string()))?;
    std::fs::rename(&tmp, path).map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// One chart of the inset: y label, y range, curves (label, values, colour).
type Panel<'a> = (&'a str, (f64, f64), Vec<(&'a str, &'a [f64], RGBColor)>);

fn draw_inset<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    c: &MovieCurves,
    now: f64,
    (t0, t1): (f64, f64),
    eps: (f64, f64),
    sig: (f64, f64),
) -> Result<(), DrawError> {
    let parts = area.split_evenly((2, 1));
    let upto = |y: &[f64]| -> Vec<(f64, f64)> {
        c.t_over_t
            .iter()
            .zip(y)
            .filter(|(t, v)| **t <= now && v.is_finite())
            .map(|(t, v)| (*t, *v))
            .collect()
    };
    let all = |y: &[f64]| -> Vec<(f64, f64)> {
        c.t_over_t
            .iter()
            .zip(y)
            .filter(|(_, v)| v.is_finite())
            .map(|(t, v)| (*t, *v))
            .collect()
    };
    let panels: [Panel<'_>; 2] = [
        (
            "strain eps_x",
            eps,
            vec![("eps_x", &c.eps_x, RGBColor(40, 40, 40))],
        ),
        (
            "sigma r / F_c",
            sig,
            vec![
                ("sigma_x", &c.sigma_x, RGBColor(31, 90, 180)),
                ("sigma_y", &c.sigma_y, RGBColor(200, 50, 40)),
            ],
        ),
    ];
    for (a, (ylab, (y0, y1), series)) in parts.iter().zip(panels) {
        let mut chart = ChartBuilder::on(a)
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(58)
            .build_cartesian_2d(t0..t1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("t / T")
            .y_desc(ylab)
            .light_line_style(RGBColor(238, 238, 238))
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 13))
            .x_labels(6)
            .y_labels(5)
            .draw()?;
        for (label, y, col) in series {
            // The whole period faint, the part so far bold.
            chart.draw_series(LineSeries::new(all(y), col.mix(0.18).stroke_width(1)))?;
            let so_far = upto(y);
            let last = so_far.last().copied();
            chart
                .draw_series(LineSeries::new(so_far, col.stroke_width(2)))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2))
                });
            if let Some(p) = last {
                chart.draw_series(std::iter::once(Circle::new(p, 3, col.filled())))?;
            }
        }
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(now, y0), (now, y1)],
            BLACK.mix(0.4).stroke_width(1),
        )))?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}
