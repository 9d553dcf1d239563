//! Broad phase: a uniform cell grid over the disc centres, O(N) per step.
//!
//! Cells are squares of side `s ≥ 2 R_max + alert`, so two discs whose gap is at most the alert
//! distance (centre distance ≤ R_i + R_j + alert ≤ s) lie in the same or in neighbouring cells.
//! The grid spans the bounding box of the centres; if that box is very large compared with the
//! number of discs (a few discs flew far away), `s` is enlarged so that the grid never has more
//! than about `4N` cells — still correct, only less selective.
//!
//! Discs are put in cells by a counting sort in index order, and for every disc `i` the
//! candidates `j > i` of its 3×3 neighbourhood are sorted, so the output pairs come out sorted
//! by `(i, j)`: the result is deterministic and independent of any hashing.

/// Reusable grid storage (allocation is kept across steps).
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    cell_of: Vec<u32>,
    start: Vec<u32>,
    items: Vec<u32>,
    scratch: Vec<u32>,
}

impl CellGrid {
    /// Empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// All pairs `(i, j)`, `i < j`, whose centre distance is at most `r_i + r_j + alert`,
    /// sorted by `(i, j)`, appended to `out` (which is cleared first).
    pub fn candidate_pairs(
        &mut self,
        x: &[f64],
        y: &[f64],
        r: &[f64],
        alert: f64,
        out: &mut Vec<(u32, u32)>,
    ) {
        out.clear();
        let n = x.len();
        if n < 2 {
            return;
        }
        let rmax = r.iter().copied().fold(0.0, f64::max);
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for i in 0..n {
            x0 = x0.min(x[i]);
            x1 = x1.max(x[i]);
            y0 = y0.min(y[i]);
            y1 = y1.max(y[i]);
        }
        let mut s = (2.0 * rmax + alert.max(0.0)).max(f64::MIN_POSITIVE);
        let max_cells = 4 * n + 16;
        // Enlarge cells until the grid is not much larger than the number of discs.
        loop {
            let nx = ((x1 - x0) / s).floor() + 1.0;
            let ny = ((y1 - y0) / s).floor() + 1.0;
            if nx * ny <= max_cells as f64 {
                break;
            }
            s *= 2.0;
        }
        let nx = ((x1 - x0) / s).floor() as usize + 1;
        let ny = ((y1 - y0) / s).floor() as usize + 1;
        let cell = |xi: f64, yi: f64| -> (usize, usize) {
            let cx = (((xi - x0) / s) as usize).min(nx - 1);
            let cy = (((yi - y0) / s) as usize).min(ny - 1);
            (cx, cy)
        };
        // ---- counting sort of discs into cells ----
        self.cell_of.clear();
        self.start.clear();
        self.start.resize(nx * ny + 1, 0);
        for i in 0..n {
            let (cx, cy) = cell(x[i], y[i]);
            let c = (cy * nx + cx) as u32;
            self.cell_of.push(c);
            self.start[c as usize + 1] += 1;
        }
        for c in 0..nx * ny {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(n, 0);
        let mut fill: Vec<u32> = self.start[..nx * ny].to_vec();
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            self.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        // ---- neighbourhood search ----
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            let (cx, cy) = (c % nx, c / nx);
            self.scratch.clear();
            for ny_ in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                for nx_ in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                    let cc = ny_ * nx + nx_;
                    for &j in &self.items[self.start[cc] as usize..self.start[cc + 1] as usize] {
                        let ju = j as usize;
                        if ju <= i {
                            continue;
                        }
                        let (dx, dy) = (x[ju] - x[i], y[ju] - y[i]);
                        let reach = r[i] + r[ju] + alert;
                        if dx * dx + dy * dy <= reach * reach {
                            self.scratch.push(j);
                        }
                    }
                }
            }
            self.scratch.sort_unstable();
            out.extend(self.scratch.iter().map(|&j| (i as u32, j)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn grid_finds_exactly_the_brute_force_pairs() {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(7);
        let n = 400;
        let x: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..40.0)).collect();
        let y: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..25.0)).collect();
        let r: Vec<f64> = (0..n).map(|_| rng.random_range(0.3..1.0)).collect();
        for alert in [0.0, 0.05, 0.7] {
            let mut brute = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    let d = ((x[j] - x[i]).powi(2) + (y[j] - y[i]).powi(2)).sqrt();
                    if d <= r[i] + r[j] + alert {
                        brute.push((i as u32, j as u32));
                    }
                }
            }
            let mut g = CellGrid::new();
            let mut out = Vec::new();
            g.candidate_pairs(&x, &y, &r, alert, &mut out);
            assert_eq!(out, brute, "alert {alert}");
            assert!(!brute.is_empty());
        }
    }

    #[test]
    fn far_outlier_does_not_blow_up_the_grid() {
        let x = vec![0.0, 1.9, 1e12];
        let y = vec![0.0, 0.0, -1e12];
        let r = vec![1.0, 1.0, 1.0];
        let mut g = CellGrid::new();
        let mut out = Vec::new();
        g.candidate_pairs(&x, &y, &r, 0.0, &mut out);
        assert_eq!(out, vec![(0, 1)]);
    }
}
