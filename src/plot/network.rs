//! # Force chains: the contact network drawn over the discs
//!
//! Every contact that carries a force is a line between the two disc centres (or from the
//! centre to the contact point on a wall), its **width proportional to |f_n|**, compressive
//! (f_n > 0) and tensile (cohesive pull, f_n < 0) in two colours, the strongest drawn last:
//!
//! `w(f) = clamp(w_max |f| / f_s, w_min, w_max)`, with the force scale `f_s` a round number
//! (1, 2, 2.5 or 5 × 10^k) at or above the 95th percentile of |f| (or given, e.g. one scale for
//! all frames of a movie), `w_max` = 0.8 disc radius in pixels (clamped to 1.5–8 px), `w_min` =
//! 0.6 px: the 5 % strongest contacts are drawn at full width, weak ones as hairlines, so that
//! the chains stand out at N = 1000. The legend gives the two colours and three widths (f_s/4,
//! f_s/2, ≥ f_s) in the unit of the forces (F_c for the kneading material).
//!
//! A network may also hold *touching pairs without forces* (a raw sample that has never been
//! stepped): thin grey lines, said so in the legend.
//!
//! Lines are rasterised here with anti-aliased coverage (distance of the pixel centre to the
//! segment, clamped to one pixel, round caps) into the same RGB buffer as the discs.

use crate::knead::frame::Frame;
use crate::prepare::DiscInit;
use std::fmt::Write as _;

/// Colour of compressive contacts.
pub const COMPRESSIVE: (u8, u8, u8) = (178, 24, 43);
/// Colour of tensile (cohesive) contacts.
pub const TENSILE: (u8, u8, u8) = (33, 102, 172);
/// Colour of touching pairs without a computed force.
pub const TOUCHING: (u8, u8, u8) = (110, 110, 110);
/// Disc fill under a network (light, so that the lines stand out).
pub const DISC_FILL: (u8, u8, u8) = (226, 226, 226);
/// Disc outline under a network.
pub const DISC_EDGE: (u8, u8, u8) = (178, 178, 178);
/// Thinnest line (px).
pub const W_MIN: f64 = 0.6;
/// Width of the legend column (px).
pub const LEGEND_W: f64 = 190.0;

/// One line of the network.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Start (world coordinates).
    pub a: [f64; 2],
    /// End.
    pub b: [f64; 2],
    /// Normal force in the network's unit (> 0 compressive, < 0 tensile); `None`: touching,
    /// no force computed.
    pub force: Option<f64>,
}

/// A contact network to draw over the discs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Network {
    /// The lines.
    pub segments: Vec<Segment>,
    /// Unit of the forces in the legend (e.g. "F_c").
    pub unit: String,
    /// Force at full width; default: [`auto_scale`] of the segments.
    pub scale: Option<f64>,
}

impl Network {
    /// The force network of a frame: contacts with a nonzero normal force, in units of F_c
    /// (raw force without cohesion).
    pub fn of_frame(f: &Frame) -> Network {
        let (div, unit) = if f.fc > 0.0 {
            (f.fc, "F_c")
        } else {
            (1.0, "force units")
        };
        let segments = f
            .contacts
            .iter()
            .filter(|c| c.f_n != 0.0)
            .map(|c| {
                let d = &f.discs[c.i as usize];
                Segment {
                    a: [d.x, d.y],
                    b: f.contact_end(c),
                    force: Some(c.f_n / div),
                }
            })
            .collect();
        Network {
            segments,
            unit: unit.into(),
            scale: None,
        }
    }

    /// Touching disc pairs (gap ≤ `tol`) of discs that carry no computed forces.
    pub fn touching(discs: &[DiscInit], tol: f64) -> Network {
        let mut segments = Vec::new();
        let mut idx: Vec<usize> = (0..discs.len()).collect();
        idx.sort_by(|&a, &b| discs[a].x.total_cmp(&discs[b].x));
        let rmax = discs.iter().map(|d| d.r).fold(0.0, f64::max);
        for (k, &i) in idx.iter().enumerate() {
            for &j in &idx[k + 1..] {
                if discs[j].x - discs[i].x > 2.0 * rmax + tol {
                    break;
                }
                let (a, b) = (&discs[i], &discs[j]);
                if (b.x - a.x).hypot(b.y - a.y) - a.r - b.r <= tol {
                    segments.push(Segment {
                        a: [a.x, a.y],
                        b: [b.x, b.y],
                        force: None,
                    });
                }
            }
        }
        Network {
            segments,
            unit: String::new(),
            scale: None,
        }
    }

    /// The scale used: given, or [`auto_scale`].
    pub fn scale_used(&self) -> f64 {
        self.scale
            .filter(|s| s.is_finite() && *s > 0.0)
            .unwrap_or_else(|| auto_scale(self.segments.iter().filter_map(|s| s.force)))
    }

    /// Has forces (not only touching pairs).
    pub fn has_forces(&self) -> bool {
        self.segments.iter().any(|s| s.force.is_some())
    }
}

/// Smallest round number (1, 2, 2.5, 5 × 10^k) at or above the 95th percentile of |f| (1 if
/// there are no nonzero finite forces).
pub fn auto_scale(forces: impl Iterator<Item = f64>) -> f64 {
    let mut a: Vec<f64> = forces
        .map(f64::abs)
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    if a.is_empty() {
        return 1.0;
    }
    a.sort_by(f64::total_cmp);
    let p = a[((0.95 * (a.len() - 1) as f64).round() as usize).min(a.len() - 1)];
    nice_ceil(p)
}

/// Smallest of 1, 2, 2.5, 5 × 10^k that is ≥ x (x > 0).
pub fn nice_ceil(x: f64) -> f64 {
    let e = 10f64.powf(x.log10().floor());
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        if m * e >= x * (1.0 - 1e-12) {
            return m * e;
        }
    }
    10.0 * e
}

/// Line widths of a network drawn at `r_px` pixels per disc radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Widths {
    /// Force at full width.
    pub scale: f64,
    /// Full width (px).
    pub max: f64,
}

impl Widths {
    /// Widths for discs of `r_px` pixels.
    pub fn new(scale: f64, r_px: f64) -> Widths {
        Widths {
            scale,
            max: (0.8 * r_px).clamp(1.5, 8.0),
        }
    }
    /// Width of a line of force `f` (px).
    pub fn of(&self, f: Option<f64>) -> f64 {
        match f {
            Some(f) => (self.max * f.abs() / self.scale).clamp(W_MIN, self.max),
            None => W_MIN,
        }
    }
}

/// Colour of a line.
pub fn colour(f: Option<f64>) -> (u8, u8, u8) {
    match f {
        Some(f) if f < 0.0 => TENSILE,
        Some(_) => COMPRESSIVE,
        None => TOUCHING,
    }
}

/// Segments in drawing order (weakest first, so strong chains lie on top).
fn ordered(net: &Network) -> Vec<&Segment> {
    let mut v: Vec<&Segment> = net.segments.iter().collect();
    v.sort_by(|a, b| {
        let f = |s: &Segment| s.force.map_or(-1.0, f64::abs);
        f(a).total_cmp(&f(b))
    });
    v
}

/// An RGB buffer being drawn into.
pub struct Canvas<'a> {
    /// Pixels, row-major RGB.
    pub buf: &'a mut [u8],
    /// Width (px).
    pub w: usize,
    /// Height (px).
    pub h: usize,
    /// Drawing is clipped to this pixel rectangle (x0, y0, x1, y1).
    pub clip: (f64, f64, f64, f64),
}

impl Canvas<'_> {
    /// Blend colour `c` with coverage `a` into pixel (i, j).
    #[inline]
    pub fn blend(&mut self, i: usize, j: usize, c: (u8, u8, u8), a: f64) {
        let p = 3 * (j * self.w + i);
        for (ch, v) in self.buf[p..p + 3].iter_mut().zip([c.0, c.1, c.2]) {
            *ch = (a * v as f64 + (1.0 - a) * *ch as f64).round() as u8;
        }
    }

    /// An anti-aliased segment of width `wpx` between pixel points `p` and `q` (round caps).
    /// Lines thinner than a pixel are drawn one pixel wide at proportionally lower coverage.
    pub fn line(&mut self, p: (f64, f64), q: (f64, f64), wpx: f64, c: (u8, u8, u8)) {
        let (half, alpha) = if wpx >= 1.0 {
            (0.5 * wpx, 1.0)
        } else {
            (0.5, wpx.max(0.0))
        };
        let (x0, y0, x1, y1) = self.clip;
        let i0 = (p.0.min(q.0) - half - 1.0).floor().max(x0.floor()).max(0.0) as usize;
        let i1 = ((p.0.max(q.0) + half + 1.0).ceil().min(x1.ceil()).max(0.0) as usize).min(self.w);
        let j0 = (p.1.min(q.1) - half - 1.0).floor().max(y0.floor()).max(0.0) as usize;
        let j1 = ((p.1.max(q.1) + half + 1.0).ceil().min(y1.ceil()).max(0.0) as usize).min(self.h);
        let (dx, dy) = (q.0 - p.0, q.1 - p.1);
        let len2 = dx * dx + dy * dy;
        for j in j0..j1 {
            let py = j as f64 + 0.5;
            for i in i0..i1 {
                let px = i as f64 + 0.5;
                let s = if len2 > 0.0 {
                    (((px - p.0) * dx + (py - p.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let d = (px - p.0 - s * dx).hypot(py - p.1 - s * dy);
                let a = (half - d + 0.5).clamp(0.0, 1.0) * alpha;
                if a > 0.0 {
                    self.blend(i, j, c, a);
                }
            }
        }
    }

    /// An anti-aliased filled disc with an outline of `edge_px` pixels (0: none).
    pub fn disc(
        &mut self,
        x: f64,
        y: f64,
        r: f64,
        fill: (u8, u8, u8),
        edge: Option<((u8, u8, u8), f64)>,
    ) {
        let (cx0, cy0, cx1, cy1) = self.clip;
        let i0 = (x - r - 1.0).floor().max(cx0.floor()).max(0.0) as usize;
        let i1 = ((x + r + 1.0).ceil().min(cx1.ceil()).max(0.0) as usize).min(self.w);
        let j0 = (y - r - 1.0).floor().max(cy0.floor()).max(0.0) as usize;
        let j1 = ((y + r + 1.0).ceil().min(cy1.ceil()).max(0.0) as usize).min(self.h);
        for j in j0..j1 {
            let py = j as f64 + 0.5;
            for i in i0..i1 {
                let px = i as f64 + 0.5;
                let dist = ((px - x).powi(2) + (py - y).powi(2)).sqrt();
                // Coverage ≈ clamp(r − dist + ½, 0, 1): exact for a straight edge through the
                // pixel.
                let a = (r - dist + 0.5).clamp(0.0, 1.0);
                if a <= 0.0 {
                    continue;
                }
                match edge {
                    None => self.blend(i, j, fill, a),
                    Some((ec, ew)) => {
                        self.blend(i, j, ec, a);
                        let b = (r - ew - dist + 0.5).clamp(0.0, 1.0);
                        if b > 0.0 {
                            self.blend(i, j, fill, b);
                        }
                    }
                }
            }
        }
    }
}

/// Draw the network's lines; `px` maps world to pixel coordinates.
pub fn raster(
    canvas: &mut Canvas<'_>,
    net: &Network,
    widths: &Widths,
    px: impl Fn(f64, f64) -> (f64, f64),
) {
    for s in ordered(net) {
        canvas.line(
            px(s.a[0], s.a[1]),
            px(s.b[0], s.b[1]),
            widths.of(s.force),
            colour(s.force),
        );
    }
}

/// SVG elements of the network's lines.
pub fn svg(out: &mut String, net: &Network, widths: &Widths, px: impl Fn(f64, f64) -> (f64, f64)) {
    let _ = writeln!(out, r#"<g stroke-linecap="round" fill="none">"#);
    for s in ordered(net) {
        let (a, b) = (px(s.a[0], s.a[1]), px(s.b[0], s.b[1]));
        let (r, g, bl) = colour(s.force);
        let _ = writeln!(
            out,
            r##"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="#{r:02x}{g:02x}{bl:02x}" stroke-width="{:.2}"/>"##,
            a.0,
            a.1,
            b.0,
            b.1,
            widths.of(s.force)
        );
    }
    let _ = writeln!(out, "</g>");
}

/// One legend entry: a line sample (colour, width) and its label.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendEntry {
    /// Line colour.
    pub colour: (u8, u8, u8),
    /// Line width (px).
    pub width: f64,
    /// Label.
    pub label: String,
}

/// Legend entries of a network: the colours, then three widths (f_s/4, f_s/2, ≥ f_s).
pub fn legend(net: &Network, widths: &Widths) -> (String, Vec<LegendEntry>) {
    if !net.has_forces() {
        return (
            "contacts".into(),
            vec![LegendEntry {
                colour: TOUCHING,
                width: 1.0,
                label: "touching (no forces yet)".into(),
            }],
        );
    }
    let (nc, nt) = net.segments.iter().fold((0, 0), |(c, t), s| match s.force {
        Some(f) if f < 0.0 => (c, t + 1),
        Some(_) => (c + 1, t),
        None => (c, t),
    });
    let s = widths.scale;
    let u = &net.unit;
    let mut v = vec![
        LegendEntry {
            colour: COMPRESSIVE,
            width: widths.max,
            label: format!("compressive ({nc})"),
        },
        LegendEntry {
            colour: TENSILE,
            width: widths.max,
            label: format!("tensile, cohesive ({nt})"),
        },
    ];
    for (k, f) in [0.25 * s, 0.5 * s, s].into_iter().enumerate() {
        // Round numbers in shortest form (0.25, 0.5, 1, 2.5e-5): three significant digits.
        let lab = format!("{}", format!("{f:.2e}").parse::<f64>().unwrap_or(f));
        v.push(LegendEntry {
            colour: (60, 60, 60),
            width: widths.of(Some(f)),
            label: if k == 2 {
                format!(">= {lab} {u}")
            } else {
                format!("{lab} {u}")
            },
        });
    }
    ("normal force, width ~ |f_n|".into(), v)
}
