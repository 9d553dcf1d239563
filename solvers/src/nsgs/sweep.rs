//! The Gauss–Seidel sweeps over both operator forms, on flat precomputed per-contact data.
//!
//! Jacobian form (the fast path): the body velocities `v = v_free + M⁻¹ Hᵀ r̃` are kept and,
//! after each local solve, updated by the increment, `v_i += G_{α,i} Δr`, `G = M⁻¹ Hᵀ`. Visiting
//! contact α costs its rows' products with the two bodies' velocities (`u_α = H_α v + b_α`),
//! the local solve with `q_loc = u_α − W_αα r̃_α`, and the update.
//!
//! Delassus form: `u_α = q_α + Σ_β W_αβ r̃_β` from the stored block row.

use super::local::LocalBlock;
use crate::problem::{ContactLaw, DOF, DelassusOp, JacobianOp};

/// Per-contact data of the Jacobian form, laid out contiguously for one visit.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct JacContact {
    /// Jacobian rows (absent rows zero): `h[row][k]`, k < 3 body i, k ≥ 3 body j.
    pub h: [[f64; 6]; 3],
    /// `G = M⁻¹ Hᵀ`, stored per dof: `g[k][row] = m⁻¹_k h[row][k]`.
    pub g: [[f64; 3]; 6],
    /// Constant term `b` (absent rows zero).
    pub b: [f64; 3],
    /// First dof of body i and of body j.
    pub di: u32,
    /// First dof of body j.
    pub dj: u32,
}

/// Reusable buffers of the solver (kept in [`super::Nsgs`] across solves).
#[derive(Clone, Debug, Default)]
pub(crate) struct Workspace {
    pub laws: Vec<ContactLaw>,
    pub blocks: Vec<LocalBlock>,
    pub hints: Vec<u8>,
    /// `|q_α|²`.
    pub qnorm2: Vec<f64>,
    pub jac: Vec<JacContact>,
    pub v: Vec<f64>,
    /// Delassus form: masked blocks and the index of each diagonal block.
    pub wblocks: Vec<[[f64; 3]; 3]>,
    pub diag: Vec<usize>,
    pub order: Vec<u32>,
    /// `|e_α|²` at the last visit of each contact (Jacobian form).
    pub e2: Vec<f64>,
    /// Whether each body moves (some inverse mass > 0); walls do not couple their contacts.
    pub dynamic: Vec<bool>,
    /// Contacts of each body (CSR), built on the first focus of a solve.
    pub adj_ptr: Vec<u32>,
    pub adj: Vec<u32>,
    /// The focus list and a visit stamp per contact to build it without duplicates.
    pub focus: Vec<u32>,
    pub stamp: Vec<u32>,
    pub stamp_now: u32,
}

#[inline(always)]
fn norm3_sq(x: &[f64; 3]) -> f64 {
    x[0] * x[0] + x[1] * x[1] + x[2] * x[2]
}

#[inline(always)]
fn mask(x: [f64; 3], m: &[f64; 3]) -> [f64; 3] {
    [x[0] * m[0], x[1] * m[1], x[2] * m[2]]
}

impl Workspace {
    /// Precompute the Jacobian form's per-contact data and the initial velocities.
    pub fn setup_jacobian(&mut self, laws: &[ContactLaw], j: &JacobianOp, r: &[[f64; 3]]) {
        let nc = laws.len();
        self.common(laws);
        self.jac.clear();
        self.jac.reserve(nc);
        for a in 0..nc {
            let m = laws[a].rows.mask();
            let [bi, bj] = j.bodies[a];
            let (di, dj) = (bi as usize * DOF, bj as usize * DOF);
            let mut c = JacContact {
                di: di as u32,
                dj: dj as u32,
                ..Default::default()
            };
            for row in 0..3 {
                for k in 0..6 {
                    c.h[row][k] = j.jac[a][row][k] * m[row];
                }
                c.b[row] = j.b[a][row] * m[row];
            }
            for k in 0..6 {
                let im = if k < DOF {
                    j.inv_mass[di + k]
                } else {
                    j.inv_mass[dj + k - DOF]
                };
                for row in 0..3 {
                    c.g[k][row] = im * c.h[row][k];
                }
            }
            let mut w = [[0.0; 3]; 3];
            for (r1, wrow) in w.iter_mut().enumerate() {
                for (r2, x) in wrow.iter_mut().enumerate() {
                    *x = (0..6).map(|k| c.h[r1][k] * c.g[k][r2]).sum();
                }
            }
            self.blocks.push(LocalBlock::new(&laws[a], &w));
            // |q_α| with q = H v_free + b.
            let q = contact_velocity(&c, &j.v_free);
            self.qnorm2.push(norm3_sq(&q));
            self.jac.push(c);
        }
        self.e2.clear();
        self.e2.resize(nc, 0.0);
        let nb = j.inv_mass.len() / DOF;
        self.dynamic.clear();
        self.dynamic
            .extend((0..nb).map(|b| j.inv_mass[b * DOF..(b + 1) * DOF].iter().any(|&m| m > 0.0)));
        self.adj_ptr.clear();
        self.v.clear();
        self.v.extend_from_slice(&j.v_free);
        for a in 0..nc {
            let ra = mask(r[a], &laws[a].rows.mask());
            apply_increment(&self.jac[a], &mut self.v, &ra);
        }
    }

    /// Recompute the body velocities `v = v_free + M⁻¹ Hᵀ r̃` after `r` was changed outside a
    /// sweep (an extrapolation).
    pub fn resync_jacobian(&mut self, j: &JacobianOp, r: &[[f64; 3]]) {
        self.v.clear();
        self.v.extend_from_slice(&j.v_free);
        for (c, ra) in self.jac.iter().zip(r) {
            apply_increment(c, &mut self.v, ra);
        }
    }

    /// Precompute the Delassus form's masked blocks and diagonal positions.
    pub fn setup_delassus(&mut self, laws: &[ContactLaw], d: &DelassusOp) {
        let nc = laws.len();
        self.common(laws);
        self.wblocks.clear();
        self.diag.clear();
        for a in 0..nc {
            let ma = laws[a].rows.mask();
            for k in d.row_ptr[a]..d.row_ptr[a + 1] {
                let b = d.cols[k] as usize;
                let mb = laws[b].rows.mask();
                let mut blk = d.blocks[k];
                for r1 in 0..3 {
                    for r2 in 0..3 {
                        blk[r1][r2] *= ma[r1] * mb[r2];
                    }
                }
                if b == a {
                    self.diag.push(k);
                    self.blocks.push(LocalBlock::new(&laws[a], &blk));
                }
                self.wblocks.push(blk);
            }
            self.qnorm2.push(norm3_sq(&mask(d.q[a], &ma)));
        }
    }

    /// Initial case hints from the starting impulses (a pure function of the inputs, so that a
    /// reused solver gives the same bits as a fresh one).
    pub fn init_hints(&mut self, r: &[[f64; 3]]) {
        self.hints.clear();
        self.hints
            .extend(self.blocks.iter().zip(r).map(|(b, x)| b.case_of(x)));
    }

    fn common(&mut self, laws: &[ContactLaw]) {
        self.laws.clear();
        self.laws.extend_from_slice(laws);
        self.blocks.clear();
        self.qnorm2.clear();
        self.hints.clear();
    }
}

/// `u_α = H_α v + b_α`.
#[inline(always)]
pub(crate) fn contact_velocity(c: &JacContact, v: &[f64]) -> [f64; 3] {
    let (di, dj) = (c.di as usize, c.dj as usize);
    let vi = &v[di..di + DOF];
    let vj = &v[dj..dj + DOF];
    let mut u = c.b;
    for (row, ur) in u.iter_mut().enumerate() {
        let h = &c.h[row];
        *ur +=
            h[0] * vi[0] + h[1] * vi[1] + h[2] * vi[2] + h[3] * vj[0] + h[4] * vj[1] + h[5] * vj[2];
    }
    u
}

/// `v += M⁻¹ H_αᵀ Δr` on the two bodies of contact α.
#[inline(always)]
pub(crate) fn apply_increment(c: &JacContact, v: &mut [f64], dr: &[f64; 3]) {
    let (di, dj) = (c.di as usize, c.dj as usize);
    for k in 0..DOF {
        let g = &c.g[k];
        v[di + k] += g[0] * dr[0] + g[1] * dr[1] + g[2] * dr[2];
    }
    for k in 0..DOF {
        let g = &c.g[DOF + k];
        v[dj + k] += g[0] * dr[0] + g[1] * dr[1] + g[2] * dr[2];
    }
}

/// Result of one sweep.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SweepResult {
    /// Largest squared natural-map norm `|e_α|²` seen at the visits.
    pub emax2: f64,
    /// Largest `max(|r̃_α|, |u_α|, |q_α|)²` seen at the visits.
    pub scale2: f64,
    /// A contact whose local solution was not finite.
    pub failed: Option<usize>,
}

/// `|e|²` of the exact-law natural map `e = r − Π_K(r − û)` of one contact, specialised from
/// [`crate::cone::natural_map`] (same projection: the root of the convex piecewise quadratic in
/// the normal component, found by testing its regimes, with precomputed divisors).
/// Absent rows have zero coefficient and zero `r`, `u`. A bounded normal impulse clamps the
/// root at `cap` (the minimiser of the convex quadratic over `[0, cap]`).
#[inline(always)]
pub(crate) fn natural_map_sq(blk: &LocalBlock, r: &[f64; 3], u: &[f64; 3]) -> f64 {
    let (mu, mr) = (blk.mu, blk.mr);
    let a = r[0] - (u[0] + mu * u[1].abs() + mr * u[2].abs());
    let (b, c) = (r[1] - u[1], r[2] - u[2]);
    let (ab, ac) = (b.abs(), c.abs());
    let total = a + mu * ab + mr * ac;
    let s = if total <= 0.0 {
        // Polar cone: projects to the apex.
        return r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    } else if ab <= mu * a && ac <= mr * a && a <= blk.cap {
        // Inside the cone: Π(x) = x, e = r − x.
        let (en, et, er) = (r[0] - a, r[1] - b, r[2] - c);
        return en * en + et * et + er * er;
    } else {
        let s_all = total * blk.inv_den[0];
        if mu * s_all <= ab && mr * s_all <= ac {
            s_all
        } else {
            let s_t = (a + mu * ab) * blk.inv_den[1];
            if mu * s_t <= ab && mr * s_t >= ac {
                s_t
            } else {
                let s_r = (a + mr * ac) * blk.inv_den[2];
                if mr * s_r <= ac && mu * s_r >= ab {
                    s_r
                } else {
                    a
                }
            }
        }
    };
    let s = s.max(0.0).min(blk.cap);
    let pt = crate::cone::clamp_abs(b, mu * s);
    let pr = crate::cone::clamp_abs(c, mr * s);
    let (en, et, er) = (r[0] - s, r[1] - pt, r[2] - pr);
    en * en + et * et + er * er
}

/// Visit one contact given its current velocity `u` and impulse `r` (masked): returns `|e|²`,
/// the squared scale `max(|r|², |u|², |q|²)` and the new (relaxed) impulse.
#[inline(always)]
fn visit(
    blk: &LocalBlock,
    hint: &mut u8,
    qn2: f64,
    u: [f64; 3],
    r: [f64; 3],
    omega: f64,
) -> (f64, f64, [f64; 3]) {
    let e2 = natural_map_sq(blk, &r, &u);
    let scale2 = norm3_sq(&r).max(norm3_sq(&u)).max(qn2);
    let w = &blk.w;
    let qloc = [
        u[0] - (w[0][0] * r[0] + w[0][1] * r[1] + w[0][2] * r[2]),
        u[1] - (w[1][0] * r[0] + w[1][1] * r[1] + w[1][2] * r[2]),
        u[2] - (w[2][0] * r[0] + w[2][1] * r[1] + w[2][2] * r[2]),
    ];
    let rl = blk.solve(qloc, hint);
    let rn = if omega == 1.0 {
        rl
    } else {
        [
            (1.0 - omega) * r[0] + omega * rl[0],
            (1.0 - omega) * r[1] + omega * rl[1],
            (1.0 - omega) * r[2] + omega * rl[2],
        ]
    };
    (e2, scale2, rn)
}

impl Workspace {
    /// Visit contact `a` of the Jacobian form; false if its local solution is not finite.
    #[inline(always)]
    fn visit_jacobian(
        &mut self,
        a: usize,
        r: &mut [[f64; 3]],
        omega: f64,
        res: &mut SweepResult,
    ) -> bool {
        let c = &self.jac[a];
        let u = contact_velocity(c, &self.v);
        let ra = r[a];
        let (e2, scale2, rn) = visit(
            &self.blocks[a],
            &mut self.hints[a],
            self.qnorm2[a],
            u,
            ra,
            omega,
        );
        if !(rn[0].is_finite() && rn[1].is_finite() && rn[2].is_finite() && e2.is_finite()) {
            res.failed = Some(a);
            return false;
        }
        self.e2[a] = e2;
        res.emax2 = res.emax2.max(e2);
        res.scale2 = res.scale2.max(scale2);
        let dr = [rn[0] - ra[0], rn[1] - ra[1], rn[2] - ra[2]];
        apply_increment(c, &mut self.v, &dr);
        r[a] = rn;
        true
    }

    /// One sweep of the Jacobian form in the order `order` (or 0..n if not `permuted`).
    pub fn sweep_jacobian(
        &mut self,
        r: &mut [[f64; 3]],
        omega: f64,
        permuted: bool,
    ) -> SweepResult {
        let mut res = SweepResult::default();
        for i in 0..r.len() {
            let a = if permuted { self.order[i] as usize } else { i };
            if !self.visit_jacobian(a, r, omega, &mut res) {
                break;
            }
        }
        res
    }

    /// Focus (Jacobian form): collect the contacts whose `|e_α|²` at their last visit exceeds
    /// `thr2`, with `rings` rings of neighbours (contacts sharing a moving body), into the
    /// focus list. Returns false (empty list) when no contact is above the threshold or more
    /// than a quarter are: then the error is spread out and full sweeps are the right tool.
    pub fn build_focus(&mut self, thr2: f64, rings: usize) -> bool {
        let nc = self.jac.len();
        self.focus.clear();
        self.focus
            .extend((0..nc as u32).filter(|&a| self.e2[a as usize] > thr2));
        let hot = self.focus.len();
        if hot == 0 || 4 * hot > nc {
            self.focus.clear();
            return false;
        }
        if self.adj_ptr.is_empty() {
            let nb = self.dynamic.len();
            let mut count = vec![0u32; nb + 1];
            for c in &self.jac {
                for d in [c.di, c.dj] {
                    let b = d as usize / DOF;
                    if self.dynamic[b] {
                        count[b + 1] += 1;
                    }
                }
            }
            for b in 0..nb {
                count[b + 1] += count[b];
            }
            self.adj.clear();
            self.adj.resize(count[nb] as usize, 0);
            let mut fill = count.clone();
            for (a, c) in self.jac.iter().enumerate() {
                for d in [c.di, c.dj] {
                    let b = d as usize / DOF;
                    if self.dynamic[b] {
                        self.adj[fill[b] as usize] = a as u32;
                        fill[b] += 1;
                    }
                }
            }
            self.adj_ptr = count;
            self.stamp.clear();
            self.stamp.resize(nc, 0);
            self.stamp_now = 0;
        }
        self.stamp_now = self.stamp_now.wrapping_add(1);
        if self.stamp_now == 0 {
            self.stamp.fill(0);
            self.stamp_now = 1;
        }
        let now = self.stamp_now;
        for &a in &self.focus {
            self.stamp[a as usize] = now;
        }
        let mut start = 0;
        for _ in 0..rings {
            let end = self.focus.len();
            for i in start..end {
                let c = self.jac[self.focus[i] as usize];
                for d in [c.di, c.dj] {
                    let b = d as usize / DOF;
                    if !self.dynamic[b] {
                        continue;
                    }
                    for k in self.adj_ptr[b]..self.adj_ptr[b + 1] {
                        let n = self.adj[k as usize];
                        if self.stamp[n as usize] != now {
                            self.stamp[n as usize] = now;
                            self.focus.push(n);
                        }
                    }
                }
            }
            start = end;
        }
        // Visit in index order (the order of the full sweeps).
        self.focus.sort_unstable();
        true
    }

    /// One sweep over the focus list (Jacobian form).
    pub fn sweep_focus(&mut self, r: &mut [[f64; 3]], omega: f64) -> SweepResult {
        let mut res = SweepResult::default();
        let list = std::mem::take(&mut self.focus);
        for &a in &list {
            if !self.visit_jacobian(a as usize, r, omega, &mut res) {
                break;
            }
        }
        self.focus = list;
        res
    }

    /// One sweep of the Delassus form.
    pub fn sweep_delassus(
        &mut self,
        d: &DelassusOp,
        r: &mut [[f64; 3]],
        omega: f64,
        random: bool,
    ) -> SweepResult {
        let mut res = SweepResult {
            emax2: 0.0,
            scale2: 0.0,
            failed: None,
        };
        let nc = r.len();
        for i in 0..nc {
            let a = if random { self.order[i] as usize } else { i };
            let mut u = [0.0; 3];
            for k in d.row_ptr[a]..d.row_ptr[a + 1] {
                let rb = &r[d.cols[k] as usize];
                let blk = &self.wblocks[k];
                for (row, ur) in u.iter_mut().enumerate() {
                    *ur += blk[row][0] * rb[0] + blk[row][1] * rb[1] + blk[row][2] * rb[2];
                }
            }
            let m = self.laws[a].rows.mask();
            let q = mask(d.q[a], &m);
            let u = [u[0] + q[0], u[1] + q[1], u[2] + q[2]];
            let (e2, scale2, rn) = visit(
                &self.blocks[a],
                &mut self.hints[a],
                self.qnorm2[a],
                u,
                r[a],
                omega,
            );
            if !(rn[0].is_finite() && rn[1].is_finite() && rn[2].is_finite() && e2.is_finite()) {
                res.failed = Some(a);
                return res;
            }
            res.emax2 = res.emax2.max(e2);
            res.scale2 = res.scale2.max(scale2);
            r[a] = rn;
        }
        res
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Rows;
    use crate::cone::natural_map;
    use crate::rng::SplitMix64;

    #[test]
    fn specialised_natural_map_matches_the_cone_module() {
        let mut rng = SplitMix64(3);
        let w = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for it in 0..100_000 {
            let rows = [Rows::N, Rows::NT, Rows::NR, Rows::NTR][it % 4];
            let coef = |rng: &mut SplitMix64| {
                if rng.below(4) == 0 {
                    0.0
                } else {
                    2.0 * rng.unit()
                }
            };
            let law = ContactLaw {
                rows,
                mu: if rows.has_t() { coef(&mut rng) } else { 0.0 },
                mu_r: if rows.has_r() { coef(&mut rng) } else { 0.0 },
                cohesion: 0.0,
                cap: f64::INFINITY,
            };
            let m = rows.mask();
            let mut x = || {
                if rng.below(8) == 0 {
                    0.0
                } else {
                    4.0 * rng.unit() - 2.0
                }
            };
            let r = mask([x(), x(), x()], &m);
            let u = mask([x(), x(), x()], &m);
            let blk = LocalBlock::new(&law, &w);
            let e = natural_map(&law, r, u, true);
            let (want, got) = (norm3_sq(&e), natural_map_sq(&blk, &r, &u));
            assert!(
                (want - got).abs() <= 1e-13 * (1.0 + want),
                "law {law:?} r {r:?} u {u:?}: {want:e} vs {got:e}"
            );
        }
    }
}
