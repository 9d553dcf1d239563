//! # Pictures of disc configurations (the paper's Fig. 2)
//!
//! Discs as filled circles inside the box outline, aspect ratio 1:1 (one scale for x and y,
//! y pointing up), optionally coloured by a per-disc value (e.g. a contact-force measure) with
//! a colour bar.
//!
//! - [`write_svg`] writes the SVG text directly: circles keep their exact (sub-pixel) centres
//!   and radii. plotters' backend API takes integer pixel centres and radii, which visibly
//!   distorts discs only a few pixels wide.
//! - [`write_png`] rasterises the discs itself with anti-aliased coverage (signed distance to the
//!   circle edge, clamped to one pixel), blits the image into a plotters `BitMapBackend` and lets
//!   plotters draw the box, the title and the colour bar labels (DejaVu/system sans-serif font)
//!   and encode the PNG.

use super::{PlotError, colormap};
use crate::prepare::{DiscInit, Rect};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Options of a snapshot picture.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotOptions {
    /// Size of the longer side of the box, in pixels.
    pub size_px: u32,
    /// Margin around the box, in pixels.
    pub margin_px: u32,
    /// Title drawn above the box (none if empty).
    pub title: String,
    /// One value per disc: discs are coloured by it (viridis) and a colour bar is drawn.
    pub values: Option<Vec<f64>>,
    /// Colour-scale range for `values`; default: min..max of the values.
    pub value_range: Option<(f64, f64)>,
    /// Label of the colour bar.
    pub value_label: String,
    /// Uniform disc colour (RGB) when `values` is None.
    pub fill: (u8, u8, u8),
}

impl Default for SnapshotOptions {
    fn default() -> Self {
        SnapshotOptions {
            size_px: 800,
            margin_px: 20,
            title: String::new(),
            values: None,
            value_range: None,
            value_label: String::new(),
            fill: (60, 90, 150),
        }
    }
}

/// Pixel layout shared by the SVG and PNG writers.
struct Layout {
    scale: f64,
    ox: f64,
    oy: f64,
    w: u32,
    h: u32,
    box_w: f64,
    box_h: f64,
    title_h: f64,
    bar: Option<(f64, f64)>,
}

impl Layout {
    fn new(
        bbox: &Rect,
        opts: &SnapshotOptions,
        range: Option<(f64, f64)>,
    ) -> Result<Self, PlotError> {
        let (lx, ly) = (bbox.width(), bbox.height());
        if !(lx.is_finite() && ly.is_finite() && lx > 0.0 && ly > 0.0) {
            return Err(PlotError::Input(format!(
                "box {bbox:?} has no positive finite size"
            )));
        }
        if opts.size_px < 16 {
            return Err(PlotError::Input(format!(
                "size_px {} is below 16",
                opts.size_px
            )));
        }
        let scale = opts.size_px as f64 / lx.max(ly);
        let (box_w, box_h) = (lx * scale, ly * scale);
        let m = opts.margin_px as f64;
        let title_h = if opts.title.is_empty() { 0.0 } else { 28.0 };
        let bar_w = if range.is_some() { 110.0 } else { 0.0 };
        Ok(Layout {
            scale,
            ox: m,
            oy: m + title_h,
            w: (box_w + 2.0 * m + bar_w).ceil() as u32,
            h: (box_h + 2.0 * m + title_h).ceil() as u32,
            box_w,
            box_h,
            title_h,
            bar: range,
        })
    }
    /// Pixel coordinates of a world point (y up → pixel row down).
    fn px(&self, bbox: &Rect, x: f64, y: f64) -> (f64, f64) {
        (
            self.ox + (x - bbox.xmin) * self.scale,
            self.oy + (bbox.ymax - y) * self.scale,
        )
    }
}

/// Per-disc colours and the colour-scale range (None without values).
type Colours = (Vec<(u8, u8, u8)>, Option<(f64, f64)>);

fn disc_colours(discs: &[DiscInit], opts: &SnapshotOptions) -> Result<Colours, PlotError> {
    let Some(vals) = &opts.values else {
        return Ok((vec![opts.fill; discs.len()], None));
    };
    if vals.len() != discs.len() {
        return Err(PlotError::Input(format!(
            "{} values for {} discs",
            vals.len(),
            discs.len()
        )));
    }
    let (lo, hi) = match opts.value_range {
        Some(r) => r,
        None => vals
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            }),
    };
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let span = if hi > lo { hi - lo } else { 1.0 };
    let cols = vals
        .iter()
        .map(|&v| {
            if v.is_finite() {
                colormap((v - lo) / span)
            } else {
                (200, 200, 200)
            }
        })
        .collect();
    Ok((cols, Some((lo, hi))))
}

fn hex((r, g, b): (u8, u8, u8)) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

fn fmt_value(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e4 || v.abs() < 1e-2) {
        format!("{v:.3e}")
    } else {
        format!("{v:.3}")
    }
}

/// Write an SVG picture of the discs in the box.
pub fn write_svg(
    path: &Path,
    discs: &[DiscInit],
    bbox: &Rect,
    opts: &SnapshotOptions,
) -> Result<(), PlotError> {
    let (cols, range) = disc_colours(discs, opts)?;
    let l = Layout::new(bbox, opts, range)?;
    let mut s = String::with_capacity(64 * discs.len() + 1024);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
        w = l.w,
        h = l.h
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<clipPath id="box"><rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}"/></clipPath>"#,
        l.ox, l.oy, l.box_w, l.box_h
    );
    let uniform = opts.values.is_none();
    if uniform {
        let _ = writeln!(s, r#"<g clip-path="url(#box)" fill="{}">"#, hex(opts.fill));
    } else {
        let _ = writeln!(s, r#"<g clip-path="url(#box)">"#);
    }
    for (d, c) in discs.iter().zip(&cols) {
        let (x, y) = l.px(bbox, d.x, d.y);
        let r = d.r * l.scale;
        if uniform {
            let _ = writeln!(s, r#"<circle cx="{x:.2}" cy="{y:.2}" r="{r:.2}"/>"#);
        } else {
            let _ = writeln!(
                s,
                r#"<circle cx="{x:.2}" cy="{y:.2}" r="{r:.2}" fill="{}"/>"#,
                hex(*c)
            );
        }
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(
        s,
        r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="none" stroke="black" stroke-width="1.5"/>"#,
        l.ox, l.oy, l.box_w, l.box_h
    );
    if !opts.title.is_empty() {
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-family="DejaVu Sans, sans-serif" font-size="16">{}</text>"#,
            l.ox,
            l.oy - 10.0,
            xml_escape(&opts.title)
        );
    }
    if let Some((lo, hi)) = l.bar {
        let (bx, by, bw, bh) = (l.ox + l.box_w + 20.0, l.oy, 18.0, l.box_h);
        let _ = writeln!(
            s,
            r#"<defs><linearGradient id="cbar" x1="0" y1="1" x2="0" y2="0">"#
        );
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            let _ = writeln!(
                s,
                r#"<stop offset="{t:.1}" stop-color="{}"/>"#,
                hex(colormap(t))
            );
        }
        let _ = writeln!(s, "</linearGradient></defs>");
        let _ = writeln!(
            s,
            r#"<rect x="{bx:.1}" y="{by:.1}" width="{bw:.1}" height="{bh:.1}" fill="url(#cbar)" stroke="black"/>"#
        );
        let font = r#"font-family="DejaVu Sans, sans-serif" font-size="12""#;
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" {font}>{}</text>"#,
            bx + bw + 4.0,
            by + 10.0,
            fmt_value(hi)
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" {font}>{}</text>"#,
            bx + bw + 4.0,
            by + bh,
            fmt_value(lo)
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" {font}>{}</text>"#,
            bx + bw + 4.0,
            by + 0.5 * bh,
            xml_escape(&opts.value_label)
        );
    }
    let _ = writeln!(s, "</svg>");
    std::fs::write(path, s).map_err(|e| PlotError::Io(path.display().to_string(), e.to_string()))
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Write a PNG picture of the discs in the box.
pub fn write_png(
    path: &Path,
    discs: &[DiscInit],
    bbox: &Rect,
    opts: &SnapshotOptions,
) -> Result<(), PlotError> {
    let (cols, range) = disc_colours(discs, opts)?;
    let l = Layout::new(bbox, opts, range)?;
    let (w, h) = (l.w as usize, l.h as usize);
    let mut buf = vec![255u8; 3 * w * h];
    // Anti-aliased discs, clipped to the box.
    let (cx0, cy0, cx1, cy1) = (l.ox, l.oy, l.ox + l.box_w, l.oy + l.box_h);
    for (d, &(cr, cg, cb)) in discs.iter().zip(&cols) {
        let (x, y) = l.px(bbox, d.x, d.y);
        let r = d.r * l.scale;
        let i0 = (x - r - 1.0).floor().max(cx0.floor()).max(0.0) as usize;
        let i1 = ((x + r + 1.0).ceil().min(cx1.ceil()) as usize).min(w);
        let j0 = (y - r - 1.0).floor().max(cy0.floor()).max(0.0) as usize;
        let j1 = ((y + r + 1.0).ceil().min(cy1.ceil()) as usize).min(h);
        for j in j0..j1 {
            let py = j as f64 + 0.5;
            for i in i0..i1 {
                let px = i as f64 + 0.5;
                let dist = ((px - x).powi(2) + (py - y).powi(2)).sqrt();
                // Coverage ≈ clamp(r − dist + ½, 0, 1): exact for a straight edge through the pixel.
                let a = (r - dist + 0.5).clamp(0.0, 1.0);
                if a <= 0.0 {
                    continue;
                }
                let p = 3 * (j * w + i);
                for (ch, c) in buf[p..p + 3].iter_mut().zip([cr, cg, cb]) {
                    *ch = (a * c as f64 + (1.0 - a) * *ch as f64).round() as u8;
                }
            }
        }
    }
    if l.bar.is_some() {
        let (bx, by, bw, bh) = (
            (cx1 + 20.0) as usize,
            cy0 as usize,
            18usize,
            l.box_h as usize,
        );
        for j in 0..bh {
            let c = colormap(1.0 - j as f64 / (bh.max(2) - 1) as f64);
            for i in 0..bw {
                let p = 3 * ((by + j) * w + bx + i);
                if p + 3 <= buf.len() {
                    buf[p..p + 3].copy_from_slice(&[c.0, c.1, c.2]);
                }
            }
        }
    }
    let err = |e: String| PlotError::Io(path.display().to_string(), e);
    let mut backend = BitMapBackend::new(path, (l.w, l.h));
    backend
        .blit_bitmap((0, 0), (l.w, l.h), &buf)
        .map_err(|e| err(e.to_string()))?;
    let root = backend.into_drawing_area();
    let frame = [
        (cx0.round() as i32, cy0.round() as i32),
        (cx1.round() as i32, cy1.round() as i32),
    ];
    root.draw(&Rectangle::new(frame, BLACK.stroke_width(2)))
        .map_err(|e| err(e.to_string()))?;
    let font = |size: f64| ("sans-serif", size).into_font().color(&BLACK);
    if !opts.title.is_empty() {
        root.draw(&Text::new(
            opts.title.clone(),
            (l.ox as i32, (l.oy - l.title_h + 4.0) as i32),
            font(16.0),
        ))
        .map_err(|e| err(e.to_string()))?;
    }
    if let Some((lo, hi)) = l.bar {
        let bx = (cx1 + 20.0 + 18.0 + 4.0) as i32;
        let by = cy0 as i32;
        let bh = l.box_h as i32;
        root.draw(&Rectangle::new(
            [(bx - 22, by), (bx - 4, by + bh)],
            BLACK.stroke_width(1),
        ))
        .map_err(|e| err(e.to_string()))?;
        root.draw(&Text::new(fmt_value(hi), (bx, by), font(12.0)))
            .map_err(|e| err(e.to_string()))?;
        root.draw(&Text::new(fmt_value(lo), (bx, by + bh - 12), font(12.0)))
            .map_err(|e| err(e.to_string()))?;
        root.draw(&Text::new(
            opts.value_label.clone(),
            (bx, by + bh / 2),
            font(12.0),
        ))
        .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
