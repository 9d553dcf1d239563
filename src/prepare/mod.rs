//! # Sample preparation
//!
//! The two initial configurations of the paper (§3, Fig. 2 a–b):
//!
//! - [`ballistic`]: a ballistic deposit (Meakin). Discs fall vertically, one at a time, from
//!   random horizontal positions between two side walls and stick where they first touch the
//!   floor or the deposit. Anisotropic but homogeneous; bulk ν ≈ 0.35 (measured, see
//!   `notes/preparation.md`).
//! - [`dla`]: an off-lattice diffusion-limited aggregate (Witten–Sander) grown from a seed disc,
//!   then centred in the smallest enclosing axis-aligned square. Isotropic but inhomogeneous,
//!   fractal dimension ≈ 1.71.
//!
//! Both return a plain [`Sample`] (disc centres and radii plus the box); the engine turns it into
//! a `World`. Lengths are in units of the reference radius r (default discs have radius 1).
//!
//! Randomness comes only from a [`rand::rngs::StdRng`] seeded with `seed_from_u64(seed)`, and
//! every result is produced in a fixed order, so the same parameters and seed give the same
//! bits.

pub mod ballistic;
pub mod dla;

use rand::RngExt;
use rand::rngs::StdRng;
use std::f64::consts::PI;
use thiserror::Error;

/// Errors of the preparation routines: bad input, named with the value that was wrong.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PrepareError {
    /// Fewer than two discs requested.
    #[error("number of discs must be at least 2, got {0}")]
    TooFewDiscs(usize),
    /// More discs than the machine's memory can simulate.
    #[error(transparent)]
    TooLarge(#[from] crate::limits::LimitError),
    /// A radius (or radius range) that is not finite and positive, or min > max.
    #[error("invalid radii: {0}")]
    InvalidRadii(String),
    /// A volume fraction outside (0, 1) or not finite.
    #[error("volume fraction must be in (0, 1), got {0}")]
    InvalidVolumeFraction(f64),
    /// A strain amplitude that is negative or not finite.
    #[error("strain amplitude must be finite and >= 0, got {0}")]
    InvalidAmplitude(f64),
    /// A deposit width that cannot hold the largest disc.
    #[error("deposit width {width} must be finite and at least one disc diameter ({diameter})")]
    InvalidWidth {
        /// The requested width.
        width: f64,
        /// The largest disc diameter.
        diameter: f64,
    },
    /// Any other parameter out of its range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Name of the parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
}

/// One disc of an initial configuration: centre (x, y) and radius r. Angle and velocities are
/// zero at preparation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscInit {
    /// Centre, horizontal.
    pub x: f64,
    /// Centre, vertical.
    pub y: f64,
    /// Radius (> 0).
    pub r: f64,
}

/// An axis-aligned box (the walls of the sample).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rect {
    /// Left wall.
    pub xmin: f64,
    /// Right wall.
    pub xmax: f64,
    /// Bottom wall (the floor of a deposit).
    pub ymin: f64,
    /// Top wall.
    pub ymax: f64,
}

impl Rect {
    /// Width L_x.
    pub fn width(&self) -> f64 {
        self.xmax - self.xmin
    }
    /// Height L_y.
    pub fn height(&self) -> f64 {
        self.ymax - self.ymin
    }
    /// Area L_x L_y.
    pub fn area(&self) -> f64 {
        self.width() * self.height()
    }
    /// Centre of the box.
    pub fn centre(&self) -> (f64, f64) {
        (0.5 * (self.xmin + self.xmax), 0.5 * (self.ymin + self.ymax))
    }
}

/// A prepared configuration: discs and the box that contains them.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The discs, in the order they were placed (for a DLA cluster, `discs[0]` is the seed).
    pub discs: Vec<DiscInit>,
    /// The box; every disc lies inside it (walls touch, never cut, a disc).
    pub bbox: Rect,
}

impl Sample {
    /// Total disc area Σ π r².
    pub fn disc_area(&self) -> f64 {
        disc_area(&self.discs)
    }
    /// Volume (area) fraction ν = Σ π r² / (L_x L_y).
    pub fn volume_fraction(&self) -> f64 {
        self.disc_area() / self.bbox.area()
    }
    /// Deepest disc–disc overlap (max over pairs of r_i + r_j − |x_i − x_j|, 0 if none).
    pub fn max_overlap(&self) -> f64 {
        max_overlap(&self.discs)
    }
    /// Deepest protrusion of a disc through a wall (0 if every disc is inside the box).
    pub fn max_wall_protrusion(&self) -> f64 {
        let b = &self.bbox;
        self.discs.iter().fold(0.0_f64, |m, d| {
            m.max(b.xmin - (d.x - d.r))
                .max((d.x + d.r) - b.xmax)
                .max(b.ymin - (d.y - d.r))
                .max((d.y + d.r) - b.ymax)
        })
    }
}

/// Radius distribution of the discs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Radii {
    /// Every disc has this radius.
    Mono(f64),
    /// Radii uniform in [min, max] (one draw per disc).
    Uniform {
        /// Smallest radius.
        min: f64,
        /// Largest radius.
        max: f64,
    },
}

impl Default for Radii {
    fn default() -> Self {
        Radii::Mono(1.0)
    }
}

impl Radii {
    /// Check that the radii are finite, positive and ordered.
    pub fn validate(&self) -> Result<(), PrepareError> {
        match *self {
            Radii::Mono(r) if r.is_finite() && r > 0.0 => Ok(()),
            Radii::Mono(r) => Err(PrepareError::InvalidRadii(format!(
                "radius {r} is not finite and > 0"
            ))),
            Radii::Uniform { min, max } => {
                if !(min.is_finite() && max.is_finite() && min > 0.0) {
                    Err(PrepareError::InvalidRadii(format!(
                        "range [{min}, {max}] must be finite with min > 0"
                    )))
                } else if min > max {
                    Err(PrepareError::InvalidRadii(format!(
                        "range [{min}, {max}] has min > max"
                    )))
                } else {
                    Ok(())
                }
            }
        }
    }
    /// Smallest possible radius.
    pub fn min(&self) -> f64 {
        match *self {
            Radii::Mono(r) => r,
            Radii::Uniform { min, .. } => min,
        }
    }
    /// Largest possible radius.
    pub fn max(&self) -> f64 {
        match *self {
            Radii::Mono(r) => r,
            Radii::Uniform { max, .. } => max,
        }
    }
    /// Draw `n` radii (for [`Radii::Mono`] no random number is consumed).
    pub fn draw(&self, n: usize, rng: &mut StdRng) -> Vec<f64> {
        match *self {
            Radii::Mono(r) => vec![r; n],
            Radii::Uniform { min, max } => (0..n)
                .map(|_| min + (max - min) * rng.random::<f64>())
                .collect(),
        }
    }
}

/// Σ π r² of a set of discs.
pub fn disc_area(discs: &[DiscInit]) -> f64 {
    discs.iter().map(|d| PI * d.r * d.r).sum()
}

/// Box of the kneading experiment at full amplitude: given the disc area Σ π r², the target
/// volume fraction ν and the strain amplitude A, the rectangle of area Σ π r² / ν with
/// L_x / L_y = e^{2A} (x elongated, y compressed), i.e.
///
/// L_x = √(area · e^{2A}),  L_y = √(area · e^{−2A}).
///
/// (ε_i = ln(L_i / L_0) w.r.t. the square of the same area: ε_x = +A, ε_y = −A.) Returns
/// (L_x, L_y). Used as the default deposition width of a ballistic deposit, so that the
/// uniaxially compacted deposit (compressed in y, the deposition direction) is exactly the
/// kneading rectangle: A = 0.36 for ν = 0.42, A = 0.16 for ν = 0.63 (paper §3).
pub fn kneading_rectangle(
    disc_area: f64,
    nu: f64,
    amplitude: f64,
) -> Result<(f64, f64), PrepareError> {
    if !(disc_area.is_finite() && disc_area > 0.0) {
        return Err(PrepareError::InvalidParameter {
            name: "disc_area",
            value: disc_area,
            reason: "must be finite and > 0",
        });
    }
    check_nu(nu)?;
    if !(amplitude.is_finite() && amplitude >= 0.0) {
        return Err(PrepareError::InvalidAmplitude(amplitude));
    }
    let area = disc_area / nu;
    Ok((
        (area * (2.0 * amplitude).exp()).sqrt(),
        (area * (-2.0 * amplitude).exp()).sqrt(),
    ))
}

/// Kneading amplitude of the paper for a volume fraction: 0.36 at ν = 0.42, 0.16 at ν = 0.63.
/// Other ν have no paper value (None).
pub fn paper_amplitude(nu: f64) -> Option<f64> {
    if (nu - 0.42).abs() < 1e-12 {
        Some(0.36)
    } else if (nu - 0.63).abs() < 1e-12 {
        Some(0.16)
    } else {
        None
    }
}

pub(crate) fn check_nu(nu: f64) -> Result<(), PrepareError> {
    if nu.is_finite() && nu > 0.0 && nu < 1.0 {
        Ok(())
    } else {
        Err(PrepareError::InvalidVolumeFraction(nu))
    }
}

/// At least 2 discs, and no more than the memory can simulate (checked before the sample's
/// arrays are allocated, see [`crate::limits`]).
pub(crate) fn check_n(n: usize) -> Result<(), PrepareError> {
    if n < 2 {
        return Err(PrepareError::TooFewDiscs(n));
    }
    crate::limits::check_discs("number of discs", n)?;
    Ok(())
}

/// Deepest overlap r_i + r_j − |x_i − x_j| over all pairs (0 if none), in O(N) via a cell grid
/// of cell size 2 r_max (so only the 3×3 neighbouring cells can hold an overlapping partner).
pub fn max_overlap(discs: &[DiscInit]) -> f64 {
    if discs.len() < 2 {
        return 0.0;
    }
    let rmax = discs.iter().fold(0.0_f64, |m, d| m.max(d.r));
    let (mut x0, mut y0, mut x1, mut y1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for d in discs {
        x0 = x0.min(d.x);
        y0 = y0.min(d.y);
        x1 = x1.max(d.x);
        y1 = y1.max(d.y);
    }
    // Cells of at least 2 r_max, enlarged until the grid has no more than ~4N cells: a far-out
    // disc (a state file with x = 1e15) must not make the grid allocate by the area.
    let max_cells = 4.0 * discs.len() as f64 + 16.0;
    let mut c = 2.0 * rmax;
    while ((x1 - x0) / c + 1.0) * ((y1 - y0) / c + 1.0) > max_cells {
        c *= 2.0;
    }
    let nx = (((x1 - x0) / c).floor() as usize + 1).max(1);
    let ny = (((y1 - y0) / c).floor() as usize + 1).max(1);
    let cell = |d: &DiscInit| {
        let i = (((d.x - x0) / c).floor() as usize).min(nx - 1);
        let j = (((d.y - y0) / c).floor() as usize).min(ny - 1);
        (i, j)
    };
    // Counting sort of the discs into cells (CSR layout).
    let mut start = vec![0usize; nx * ny + 1];
    for d in discs {
        let (i, j) = cell(d);
        start[j * nx + i + 1] += 1;
    }
    for k in 0..nx * ny {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut idx = vec![0usize; discs.len()];
    for (a, d) in discs.iter().enumerate() {
        let (i, j) = cell(d);
        idx[fill[j * nx + i]] = a;
        fill[j * nx + i] += 1;
    }
    let mut worst = 0.0_f64;
    for (a, d) in discs.iter().enumerate() {
        let (i, j) = cell(d);
        for jj in j.saturating_sub(1)..=(j + 1).min(ny - 1) {
            for ii in i.saturating_sub(1)..=(i + 1).min(nx - 1) {
                for &b in &idx[start[jj * nx + ii]..start[jj * nx + ii + 1]] {
                    if b <= a {
                        continue;
                    }
                    let e = &discs[b];
                    let dist = ((d.x - e.x).powi(2) + (d.y - e.y).powi(2)).sqrt();
                    worst = worst.max(d.r + e.r - dist);
                }
            }
        }
    }
    worst
}

/// Area of the part of a disc (centre height y, radius r) between the horizontal lines
/// y = lo and y = hi (lo ≤ hi): exact circular-segment areas.
pub fn disc_strip_area(y: f64, r: f64, lo: f64, hi: f64) -> f64 {
    // Area of the disc below the line at height h (relative to the centre): r² (θ − sinθ cosθ)
    // with cos θ = −h/r ... written as the integral of 2√(r² − s²) from −r to h.
    let below = |h: f64| {
        let t = (h / r).clamp(-1.0, 1.0);
        r * r * (t * (1.0 - t * t).sqrt() + t.asin() + 0.5 * PI)
    };
    (below(hi - y) - below(lo - y)).max(0.0)
}
