//! # Pictures of disc configurations (the paper's Fig. 2)
//!
//! Discs as filled circles inside the box outline, aspect ratio 1:1 (one scale for x and y,
//! y pointing up), optionally coloured by a per-disc value (e.g. a contact-force measure) with
//! a colour bar, optionally with the force network drawn over them and its legend
//! ([`super::network`]).
//!
//! - [`write_svg`] writes the SVG text directly: circles keep their exact (sub-pixel) centres
//!   and radii. plotters' backend API takes integer pixel centres and radii, which visibly
//!   distorts discs only a few pixels wide.
//! - [`write_png`] rasterises the discs itself with anti-aliased coverage (signed distance to the
//!   circle edge, clamped to one pixel), blits the image into a plotters `BitMapBackend` and lets
//!   plotters draw the box, the title and the colour bar labels (DejaVu/system sans-serif font)
//!   and encode the PNG.

use super::network::{self, Canvas, LEGEND_W, Network, Widths};
use super::{DrawError, PlotError, colormap};
use crate::knead::frame::Frame;
use crate::prepare::{DiscInit, Rect};
use plotters::coord::Shift;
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
    /// Force network drawn over the discs (with a legend); discs get a thin outline.
    pub network: Option<Network>,
    /// Region shown (default: the box); e.g. the largest box of a movie, so that frames keep
    /// one scale while the box changes shape.
    pub view: Option<Rect>,
}

impl SnapshotOptions {
    /// Options of a force-chain picture: light discs, the network and its legend.
    pub fn force_chains(title: String, size_px: u32, network: Network) -> Self {
        SnapshotOptions {
            size_px,
            title,
            fill: network::DISC_FILL,
            network: Some(network),
            ..Default::default()
        }
    }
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
            network: None,
            view: None,
        }
    }
}

/// Pixel layout shared by the SVG and PNG writers.
pub(crate) struct Layout {
    scale: f64,
    ox: f64,
    oy: f64,
    /// Picture width and height (px).
    pub w: u32,
    pub h: u32,
    /// Shown region (world).
    view: Rect,
    /// The box (world), outlined.
    bbox: Rect,
    /// Pixel size of the shown region.
    view_w: f64,
    view_h: f64,
    title_h: f64,
    bar: Option<(f64, f64)>,
    /// Line widths of the network, if any.
    widths: Option<Widths>,
}

impl Layout {
    fn new(
        bbox: &Rect,
        opts: &SnapshotOptions,
        range: Option<(f64, f64)>,
        r_typ: f64,
    ) -> Result<Self, PlotError> {
        let view = opts.view.unwrap_or(*bbox);
        for r in [bbox, &view] {
            let (lx, ly) = (r.width(), r.height());
            if !(lx.is_finite() && ly.is_finite() && lx > 0.0 && ly > 0.0) {
                return Err(PlotError::Input(format!(
                    "box {r:?} has no positive finite size"
                )));
            }
        }
        if opts.size_px < 16 {
            return Err(PlotError::Input(format!(
                "size_px {} is below 16",
                opts.size_px
            )));
        }
        let (lx, ly) = (view.width(), view.height());
        let scale = opts.size_px as f64 / lx.max(ly);
        let (view_w, view_h) = (lx * scale, ly * scale);
        let m = opts.margin_px as f64;
        let title_h = if opts.title.is_empty() { 0.0 } else { 28.0 };
        let bar_w = if range.is_some() { 110.0 } else { 0.0 };
        let legend_w = if opts.network.is_some() {
            LEGEND_W
        } else {
            0.0
        };
        // The legend needs about 220 px of height.
        let min_h = if opts.network.is_some() { 230.0 } else { 0.0 };
        let widths = opts
            .network
            .as_ref()
            .map(|n| Widths::new(n.scale_used(), r_typ * scale));
        Ok(Layout {
            scale,
            ox: m,
            oy: m + title_h,
            w: (view_w + 2.0 * m + bar_w + legend_w).ceil() as u32,
            h: (view_h.max(min_h) + 2.0 * m + title_h).ceil() as u32,
            view,
            bbox: *bbox,
            view_w,
            view_h,
            title_h,
            bar: range,
            widths,
        })
    }
    /// Pixel coordinates of a world point (y up → pixel row down).
    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.ox + (x - self.view.xmin) * self.scale,
            self.oy + (self.view.ymax - y) * self.scale,
        )
    }
    /// Pixel rectangle of the box outline (x0, y0, x1, y1).
    fn box_px(&self) -> (f64, f64, f64, f64) {
        let (a, b) = (
            self.px(self.bbox.xmin, self.bbox.ymax),
            self.px(self.bbox.xmax, self.bbox.ymin),
        );
        (a.0, a.1, b.0, b.1)
    }
    /// Pixel rectangle of the shown region.
    fn view_px(&self) -> (f64, f64, f64, f64) {
        (
            self.ox,
            self.oy,
            self.ox + self.view_w,
            self.oy + self.view_h,
        )
    }
    /// Left edge of the right-hand column (colour bar, legend).
    fn right_x(&self) -> f64 {
        self.ox + self.view_w + 20.0
    }
}

/// Median radius (for line widths).
fn typical_radius(discs: &[DiscInit]) -> f64 {
    let mut r: Vec<f64> = discs
        .iter()
        .map(|d| d.r)
        .filter(|r| r.is_finite())
        .collect();
    if r.is_empty() {
        return 1.0;
    }
    r.sort_by(f64::total_cmp);
    r[r.len() / 2]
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

/// A number for a label: 3 decimals, scientific for very large or small magnitudes.
pub fn fmt_value(v: f64) -> String {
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
    let l = Layout::new(bbox, opts, range, typical_radius(discs))?;
    let mut s = String::with_capacity(64 * discs.len() + 1024);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
        w = l.w,
        h = l.h
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let (vx0, vy0, vx1, vy1) = l.view_px();
    let _ = writeln!(
        s,
        r#"<clipPath id="box"><rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}"/></clipPath>"#,
        vx0,
        vy0,
        vx1 - vx0,
        vy1 - vy0
    );
    let uniform = opts.values.is_none();
    let edge = if opts.network.is_some() {
        format!(
            r#" stroke="{}" stroke-width="0.6""#,
            hex(network::DISC_EDGE)
        )
    } else {
        String::new()
    };
    if uniform {
        let _ = writeln!(
            s,
            r#"<g clip-path="url(#box)" fill="{}"{edge}>"#,
            hex(opts.fill)
        );
    } else {
        let _ = writeln!(s, r#"<g clip-path="url(#box)"{edge}>"#);
    }
    for (d, c) in discs.iter().zip(&cols) {
        let (x, y) = l.px(d.x, d.y);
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
    if let (Some(net), Some(w)) = (&opts.network, &l.widths) {
        network::svg(&mut s, net, w, |x, y| l.px(x, y));
    }
    let _ = writeln!(s, "</g>");
    let (bx0, by0, bx1, by1) = l.box_px();
    let _ = writeln!(
        s,
        r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="none" stroke="black" stroke-width="1.5"/>"#,
        bx0,
        by0,
        bx1 - bx0,
        by1 - by0
    );
    let font = r#"font-family="DejaVu Sans, sans-serif" font-size="12""#;
    if !opts.title.is_empty() {
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-family="DejaVu Sans, sans-serif" font-size="16">{}</text>"#,
            l.ox,
            l.oy - 10.0,
            xml_escape(&opts.title)
        );
    }
    let mut right = l.right_x();
    if let Some((lo, hi)) = l.bar {
        let (bx, by, bw, bh) = (right, l.oy, 18.0, l.view_h);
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
        right += 110.0;
    }
    if let (Some(net), Some(w)) = (&opts.network, &l.widths) {
        let (head, entries) = network::legend(net, w);
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" {font}>{}</text>"#,
            right,
            l.oy + 12.0,
            xml_escape(&head)
        );
        for (k, e) in entries.iter().enumerate() {
            let y = l.oy + 36.0 + 26.0 * k as f64;
            let _ = writeln!(
                s,
                r#"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="{}" stroke-width="{:.2}" stroke-linecap="round"/>"#,
                right + 2.0,
                right + 34.0,
                hex(e.colour),
                e.width
            );
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}" {font}>{}</text>"#,
                right + 44.0,
                y + 4.0,
                xml_escape(&e.label)
            );
        }
    }
    let _ = writeln!(s, "</svg>");
    std::fs::write(path, s).map_err(|e| PlotError::Io(path.display().to_string(), e.to_string()))
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// An RGB buffer, its picture's layout and the buffer's size (px).
pub(crate) type Raster = (Vec<u8>, Layout, (u32, u32));

/// The rasterised part of a PNG picture (discs, network lines, colour bar, legend samples) in
/// an RGB buffer of `canvas` pixels (at least the layout's size; the picture is at the top
/// left), and its layout.
pub(crate) fn raster(
    discs: &[DiscInit],
    bbox: &Rect,
    opts: &SnapshotOptions,
    canvas: Option<(u32, u32)>,
) -> Result<Raster, PlotError> {
    let (cols, range) = disc_colours(discs, opts)?;
    let l = Layout::new(bbox, opts, range, typical_radius(discs))?;
    let (cw, ch) = canvas.unwrap_or((l.w, l.h));
    let (cw, ch) = (cw.max(l.w), ch.max(l.h));
    let (w, h) = (cw as usize, ch as usize);
    let mut buf = vec![255u8; 3 * w * h];
    let mut c = Canvas {
        buf: &mut buf,
        w,
        h,
        clip: l.view_px(),
    };
    let edge = opts.network.as_ref().map(|_| (network::DISC_EDGE, 0.6));
    for (d, &col) in discs.iter().zip(&cols) {
        let (x, y) = l.px(d.x, d.y);
        c.disc(x, y, d.r * l.scale, col, edge);
    }
    if let (Some(net), Some(wd)) = (&opts.network, &l.widths) {
        network::raster(&mut c, net, wd, |x, y| l.px(x, y));
    }
    c.clip = (0.0, 0.0, w as f64, h as f64);
    let mut right = l.right_x();
    if l.bar.is_some() {
        let (bx, by, bw, bh) = (right as usize, l.oy as usize, 18usize, l.view_h as usize);
        for j in 0..bh {
            let col = colormap(1.0 - j as f64 / (bh.max(2) - 1) as f64);
            for i in 0..bw {
                let p = 3 * ((by + j) * w + bx + i);
                if p + 3 <= c.buf.len() {
                    c.buf[p..p + 3].copy_from_slice(&[col.0, col.1, col.2]);
                }
            }
        }
        right += 110.0;
    }
    if let (Some(net), Some(wd)) = (&opts.network, &l.widths) {
        let (_, entries) = network::legend(net, wd);
        for (k, e) in entries.iter().enumerate() {
            let y = l.oy + 36.0 + 26.0 * k as f64;
            c.line((right + 2.0, y), (right + 34.0, y), e.width, e.colour);
        }
    }
    Ok((buf, l, (cw, ch)))
}

/// Draw the vector part of a picture (box outline, title, colour-bar and legend labels) with
/// plotters over a drawing area holding the raster.
pub(crate) fn decorate<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
    opts: &SnapshotOptions,
) -> Result<(), DrawError> {
    let (bx0, by0, bx1, by1) = l.box_px();
    let frame = [
        (bx0.round() as i32, by0.round() as i32),
        (bx1.round() as i32, by1.round() as i32),
    ];
    root.draw(&Rectangle::new(frame, BLACK.stroke_width(2)))?;
    let font = |size: f64| ("sans-serif", size).into_font().color(&BLACK);
    if !opts.title.is_empty() {
        root.draw(&Text::new(
            opts.title.clone(),
            (l.ox as i32, (l.oy - l.title_h + 4.0) as i32),
            font(16.0),
        ))?;
    }
    let mut right = l.right_x();
    if let Some((lo, hi)) = l.bar {
        let bx = (right + 18.0 + 4.0) as i32;
        let by = l.oy as i32;
        let bh = l.view_h as i32;
        root.draw(&Rectangle::new(
            [(bx - 22, by), (bx - 4, by + bh)],
            BLACK.stroke_width(1),
        ))?;
        root.draw(&Text::new(fmt_value(hi), (bx, by), font(12.0)))?;
        root.draw(&Text::new(fmt_value(lo), (bx, by + bh - 12), font(12.0)))?;
        root.draw(&Text::new(
            opts.value_label.clone(),
            (bx, by + bh / 2),
            font(12.0),
        ))?;
        right += 110.0;
    }
    if let (Some(net), Some(wd)) = (&opts.network, &l.widths) {
        let (head, entries) = network::legend(net, wd);
        root.draw(&Text::new(head, (right as i32, l.oy as i32), font(13.0)))?;
        for (k, e) in entries.iter().enumerate() {
            let y = l.oy + 36.0 + 26.0 * k as f64;
            root.draw(&Text::new(
                e.label.clone(),
                ((right + 44.0) as i32, (y - 7.0) as i32),
                font(12.0),
            ))?;
        }
    }
    Ok(())
}

/// Write a PNG picture of the discs in the box.
pub fn write_png(
    path: &Path,
    discs: &[DiscInit],
    bbox: &Rect,
    opts: &SnapshotOptions,
) -> Result<(), PlotError> {
    let (buf, l, (w, h)) = raster(discs, bbox, opts, None)?;
    let err = |e: String| PlotError::Io(path.display().to_string(), e);
    let mut backend = BitMapBackend::new(path, (w, h));
    backend
        .blit_bitmap((0, 0), (w, h), &buf)
        .map_err(|e| err(e.to_string()))?;
    let root = backend.into_drawing_area();
    decorate(&root, &l, opts).map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Write `stem.svg` and `stem.png`: the frame's discs in its box with its force network (the
/// snapshot pictures of kneading runs and preparations).
pub fn write_force_chains(
    stem: &std::path::Path,
    f: &Frame,
    title: &str,
    size_px: u32,
) -> Result<(), PlotError> {
    let bbox = f
        .bbox()
        .ok_or_else(|| PlotError::Input("force-chain picture of a world without a box".into()))?;
    let discs: Vec<DiscInit> = f
        .discs
        .iter()
        .map(|d| DiscInit {
            x: d.x,
            y: d.y,
            r: d.r,
        })
        .collect();
    let opts = SnapshotOptions::force_chains(title.to_string(), size_px, Network::of_frame(f));
    write_svg(&stem.with_extension("svg"), &discs, &bbox, &opts)?;
    write_png(&stem.with_extension("png"), &discs, &bbox, &opts)
}
