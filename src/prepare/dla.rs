//! # Off-lattice diffusion-limited aggregation (Witten–Sander)
//!
//! A seed disc sits at the origin. Walkers are released one at a time, uniformly on the launch
//! circle of radius R_L = R_c + r + 2 r_max just outside the cluster (R_c = max_j |x_j| + r_j,
//! r the walker's radius), perform a Brownian motion and stick, for good, at their first contact
//! with a cluster disc. In the continuum limit this is exact DLA: the harmonic measure of a
//! circle seen from infinity is uniform, so starting uniformly on any circle enclosing the
//! cluster is the same as starting at infinity.
//!
//! **Walk on circles.** Let g be a lower bound of the walker's gap to the cluster (distance
//! between disc surfaces). The walker's centre can move anywhere in the open disc of radius g
//! without touching, and Brownian motion started at the centre of that disc leaves it at a
//! uniformly distributed point of its circle; so a jump of length g in a uniform random direction
//! is an exact Brownian step. The bound g is the larger of
//!
//! - the far bound ρ − R_c − r (ρ = |x|; the distance to the cluster's bounding circle), and
//! - a local bound from a cell grid (cell size c = 2 r_max): every cell stores the Chebyshev
//!   distance m (in cells, capped at M = 16) to the nearest cell holding a disc centre. Centres
//!   in cells m apart are at least (m − 1) c apart, so g ≥ (m − 1) c − r_max − r. When m ≤ 2 the
//!   exact gap to the discs of the surrounding 5 × 5 cells is used instead, bounded by
//!   2 c − r_max − r for anything further away.
//!
//! When g drops below the minimum step ℓ (default 0.25 r_min) the walker makes steps of fixed
//! length ℓ in uniform random directions (an ordinary off-lattice random walk) and each step is
//! checked against the discs of the 5 × 5 cells for the first contact along the segment
//! (smallest root of |x + t e − x_j| = r + r_j, 0 ≤ t ≤ ℓ); on contact the walker is placed
//! exactly there and sticks. ℓ sets the small-scale structure only; D does not depend on it
//! at the scales measured (notes/preparation.md).
//!
//! **Return from afar.** When a step takes the walker outside the launch circle, to distance
//! ρ > R_L, it is put back on the launch circle at the point where it will first hit it. For 2D
//! Brownian motion started at distance ρ the first-hit angle on the circle R_L (relative to the
//! walker's angle) has the exterior Poisson kernel density
//! (1/2π) (1 − κ²) / (1 + κ² − 2κ cos φ), κ = R_L/ρ: a wrapped Cauchy distribution, sampled as
//! φ = 2 atan( (1 − κ)/(1 + κ) · tan(π (u − ½)) ). Walks in 2D are recurrent, so no walker is
//! killed and no bias is introduced by a kill radius.
//!
//! **Output.** The discs in sticking order (`discs[0]` is the seed), translated so that the
//! smallest enclosing axis-aligned square [0, L]², L = max(width, height) of the discs' bounding
//! box, has the cluster's bounding box centred in it.
//!
//! **Random draws** (one `StdRng::seed_from_u64(seed)`): the N radii first (none for
//! monodisperse discs; the first is the seed's), then, walker after walker, the launch angle and
//! the angles (and return angles) of its steps.

use super::{DiscInit, PrepareError, Radii, Rect, Sample, check_n};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use std::f64::consts::PI;

/// Cap of the Chebyshev distance field, in cells.
const M_CAP: u8 = 16;
/// Marker for an empty cell list.
const NIL: u32 = u32::MAX;

/// Parameters of an off-lattice DLA cluster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlaParams {
    /// Number of discs, the seed included (≥ 2).
    pub n: usize,
    /// Radius distribution.
    pub radii: Radii,
    /// Minimum step length ℓ, as a fraction of the smallest radius, in (0, 1].
    pub min_step: f64,
}

impl DlaParams {
    /// `n` discs of radius 1, minimum step 0.25.
    pub fn new(n: usize) -> Self {
        DlaParams {
            n,
            radii: Radii::default(),
            min_step: 0.25,
        }
    }
}

/// Counters of a growth run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DlaStats {
    /// Walk steps (jumps and small steps) over all walkers.
    pub steps: u64,
    /// Returns to the launch circle.
    pub returns: u64,
    /// Grid rebuilds (the grid grows with the cluster).
    pub rebuilds: u32,
}

/// Grow an off-lattice DLA cluster and centre it in its smallest enclosing square.
/// Deterministic in (`params`, `seed`).
pub fn grow(params: &DlaParams, seed: u64) -> Result<Sample, PrepareError> {
    grow_with_stats(params, seed).map(|(s, _)| s)
}

/// [`grow`], also returning the counters of the run.
pub fn grow_with_stats(params: &DlaParams, seed: u64) -> Result<(Sample, DlaStats), PrepareError> {
    check_n(params.n)?;
    params.radii.validate()?;
    if !(params.min_step.is_finite() && params.min_step > 0.0 && params.min_step <= 1.0) {
        return Err(PrepareError::InvalidParameter {
            name: "min_step",
            value: params.min_step,
            reason: "must be in (0, 1] (a fraction of the smallest radius)",
        });
    }
    let mut rng = StdRng::seed_from_u64(seed);
    let radii = params.radii.draw(params.n, &mut rng);
    let rmax = params.radii.max();
    let ell = params.min_step * params.radii.min();

    let mut stats = DlaStats::default();
    let mut grid = Grid::new(2.0 * rmax, 4.0 * rmax);
    let mut discs: Vec<DiscInit> = Vec::with_capacity(params.n);
    discs.push(DiscInit {
        x: 0.0,
        y: 0.0,
        r: radii[0],
    });
    let mut rc = radii[0]; // cluster radius max |x_j| + r_j
    grid.insert(0, &discs);
    grid.ensure(rc, &discs, &mut stats);

    for &r in &radii[1..] {
        let rl = rc + r + 2.0 * rmax;
        let a = 2.0 * PI * rng.random::<f64>();
        let (mut px, mut py) = (rl * a.cos(), rl * a.sin());
        loop {
            stats.steps += 1;
            let rho = (px * px + py * py).sqrt();
            let far = rho - rc - r;
            let g = far.max(grid.gap_bound(px, py, r, rmax, &discs));
            let a = 2.0 * PI * rng.random::<f64>();
            let (ex, ey) = (a.cos(), a.sin());
            if g > ell {
                px += g * ex;
                py += g * ey;
            } else if let Some((t, j)) = grid.first_hit(px, py, ex, ey, ell, r, &discs) {
                // Contact along the step: place the walker exactly at contact with disc j.
                let (hx, hy) = (px + t * ex, py + t * ey);
                let d = &discs[j];
                let (wx, wy) = (hx - d.x, hy - d.y);
                let s = (r + d.r) / (wx * wx + wy * wy).sqrt();
                let k = discs.len();
                discs.push(DiscInit {
                    x: d.x + s * wx,
                    y: d.y + s * wy,
                    r,
                });
                let nd = &discs[k];
                rc = rc.max((nd.x * nd.x + nd.y * nd.y).sqrt() + r);
                // The new disc is within the margin of the old grid; a rebuild re-inserts all.
                grid.insert(k, &discs);
                grid.ensure(rc, &discs, &mut stats);
                break;
            } else {
                px += ell * ex;
                py += ell * ey;
            }
            let rho = (px * px + py * py).sqrt();
            if rho > rl {
                // Put the walker back where it first hits the launch circle (wrapped Cauchy).
                stats.returns += 1;
                let kappa = rl / rho;
                let u = rng.random::<f64>();
                let phi = 2.0 * ((1.0 - kappa) / (1.0 + kappa) * (PI * (u - 0.5)).tan()).atan();
                let a = py.atan2(px) + phi;
                px = rl * a.cos();
                py = rl * a.sin();
            }
        }
    }
    Ok((centre_in_square(discs), stats))
}

/// Translate the discs so that their bounding box is centred in the smallest enclosing
/// axis-aligned square, placed at [0, L]².
pub fn centre_in_square(mut discs: Vec<DiscInit>) -> Sample {
    let (mut x0, mut y0, mut x1, mut y1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for d in &discs {
        x0 = x0.min(d.x - d.r);
        y0 = y0.min(d.y - d.r);
        x1 = x1.max(d.x + d.r);
        y1 = y1.max(d.y + d.r);
    }
    let side = (x1 - x0).max(y1 - y0);
    let (sx, sy) = (0.5 * side - 0.5 * (x0 + x1), 0.5 * side - 0.5 * (y0 + y1));
    for d in &mut discs {
        d.x += sx;
        d.y += sy;
    }
    Sample {
        discs,
        bbox: Rect {
            xmin: 0.0,
            xmax: side,
            ymin: 0.0,
            ymax: side,
        },
    }
}

/// Number of disc centres within distance ρ of (cx, cy), for each ρ in `radii` (sorted
/// ascending not required).
pub fn mass_radius(discs: &[DiscInit], cx: f64, cy: f64, radii: &[f64]) -> Vec<usize> {
    let mut d2: Vec<f64> = discs
        .iter()
        .map(|d| (d.x - cx).powi(2) + (d.y - cy).powi(2))
        .collect();
    d2.sort_by(f64::total_cmp);
    radii
        .iter()
        .map(|&rho| d2.partition_point(|&x| x <= rho * rho))
        .collect()
}

/// Radius of gyration about the centre of mass (discs weighted by area).
pub fn radius_of_gyration(discs: &[DiscInit]) -> f64 {
    let w: f64 = discs.iter().map(|d| d.r * d.r).sum();
    let cx = discs.iter().map(|d| d.r * d.r * d.x).sum::<f64>() / w;
    let cy = discs.iter().map(|d| d.r * d.r * d.y).sum::<f64>() / w;
    (discs
        .iter()
        .map(|d| d.r * d.r * ((d.x - cx).powi(2) + (d.y - cy).powi(2)))
        .sum::<f64>()
        / w)
        .sqrt()
}

/// Mass–radius fractal dimension: the least-squares slope of ln N(ρ) against ln ρ, N(ρ) the
/// number of disc centres within ρ of the seed `discs[0]`, at `npts` log-spaced radii in
/// [rho_lo, rho_hi].
pub fn mass_radius_dimension(discs: &[DiscInit], rho_lo: f64, rho_hi: f64, npts: usize) -> f64 {
    let (cx, cy) = (discs[0].x, discs[0].y);
    let rhos: Vec<f64> = (0..npts)
        .map(|k| rho_lo * (rho_hi / rho_lo).powf(k as f64 / (npts - 1).max(1) as f64))
        .collect();
    let ns = mass_radius(discs, cx, cy, &rhos);
    let pts: Vec<(f64, f64)> = rhos
        .iter()
        .zip(&ns)
        .map(|(r, &n)| (r.ln(), (n.max(1) as f64).ln()))
        .collect();
    least_squares_slope(&pts)
}

/// Gyration-radius fractal dimension: the discs are in sticking order, so `discs[..k]` is the
/// cluster when it had k discs; returns the least-squares slope of ln k against ln R_g(k) at
/// `npts` log-spaced k in [k_lo, k_hi] (M ∝ R_g^D).
pub fn gyration_dimension(discs: &[DiscInit], k_lo: usize, k_hi: usize, npts: usize) -> f64 {
    let k_lo = k_lo.max(2) as f64;
    let k_hi = k_hi.min(discs.len()) as f64;
    let pts: Vec<(f64, f64)> = (0..npts)
        .map(|i| {
            let k =
                (k_lo * (k_hi / k_lo).powf(i as f64 / (npts - 1).max(1) as f64)).round() as usize;
            (radius_of_gyration(&discs[..k]).ln(), (k as f64).ln())
        })
        .collect();
    least_squares_slope(&pts)
}

fn least_squares_slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Square cell grid centred on the origin: intrusive per-cell lists of disc indices and the
/// capped Chebyshev distance (in cells) to the nearest occupied cell.
struct Grid {
    c: f64,
    half: f64,
    n: usize,
    margin: f64,
    head: Vec<u32>,
    next: Vec<u32>,
    cheb: Vec<u8>,
}

impl Grid {
    fn new(c: f64, half: f64) -> Self {
        let mut g = Grid {
            c,
            half: 0.0,
            n: 0,
            margin: 0.0,
            head: Vec::new(),
            next: Vec::new(),
            cheb: Vec::new(),
        };
        g.margin = (M_CAP as f64 + 4.0) * c;
        g.resize(half.max(g.margin));
        g
    }

    fn resize(&mut self, half: f64) {
        self.n = (2.0 * half / self.c).ceil() as usize;
        self.half = 0.5 * self.n as f64 * self.c;
        self.head = vec![NIL; self.n * self.n];
        self.cheb = vec![M_CAP + 1; self.n * self.n];
        self.next.clear();
    }

    /// Make the grid cover the cluster radius `rc` plus a margin, rebuilding it (1.5× larger,
    /// with all of `discs` re-inserted) when needed.
    fn ensure(&mut self, rc: f64, discs: &[DiscInit], stats: &mut DlaStats) {
        if rc + self.margin <= self.half {
            return;
        }
        stats.rebuilds += 1;
        self.resize(1.5 * (rc + self.margin));
        for k in 0..discs.len() {
            self.insert(k, discs);
        }
    }

    fn cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let i = ((x + self.half) / self.c).floor();
        let j = ((y + self.half) / self.c).floor();
        if i >= 0.0 && j >= 0.0 && (i as usize) < self.n && (j as usize) < self.n {
            Some((i as usize, j as usize))
        } else {
            None
        }
    }

    /// Insert disc `k` (must lie inside the grid; guaranteed by `ensure`).
    fn insert(&mut self, k: usize, discs: &[DiscInit]) {
        let d = &discs[k];
        let (i, j) = self.cell(d.x, d.y).expect("grid covers the cluster");
        if self.next.len() <= k {
            self.next.resize(k + 1, NIL);
        }
        self.next[k] = self.head[j * self.n + i];
        self.head[j * self.n + i] = k as u32;
        let m = M_CAP as usize;
        for jj in j.saturating_sub(m)..=(j + m).min(self.n - 1) {
            let dj = jj.abs_diff(j);
            for ii in i.saturating_sub(m)..=(i + m).min(self.n - 1) {
                let dm = dj.max(ii.abs_diff(i)) as u8;
                let e = &mut self.cheb[jj * self.n + ii];
                if dm < *e {
                    *e = dm;
                }
            }
        }
    }

    /// Call `f` for every disc with centre in the 5 × 5 cells around (x, y).
    fn for_near(&self, i: usize, j: usize, mut f: impl FnMut(usize)) {
        for jj in j.saturating_sub(2)..=(j + 2).min(self.n - 1) {
            for ii in i.saturating_sub(2)..=(i + 2).min(self.n - 1) {
                let mut k = self.head[jj * self.n + ii];
                while k != NIL {
                    f(k as usize);
                    k = self.next[k as usize];
                }
            }
        }
    }

    /// Lower bound of the gap between a walker (centre x, y, radius r) and the cluster from the
    /// grid alone (−∞ outside the grid: the far bound then applies).
    fn gap_bound(&self, x: f64, y: f64, r: f64, rmax: f64, discs: &[DiscInit]) -> f64 {
        let Some((i, j)) = self.cell(x, y) else {
            return f64::NEG_INFINITY;
        };
        let m = self.cheb[j * self.n + i];
        if m >= 3 {
            return (m as f64 - 1.0) * self.c - rmax - r;
        }
        let mut g = 2.0 * self.c - rmax - r;
        self.for_near(i, j, |k| {
            let d = &discs[k];
            let gk = ((x - d.x).powi(2) + (y - d.y).powi(2)).sqrt() - d.r - r;
            if gk < g {
                g = gk;
            }
        });
        g.max(0.0)
    }

    /// First contact of a walker moving from (x, y) along the unit vector (ex, ey) over a
    /// length ≤ `ell`: Some((t, disc index)) with the smallest t, or None.
    #[allow(clippy::too_many_arguments)]
    fn first_hit(
        &self,
        x: f64,
        y: f64,
        ex: f64,
        ey: f64,
        ell: f64,
        r: f64,
        discs: &[DiscInit],
    ) -> Option<(f64, usize)> {
        let (i, j) = self.cell(x, y)?;
        let mut best: Option<(f64, usize)> = None;
        self.for_near(i, j, |k| {
            let d = &discs[k];
            let (wx, wy) = (x - d.x, y - d.y);
            let s = r + d.r;
            let b = wx * ex + wy * ey;
            let cc = wx * wx + wy * wy - s * s;
            let t = if cc <= 0.0 {
                // Already at contact (rounding): a hit now if moving inwards.
                if b < 0.0 { 0.0 } else { return }
            } else {
                let disc = b * b - cc;
                if b >= 0.0 || disc < 0.0 {
                    return;
                }
                // Smallest root, written without cancellation: t = cc / (−b + √disc).
                cc / (-b + disc.sqrt())
            };
            if t <= ell && best.is_none_or(|(tb, kb)| t < tb || (t == tb && k < kb)) {
                best = Some((t, k));
            }
        });
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The wrapped-Cauchy return angle has first circular moment E[cos φ] = κ.
    #[test]
    fn return_angle_moment() {
        let mut rng = StdRng::seed_from_u64(7);
        for &kappa in &[0.3_f64, 0.8, 0.97] {
            let n = 200_000;
            let mut s = 0.0;
            for _ in 0..n {
                let u = rng.random::<f64>();
                let phi = 2.0 * ((1.0 - kappa) / (1.0 + kappa) * (PI * (u - 0.5)).tan()).atan();
                s += phi.cos();
            }
            let m = s / n as f64;
            // Standard error ≤ 1/√n ≈ 0.0022.
            assert!((m - kappa).abs() < 0.01, "kappa {kappa}: E cos = {m}");
        }
    }
}
