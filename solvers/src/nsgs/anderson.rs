//! Anderson acceleration (type II) of the sweep, seen as a fixed-point map `x ↦ g(x)`.
//!
//! With `f_k = g(x_k) − x_k` and the last `m` differences `ΔF = [f_{i+1} − f_i]`,
//! `ΔG = [g_{i+1} − g_i]`, the next iterate is
//!
//! ```text
//!   γ = argmin_γ |f_k − ΔF γ|²,      x_{k+1} = Π_K(g_k − ΔG γ),
//! ```
//!
//! (Walker & Ni 2011, type II), with `γ` from the normal equations `(ΔFᵀΔF + λ I) γ = ΔFᵀ f_k`
//! (a tiny Tikhonov term `λ = 1e-12 · trace`; the Gram matrix is kept in a ring and updated
//! by one column per iteration, so a step costs `m + 2` vector passes). `Π_K` projects each
//! contact onto its cone, since the extrapolation can leave it.
//!
//! **Safeguard.** The map is nonsmooth (a contact changing state breaks the secant model), so
//! an extrapolated iterate is kept only if the sweep from it has a smaller fixed-point
//! residual than the one it came from, `|f_{k+1}| < |f_k|`; otherwise the solve goes back to
//! the plain sweep's output `g_k` and the history is cleared (a restart). A rejection costs one
//! sweep, and the next two steps are plain sweeps ([`COOLDOWN`]). Without that pause one
//! planted sliding problem (`torture::generate(Sliding, 2)`) alternated extrapolation and
//! rejection and stalled at 3.5e-3 where plain NSGS converges in 1769 sweeps; with a pause of
//! `m` = 5 steps the recorded N = 1000 kneading steps took 855–1043 sweeps against 158–302
//! with 2 (three steps, tol 1e-4; `notes/fast-solver.md`). Two is the shortest pause that
//! solves the planted problem.

/// Plain steps after a rejection before the next extrapolation (see the module docs).
pub(crate) const COOLDOWN: usize = 2;

/// History of one solve's Anderson steps (buffers reused across solves).
#[derive(Clone, Debug, Default)]
pub(crate) struct Anderson {
    /// Depth `m`.
    depth: usize,
    /// Ring of `ΔF` and `ΔG` columns (flattened impulses).
    df: Vec<Vec<f64>>,
    dg: Vec<Vec<f64>>,
    /// Gram matrix of the `ΔF` ring (`gram[i][j]`, ring slots).
    gram: Vec<Vec<f64>>,
    /// Columns in the ring and the slot of the newest.
    len: usize,
    head: usize,
    /// Last `f` and `g` (flattened), and whether they are set.
    f_prev: Vec<f64>,
    g_prev: Vec<f64>,
    have_prev: bool,
    /// Scratch: the current `f`.
    f: Vec<f64>,
    /// Plain steps left before the next extrapolation (set by a rejection).
    cooldown: usize,
    /// Steps extrapolated and rejected (diagnostics).
    pub extrapolated: usize,
    pub rejected: usize,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn flat(r: &[[f64; 3]]) -> impl Iterator<Item = f64> + '_ {
    r.iter().flatten().copied()
}

impl Anderson {
    /// Start a solve of `n` contacts with depth `depth ≥ 1`.
    pub fn reset(&mut self, depth: usize, n: usize) {
        self.depth = depth;
        let len = 3 * n;
        for v in [&mut self.f_prev, &mut self.g_prev, &mut self.f] {
            v.clear();
            v.resize(len, 0.0);
        }
        self.df.resize(depth, Vec::new());
        self.dg.resize(depth, Vec::new());
        for v in self.df.iter_mut().chain(self.dg.iter_mut()) {
            v.clear();
            v.resize(len, 0.0);
        }
        self.gram = vec![vec![0.0; depth]; depth];
        self.len = 0;
        self.head = 0;
        self.have_prev = false;
        self.cooldown = 0;
        self.extrapolated = 0;
        self.rejected = 0;
    }

    /// Forget the history (after an outside change of the iterate).
    pub fn restart(&mut self) {
        self.len = 0;
        self.have_prev = false;
    }

    /// A rejected extrapolation: forget the history and take [`COOLDOWN`] plain steps before
    /// extrapolating again.
    pub fn reject(&mut self) {
        self.restart();
        self.cooldown = COOLDOWN;
        self.rejected += 1;
    }

    /// The plain sweep's output of the last step, `g_k`, into `r`.
    pub fn restore(&self, r: &mut [[f64; 3]]) {
        for (x, g) in r.iter_mut().zip(self.g_prev.chunks_exact(3)) {
            *x = [g[0], g[1], g[2]];
        }
    }

    /// One step: `x` was the iterate before the sweep, `g` (in `r`) its sweep. Records the
    /// differences and overwrites `r` with the extrapolated iterate (unprojected); returns
    /// false when there is no history yet (then `r` stays `g`).
    pub fn step(&mut self, x: &[[f64; 3]], r: &mut [[f64; 3]]) -> bool {
        for ((fi, gi), xi) in self.f.iter_mut().zip(flat(r)).zip(flat(x)) {
            *fi = gi - xi;
        }
        if self.have_prev {
            // New columns Δf = f − f_prev, Δg = g − g_prev in the next ring slot.
            let slot = if self.len == 0 {
                0
            } else {
                (self.head + 1) % self.depth
            };
            for (((d, f), fp), (e, (g, gp))) in self.df[slot]
                .iter_mut()
                .zip(&self.f)
                .zip(&self.f_prev)
                .zip(self.dg[slot].iter_mut().zip(flat(r).zip(&self.g_prev)))
            {
                *d = f - fp;
                *e = g - gp;
            }
            self.head = slot;
            self.len = (self.len + 1).min(self.depth);
            for i in 0..self.depth {
                if i < self.len || i == slot {
                    let v = dot(&self.df[slot], &self.df[i]);
                    self.gram[slot][i] = v;
                    self.gram[i][slot] = v;
                }
            }
        }
        self.f_prev.copy_from_slice(&self.f);
        for (gp, g) in self.g_prev.iter_mut().zip(flat(r)) {
            *gp = g;
        }
        self.have_prev = true;
        if self.cooldown > 0 {
            self.cooldown -= 1;
            return false;
        }
        if self.len == 0 {
            return false;
        }
        // Ring slots in use: with a full ring all of them, else 0..len.
        let slots: Vec<usize> = (0..self.len).collect();
        let m = slots.len();
        let mut a = vec![vec![0.0; m + 1]; m];
        let trace: f64 = slots.iter().map(|&i| self.gram[i][i]).sum();
        for (p, &i) in slots.iter().enumerate() {
            for (q, &j) in slots.iter().enumerate() {
                a[p][q] = self.gram[i][j];
            }
            a[p][p] += 1e-12 * trace;
            a[p][m] = dot(&self.df[i], &self.f);
        }
        let Some(gamma) = solve_dense(a) else {
            return false;
        };
        if !gamma.iter().all(|g| g.is_finite()) {
            return false;
        }
        for (k, x) in r.iter_mut().enumerate() {
            for (c, xc) in x.iter_mut().enumerate() {
                let idx = 3 * k + c;
                let mut s = self.g_prev[idx];
                for (p, &i) in slots.iter().enumerate() {
                    s -= gamma[p] * self.dg[i][idx];
                }
                *xc = s;
            }
        }
        self.extrapolated += 1;
        true
    }
}

/// Gaussian elimination with partial pivoting of the augmented `m × (m+1)` system.
fn solve_dense(mut a: Vec<Vec<f64>>) -> Option<Vec<f64>> {
    let m = a.len();
    for c in 0..m {
        let p = (c..m).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c] == 0.0 || !a[p][c].is_finite() {
            return None;
        }
        a.swap(c, p);
        for i in c + 1..m {
            let f = a[i][c] / a[c][c];
            for k in c..=m {
                a[i][k] -= f * a[c][k];
            }
        }
    }
    let mut x = vec![0.0; m];
    for c in (0..m).rev() {
        let mut s = a[c][m];
        for k in c + 1..m {
            s -= a[c][k] * x[k];
        }
        x[c] = s / a[c][c];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a linear contraction `g(x) = A x + b` Anderson reaches the fixed point much faster
    /// than the plain iteration.
    #[test]
    fn accelerates_a_linear_contraction() {
        let n = 4;
        let g = |x: &[[f64; 3]]| -> Vec<[f64; 3]> {
            (0..n)
                .map(|k| {
                    let mut y = [0.0; 3];
                    for c in 0..3 {
                        let i = 3 * k + c;
                        let prev = if i > 0 {
                            x[(i - 1) / 3][(i - 1) % 3]
                        } else {
                            0.0
                        };
                        y[c] = 0.95 * x[k][c] + 0.04 * prev + 1.0;
                    }
                    y
                })
                .collect()
        };
        let fixed_point_residual = |x: &[[f64; 3]]| {
            let y = g(x);
            flat(&y)
                .zip(flat(x))
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        };
        let run = |depth: usize| {
            let mut aa = Anderson::default();
            aa.reset(depth, n);
            let mut x = vec![[0.0; 3]; n];
            for _ in 0..30 {
                let mut r = g(&x);
                aa.step(&x, &mut r);
                x = r;
            }
            fixed_point_residual(&x)
        };
        let mut plain = vec![[0.0; 3]; n];
        for _ in 0..30 {
            plain = g(&plain);
        }
        let ep = fixed_point_residual(&plain);
        // Depth 5 on a 12-dimensional non-normal map: far ahead of the plain iteration.
        let e5 = run(5);
        assert!(e5 < 1e-3 * ep, "depth 5 {e5:e}, plain {ep:e}");
        // Depth ≥ dimension: type II Anderson on a linear map is GMRES, exact in ≤ 13 steps up
        // to the round-off of the normal equations (measured 1.3e-8).
        let e12 = run(12);
        assert!(
            e12 < 1e-6 && e12 < 1e-2 * e5,
            "depth 12 {e12:e}, plain {ep:e}"
        );
    }
}
