//! # Ballistic deposit (Meakin)
//!
//! Discs are dropped one at a time. Disc k has radius r_k (from [`Radii`]) and a horizontal
//! position x_k uniform in [r_k, W − r_k]; it falls vertically from above everything and sticks
//! (is placed and never moves again) at its first contact, with the floor y = 0 or with a disc
//! already deposited. Falling from above, the first contact is the highest of the candidate
//! landing heights:
//!
//! y_k = max( r_k,  max_{j : |x_k − x_j| < r_k + r_j}  y_j + √((r_k + r_j)² − (x_k − x_j)²) ).
//!
//! At that height the falling disc touches the maximising disc (or the floor) and overlaps no
//! other one: for every other j the disc has already passed its upper contact height.
//!
//! **Boundaries: side walls** at x = 0 and x = W, not periodic. This is the box the uniaxial
//! precompaction uses (the side walls stay, the top wall moves down), so the deposit needs no
//! unfolding. A disc falls parallel to the walls and never touches them (except with
//! probability 0), so walls do not catch discs; the walls only restrict x_k.
//!
//! **Efficiency.** Discs are binned into vertical columns of width 2 r_max. A falling disc can
//! only touch discs whose centres lie within r_k + r_max of x_k (a few columns). Each column
//! keeps its discs sorted by height, and is scanned from the top down; the scan stops as soon
//! as y_j + r_k + r_max cannot beat the best landing height found so far. New discs land near
//! the top, so the sorted insertion and the scan are O(1) on average: O(N) in total.
//!
//! **Box.** xmin = 0, xmax = W, ymin = 0 (the floor), ymax = the top of the highest disc.
//!
//! **Width.** [`DepositWidth::Kneading`] (the default) picks W = L_x of
//! [`kneading_rectangle`](super::kneading_rectangle) from the actual radii: after uniaxial
//! compaction in y to the target ν the box is the kneading rectangle at full amplitude,
//! L_x/L_y = e^{2A}.
//!
//! **Random draws** (one `StdRng::seed_from_u64(seed)`): first the N radii (none for
//! monodisperse discs), then the N horizontal positions, in deposition order.

use super::{DiscInit, PrepareError, Radii, Rect, Sample, check_n, check_nu, kneading_rectangle};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use std::f64::consts::PI;

/// How the deposition width W is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DepositWidth {
    /// A fixed width (in units of r).
    Fixed(f64),
    /// W = L_x of the kneading rectangle at full amplitude for the target volume fraction `nu`
    /// and strain amplitude `amplitude` (see [`kneading_rectangle`](super::kneading_rectangle)).
    Kneading {
        /// Target volume fraction after uniaxial compaction.
        nu: f64,
        /// Kneading strain amplitude A (L_x/L_y = e^{2A}).
        amplitude: f64,
    },
}

/// Parameters of a ballistic deposit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallisticParams {
    /// Number of discs (≥ 2).
    pub n: usize,
    /// Radius distribution.
    pub radii: Radii,
    /// Deposition width.
    pub width: DepositWidth,
}

impl BallisticParams {
    /// `n` monodisperse discs of radius 1, width for ν = 0.42 and A = 0.36 (the paper's case).
    pub fn new(n: usize) -> Self {
        BallisticParams {
            n,
            radii: Radii::default(),
            width: DepositWidth::Kneading {
                nu: 0.42,
                amplitude: 0.36,
            },
        }
    }
}

/// Grow a ballistic deposit. Deterministic in (`params`, `seed`).
pub fn deposit(params: &BallisticParams, seed: u64) -> Result<Sample, PrepareError> {
    check_n(params.n)?;
    params.radii.validate()?;
    let mut rng = StdRng::seed_from_u64(seed);
    let radii = params.radii.draw(params.n, &mut rng);
    let rmax = params.radii.max();
    let width = match params.width {
        DepositWidth::Fixed(w) => w,
        DepositWidth::Kneading { nu, amplitude } => {
            check_nu(nu)?;
            let area: f64 = radii.iter().map(|r| PI * r * r).sum();
            kneading_rectangle(area, nu, amplitude)?.0
        }
    };
    if !(width.is_finite() && width >= 2.0 * rmax) {
        return Err(PrepareError::InvalidWidth {
            width,
            diameter: 2.0 * rmax,
        });
    }

    let col_w = 2.0 * rmax;
    let ncol = ((width / col_w).ceil() as usize).max(1);
    let col_of = |x: f64| ((x / col_w).floor().max(0.0) as usize).min(ncol - 1);
    // Per column: indices of the discs whose centre lies in it, sorted by centre height.
    let mut columns: Vec<Vec<u32>> = vec![Vec::new(); ncol];
    let mut discs: Vec<DiscInit> = Vec::with_capacity(params.n);
    let mut top = 0.0_f64;

    for &r in &radii {
        let x = r + (width - 2.0 * r) * rng.random::<f64>();
        let mut best = r; // the floor
        let reach = r + rmax;
        for col in &columns[col_of(x - reach)..=col_of(x + reach)] {
            for &j in col.iter().rev() {
                let d = &discs[j as usize];
                if d.y + reach <= best {
                    break; // sorted by height: nothing lower in this column can beat `best`
                }
                let s = r + d.r;
                let dx = x - d.x;
                if dx.abs() < s {
                    let y = d.y + (s * s - dx * dx).sqrt();
                    if y > best {
                        best = y;
                    }
                }
            }
        }
        let k = discs.len() as u32;
        discs.push(DiscInit { x, y: best, r });
        let col = &mut columns[col_of(x)];
        // Insert sorted by height (stable: ties keep deposition order); usually at the end.
        let pos = col.partition_point(|&j| discs[j as usize].y <= best);
        col.insert(pos, k);
        top = top.max(best + r);
    }
    Ok(Sample {
        discs,
        bbox: Rect {
            xmin: 0.0,
            xmax: width,
            ymin: 0.0,
            ymax: top,
        },
    })
}

/// Surface profile h(x) = the highest point of the deposit above x, sampled at `m` evenly
/// spaced abscissae across the box (midpoints of m equal bins); returns the samples.
pub fn surface_profile(sample: &Sample, m: usize) -> Vec<f64> {
    let b = &sample.bbox;
    let dx = b.width() / m as f64;
    let mut h = vec![b.ymin; m];
    for d in &sample.discs {
        let i0 = (((d.x - d.r - b.xmin) / dx - 0.5).ceil().max(0.0)) as usize;
        let i1 = (((d.x + d.r - b.xmin) / dx - 0.5).floor().max(0.0)) as usize;
        for (i, hi) in h.iter_mut().enumerate().take(i1.min(m - 1) + 1).skip(i0) {
            let xi = b.xmin + (i as f64 + 0.5) * dx;
            let u = xi - d.x;
            if u.abs() <= d.r {
                *hi = hi.max(d.y + (d.r * d.r - u * u).sqrt());
            }
        }
    }
    h
}

/// Mean of [`surface_profile`] with one sample per unit length (at least 16).
pub fn mean_surface_height(sample: &Sample) -> f64 {
    let m = (sample.bbox.width().ceil() as usize).max(16);
    let h = surface_profile(sample, m);
    h.iter().sum::<f64>() / m as f64
}

/// Volume fraction of the horizontal strip lo ≤ y ≤ hi across the whole box width: exact
/// disc-strip intersection areas divided by the strip area.
pub fn strip_density(sample: &Sample, lo: f64, hi: f64) -> f64 {
    let a: f64 = sample
        .discs
        .iter()
        .filter(|d| d.y + d.r > lo && d.y - d.r < hi)
        .map(|d| super::disc_strip_area(d.y, d.r, lo, hi))
        .sum();
    a / (sample.bbox.width() * (hi - lo))
}

/// Bulk density of a deposit: [`strip_density`] over the window
/// [0.2 H̄, 0.7 H̄], H̄ = [`mean_surface_height`] — away from the denser first layers on the
/// floor and from the rough, still open surface zone.
pub fn bulk_density(sample: &Sample) -> f64 {
    let h = mean_surface_height(sample);
    strip_density(
        sample,
        sample.bbox.ymin + 0.2 * h,
        sample.bbox.ymin + 0.7 * h,
    )
}
