//! Exact local solver of one contact: the one-contact CCP with the contact's own Delassus block.
//!
//! Given the diagonal block `W` (symmetric positive definite on the present rows) and the local
//! free velocity `q` (the velocity of the contact with its own impulse removed), find `r` with
//!
//! ```text
//!   u = W r + q,   K ∋ r ⊥ û ∈ K*,   û = u + (μ|u_t| + μ_R|u_r|) e_n.
//! ```
//!
//! Because `K* = { y_n ≥ μ|y_t| + μ_R|y_r| }`, `û ∈ K*` is `u_n ≥ 0`, and `r·û = 0` is a sum of
//! three non-negative terms `r_n u_n + (r_t u_t + μ r_n |u_t|) + (m_r u_r + μ_R r_n |u_r|) = 0`,
//! so the law splits into independent conditions per row:
//!
//! - **open**: `r = 0`, valid iff `q_n ≥ 0`;
//! - otherwise `u_n = 0`, `r_n ≥ 0`, and for each of the tangential row `T` and rolling row `R`
//!   (coefficient `μ_k`) one of
//!   - **stick** `u_k = 0`, `|r_k| ≤ μ_k r_n`,
//!   - **slip +** `u_k ≥ 0`, `r_k = −μ_k r_n`,
//!   - **slip −** `u_k ≤ 0`, `r_k = +μ_k r_n`.
//!
//! A contact case fixes `r = r_n d + Σ_{k stick} r_k e_k` with `d = e_n − Σ_{k slip} s_k μ_k e_k`
//! (`s_k = ±1`), and the equations `u_n = 0`, `u_k = 0 (k stick)` form a square linear system
//! of size 1 + #stick ≤ 3 (columns `W d` and `W e_k`), solved in closed form (Cramer). The
//! candidate is accepted when it satisfies the inequalities of its case. With 3 rows there are
//! 1 + 3·3 = 10 cases, with 2 rows 4, with 1 row 2. The blocks need not be decoupled
//! (`W_nt ≠ 0` is handled; then the slip columns are not symmetric and a case may be singular,
//! which only rejects that case).
//!
//! A contact whose normal impulse is bounded ([`ContactLaw::cap`]) has nine more cases,
//! **capped**: `r_n = cap`, `u_n ≤ 0` (it may penetrate), and the same stick/slip modes of the
//! friction rows, whose stick unknowns solve `u_k = 0` (a system of size #stick ≤ 2); the
//! contact cases above then also need `r_n ≤ cap`. (With `r_n` fixed, the law's normal
//! condition reduces to `u_n (r'_n − cap) ≥ 0` for all `r'_n ≤ cap`: the De Saxcé term cancels
//! against the slip rows' work.)
//!
//! If no case is consistent (roundoff right at a stick/slip or open/closed transition, where two
//! cases each miss their inequality by an ulp), the candidate with the smallest natural-map
//! residual [`crate::cone::natural_map`] is returned. The last accepted case of each contact is
//! remembered by the sweep and tried first (a "hint"), which makes most local solves a single
//! case solve.

use crate::cone::natural_map;
use crate::problem::{ContactLaw, N, R, T};

/// Slip mode of a tangential or rolling row.
const STICK: u8 = 0;
/// `u_k ≥ 0`, `r_k = −μ_k r_n`.
const PLUS: u8 = 1;
/// `u_k ≤ 0`, `r_k = +μ_k r_n`.
const MINUS: u8 = 2;

/// Case code 0: open contact (`r = 0`).
pub(crate) const OPEN: u8 = 0;

/// Case code of a contact case with modes `mt`, `mr`.
#[inline]
const fn code(mt: u8, mr: u8) -> u8 {
    1 + 3 * mt + mr
}

/// Sign `s_k` of a slip mode (`+1` for PLUS, `−1` for MINUS, 0 for STICK).
#[inline(always)]
const fn sign(m: u8) -> f64 {
    match m {
        PLUS => 1.0,
        MINUS => -1.0,
        _ => 0.0,
    }
}

/// First case code of the capped cases (`r_n = cap`).
const CAPPED: u8 = 10;

/// Case code of a capped case with modes `mt`, `mr`.
#[inline]
const fn cap_code(mt: u8, mr: u8) -> u8 {
    CAPPED + 3 * mt + mr
}

/// Modes `(mt, mr)` of a contact or capped case (≠ OPEN).
#[inline(always)]
const fn modes(c: u8) -> (u8, u8) {
    let k = if c >= CAPPED { c - CAPPED } else { c - 1 };
    (k / 3, k % 3)
}

/// The precomputed data of one contact's local problem.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct LocalBlock {
    /// Diagonal block, absent rows and columns zeroed.
    pub w: [[f64; 3]; 3],
    /// Friction coefficient (0 when the row is absent).
    pub mu: f64,
    /// Rolling coefficient (0 when the row is absent).
    pub mr: f64,
    /// Tangential row present.
    pub ht: bool,
    /// Rolling row present.
    pub hr: bool,
    /// `1/(1 + μ² + μ_R²)`, `1/(1 + μ²)`, `1/(1 + μ_R²)`: the projection's regime divisors.
    pub inv_den: [f64; 3],
    /// Upper bound of the normal impulse (`f64::INFINITY` for none).
    pub cap: f64,
}

impl LocalBlock {
    /// Block of `law` from a (not necessarily masked) diagonal block `w`.
    pub fn new(law: &ContactLaw, w: &[[f64; 3]; 3]) -> Self {
        let m = law.rows.mask();
        let mut wm = [[0.0; 3]; 3];
        for (r, row) in wm.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = w[r][c] * m[r] * m[c];
            }
        }
        let mu = if law.rows.has_t() { law.mu } else { 0.0 };
        let mr = if law.rows.has_r() { law.mu_r } else { 0.0 };
        LocalBlock {
            w: wm,
            mu,
            mr,
            ht: law.rows.has_t(),
            hr: law.rows.has_r(),
            inv_den: [
                1.0 / (1.0 + mu * mu + mr * mr),
                1.0 / (1.0 + mu * mu),
                1.0 / (1.0 + mr * mr),
            ],
            cap: law.cap,
        }
    }

    /// The case an impulse in the cone most likely belongs to (used to seed the hints).
    pub fn case_of(&self, r: &[f64; 3]) -> u8 {
        if !(r[N] > 0.0) {
            return OPEN;
        }
        let first = if r[N] >= self.cap { CAPPED } else { 1 };
        let mode = |present: bool, rk: f64, muk: f64| {
            if !present || rk.abs() < muk * r[N] {
                STICK
            } else if rk < 0.0 {
                PLUS
            } else {
                MINUS
            }
        };
        first + 3 * mode(self.ht, r[T], self.mu) + mode(self.hr, r[R], self.mr)
    }

    /// The smooth subspace of case `c` (a truncated coarse correction's basis, see
    /// [`super::coarse`]): up to three directions along which the impulse can move while the
    /// contact keeps its case. Slot 0 is the normal unknown's direction
    /// `d = e_n − Σ_{k slip} s_k μ_k e_k`, slots 1 and 2 are `e_t`, `e_r` for stick rows; unused
    /// slots are zero. An open contact has none; a capped one only its stick rows.
    pub fn smooth_basis(&self, c: u8) -> [[f64; 3]; 3] {
        let mut b = [[0.0; 3]; 3];
        if c == OPEN {
            return b;
        }
        let (mt, mr) = modes(c);
        if c < CAPPED {
            b[0] = [1.0, -sign(mt) * self.mu, -sign(mr) * self.mr];
        }
        if self.ht && mt == STICK {
            b[1] = [0.0, 1.0, 0.0];
        }
        if self.hr && mr == STICK {
            b[2] = [0.0, 0.0, 1.0];
        }
        b
    }

    /// `W r + q`.
    #[inline(always)]
    fn velocity(&self, r: &[f64; 3], q: &[f64; 3]) -> [f64; 3] {
        let w = &self.w;
        [
            w[0][0] * r[0] + w[0][1] * r[1] + w[0][2] * r[2] + q[0],
            w[1][0] * r[0] + w[1][1] * r[1] + w[1][2] * r[2] + q[1],
            w[2][0] * r[0] + w[2][1] * r[1] + w[2][2] * r[2] + q[2],
        ]
    }

    /// Is case `c` admissible for the rows present?
    #[inline(always)]
    fn admits(&self, c: u8) -> bool {
        if c == OPEN {
            return true;
        }
        if c > cap_code(MINUS, MINUS) || (c >= CAPPED && self.cap == f64::INFINITY) {
            return false;
        }
        let (mt, mr) = modes(c);
        (self.ht || mt == STICK) && (self.hr || mr == STICK)
    }

    /// Candidate of contact or capped case `c` (≠ OPEN) from its linear system; `None` if
    /// singular.
    #[inline(always)]
    fn candidate(&self, q: &[f64; 3], c: u8) -> Option<[f64; 3]> {
        if c >= CAPPED {
            return self.capped_candidate(q, c);
        }
        let (mt, mr) = modes(c);
        let w = &self.w;
        // Direction of the normal unknown: d = e_n − s_t μ e_t − s_r μ_R e_r.
        let dt = -sign(mt) * self.mu;
        let dr = -sign(mr) * self.mr;
        let wd = [
            w[0][0] + w[0][1] * dt + w[0][2] * dr,
            w[1][0] + w[1][1] * dt + w[1][2] * dr,
            w[2][0] + w[2][1] * dt + w[2][2] * dr,
        ];
        let st = self.ht && mt == STICK;
        let sr = self.hr && mr == STICK;
        let r = match (st, sr) {
            (false, false) => {
                if wd[0] == 0.0 {
                    return None;
                }
                let rn = -q[0] / wd[0];
                [rn, rn * dt, rn * dr]
            }
            (true, false) => {
                let (rn, rt) = solve2(wd[0], w[0][1], wd[1], w[1][1], -q[0], -q[1])?;
                [rn, rt, rn * dr]
            }
            (false, true) => {
                let (rn, rr) = solve2(wd[0], w[0][2], wd[2], w[2][2], -q[0], -q[2])?;
                [rn, rn * dt, rr]
            }
            (true, true) => solve3(w, [-q[0], -q[1], -q[2]])?,
        };
        Some(r)
    }

    /// Candidate of capped case `c`: `r_n = cap`, slip rows at `∓μ_k cap`, stick rows from
    /// `u_k = 0`; `None` if singular.
    #[cold]
    fn capped_candidate(&self, q: &[f64; 3], c: u8) -> Option<[f64; 3]> {
        let (mt, mr) = modes(c);
        let w = &self.w;
        let cap = self.cap;
        let base = [cap, -sign(mt) * self.mu * cap, -sign(mr) * self.mr * cap];
        // Right-hand sides −(q + W base) of the stick rows.
        let y = |k: usize| -(q[k] + w[k][0] * base[0] + w[k][1] * base[1] + w[k][2] * base[2]);
        let st = self.ht && mt == STICK;
        let sr = self.hr && mr == STICK;
        let r = match (st, sr) {
            (false, false) => base,
            (true, false) => {
                if w[T][T] == 0.0 {
                    return None;
                }
                [cap, y(T) / w[T][T], base[R]]
            }
            (false, true) => {
                if w[R][R] == 0.0 {
                    return None;
                }
                [cap, base[T], y(R) / w[R][R]]
            }
            (true, true) => {
                let (rt, rr) = solve2(w[T][T], w[T][R], w[R][T], w[R][R], y(T), y(R))?;
                [cap, rt, rr]
            }
        };
        Some(r)
    }

    /// Does `r` satisfy the inequalities of case `c` (≠ OPEN)?
    #[inline(always)]
    fn consistent(&self, q: &[f64; 3], c: u8, r: &[f64; 3]) -> bool {
        let (mt, mr) = modes(c);
        let capped = c >= CAPPED;
        if !(r[N] >= 0.0 && (capped || r[N] <= self.cap)) {
            return false;
        }
        let needs_u = capped || (self.ht && mt != STICK) || (self.hr && mr != STICK);
        let u = if needs_u {
            self.velocity(r, q)
        } else {
            [0.0; 3]
        };
        let row_ok = |present: bool, m: u8, rk: f64, uk: f64, muk: f64| {
            !present
                || match m {
                    STICK => rk.abs() <= muk * r[N],
                    PLUS => uk >= 0.0,
                    _ => uk <= 0.0,
                }
        };
        (!capped || u[N] <= 0.0)
            && row_ok(self.ht, mt, r[T], u[T], self.mu)
            && row_ok(self.hr, mr, r[R], u[R], self.mr)
    }

    /// Try case `c`: the candidate if it is consistent.
    #[inline(always)]
    fn try_case(&self, q: &[f64; 3], c: u8) -> Option<[f64; 3]> {
        if c == OPEN {
            return if q[N] >= 0.0 { Some([0.0; 3]) } else { None };
        }
        let r = self.candidate(q, c)?;
        if self.consistent(q, c, &r) {
            Some(r)
        } else {
            None
        }
    }

    /// Solve the local problem for local free velocity `q` (absent rows of `q` are ignored).
    /// `hint` is the case to try first; on return it holds the case taken.
    #[inline(always)]
    pub fn solve(&self, q: [f64; 3], hint: &mut u8) -> [f64; 3] {
        let q = [
            q[0],
            if self.ht { q[1] } else { 0.0 },
            if self.hr { q[2] } else { 0.0 },
        ];
        if self.admits(*hint)
            && let Some(r) = self.try_case(&q, *hint)
        {
            return r;
        }
        self.search(&q, hint)
    }

    /// The hint failed: try every case in [`CASE_ORDER`], then the fallback.
    #[inline(never)]
    fn search(&self, q: &[f64; 3], hint: &mut u8) -> [f64; 3] {
        let q = *q;
        for &c in &CASE_ORDER {
            if c != *hint
                && self.admits(c)
                && let Some(r) = self.try_case(&q, c)
            {
                *hint = c;
                return r;
            }
        }
        self.fallback(&q, hint)
    }

    /// No case passed its exact test: take the candidate with the smallest natural-map residual.
    #[cold]
    fn fallback(&self, q: &[f64; 3], hint: &mut u8) -> [f64; 3] {
        let law = ContactLaw {
            rows: match (self.ht, self.hr) {
                (false, false) => crate::Rows::N,
                (true, false) => crate::Rows::NT,
                (false, true) => crate::Rows::NR,
                (true, true) => crate::Rows::NTR,
            },
            mu: self.mu,
            mu_r: self.mr,
            cohesion: 0.0,
            cap: self.cap,
        };
        let mut best = (f64::INFINITY, [f64::NAN; 3], OPEN);
        for &c in &CASE_ORDER {
            if !self.admits(c) {
                continue;
            }
            let r = if c == OPEN {
                Some([0.0; 3])
            } else {
                self.candidate(q, c)
            };
            let Some(mut r) = r else { continue };
            // Put the candidate into the cone (it is at most an ulp outside).
            r[N] = r[N].max(0.0).min(self.cap);
            r[T] = crate::cone::clamp_abs(r[T], self.mu * r[N]);
            r[R] = crate::cone::clamp_abs(r[R], self.mr * r[N]);
            let u = self.velocity(&r, q);
            let e = natural_map(&law, r, u, true);
            let e2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
            if e2 < best.0 {
                best = (e2, r, c);
            }
        }
        *hint = best.2;
        best.1
    }
}

/// Order in which cases are tried after the hint: open, full stick, single slips, double slips,
/// then the capped cases in the same order (skipped by `admits` without a cap).
const CASE_ORDER: [u8; 19] = [
    OPEN,
    code(STICK, STICK),
    code(PLUS, STICK),
    code(MINUS, STICK),
    code(STICK, PLUS),
    code(STICK, MINUS),
    code(PLUS, PLUS),
    code(PLUS, MINUS),
    code(MINUS, PLUS),
    code(MINUS, MINUS),
    cap_code(STICK, STICK),
    cap_code(PLUS, STICK),
    cap_code(MINUS, STICK),
    cap_code(STICK, PLUS),
    cap_code(STICK, MINUS),
    cap_code(PLUS, PLUS),
    cap_code(PLUS, MINUS),
    cap_code(MINUS, PLUS),
    cap_code(MINUS, MINUS),
];

/// Solve `[a b; c d] x = (e, f)` by Cramer's rule; `None` if the determinant is 0 or not finite.
#[inline(always)]
fn solve2(a: f64, b: f64, c: f64, d: f64, e: f64, f: f64) -> Option<(f64, f64)> {
    let det = a * d - b * c;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    Some(((e * d - b * f) * inv, (a * f - c * e) * inv))
}

/// Solve `W x = y` for a 3×3 matrix by Cramer's rule; `None` if singular.
#[inline(always)]
fn solve3(w: &[[f64; 3]; 3], y: [f64; 3]) -> Option<[f64; 3]> {
    let c00 = w[1][1] * w[2][2] - w[1][2] * w[2][1];
    let c01 = w[1][2] * w[2][0] - w[1][0] * w[2][2];
    let c02 = w[1][0] * w[2][1] - w[1][1] * w[2][0];
    let det = w[0][0] * c00 + w[0][1] * c01 + w[0][2] * c02;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    // x = adj(W) y / det, adj = transpose of the cofactor matrix.
    let c10 = w[0][2] * w[2][1] - w[0][1] * w[2][2];
    let c11 = w[0][0] * w[2][2] - w[0][2] * w[2][0];
    let c12 = w[0][1] * w[2][0] - w[0][0] * w[2][1];
    let c20 = w[0][1] * w[1][2] - w[0][2] * w[1][1];
    let c21 = w[0][2] * w[1][0] - w[0][0] * w[1][2];
    let c22 = w[0][0] * w[1][1] - w[0][1] * w[1][0];
    Some([
        (c00 * y[0] + c10 * y[1] + c20 * y[2]) * inv,
        (c01 * y[0] + c11 * y[1] + c21 * y[2]) * inv,
        (c02 * y[0] + c12 * y[1] + c22 * y[2]) * inv,
    ])
}

/// Solve the local (one-contact) exact Coulomb / De Saxcé problem `u = W r + q`,
/// `K ∋ r ⊥ û ∈ K*` for the contact law `law`, diagonal block `w` (entries of absent rows and
/// columns are ignored) and local free velocity `q`. Returns `r` with absent rows zero. See the
/// module docs for the case enumeration.
pub fn solve_local(law: &ContactLaw, w: &[[f64; 3]; 3], q: [f64; 3]) -> [f64; 3] {
    let mut hint = OPEN;
    LocalBlock::new(law, w).solve(q, &mut hint)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Rows;
    use crate::rng::SplitMix64;

    fn sym(rng: &mut SplitMix64) -> f64 {
        2.0 * rng.unit() - 1.0
    }

    /// A random SPD block: A Aᵀ + δ I, or disc-like (W_nt = W_nr = 0).
    fn random_block(rng: &mut SplitMix64, decoupled: bool) -> [[f64; 3]; 3] {
        let mut a = [[0.0; 3]; 3];
        for row in a.iter_mut() {
            for x in row.iter_mut() {
                *x = sym(rng);
            }
        }
        let mut w = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                w[i][j] = (0..3).map(|k| a[i][k] * a[j][k]).sum::<f64>()
                    + if i == j { 1e-3 } else { 0.0 };
            }
        }
        if decoupled {
            for k in 1..3 {
                w[0][k] = 0.0;
                w[k][0] = 0.0;
            }
        }
        w
    }

    fn random_law(rng: &mut SplitMix64) -> ContactLaw {
        let rows = [Rows::N, Rows::NT, Rows::NR, Rows::NTR][rng.below(4)];
        let coef = |rng: &mut SplitMix64, present: bool| {
            if !present || rng.below(5) == 0 {
                0.0
            } else {
                1.5 * rng.unit()
            }
        };
        let mu = coef(rng, rows.has_t());
        let mu_r = coef(rng, rows.has_r());
        ContactLaw {
            rows,
            mu,
            mu_r,
            cohesion: 0.0,
            cap: f64::INFINITY,
        }
    }

    fn relative_residual(law: &ContactLaw, w: &[[f64; 3]; 3], q: [f64; 3], r: [f64; 3]) -> f64 {
        let blk = LocalBlock::new(law, w);
        let qm = [q[0], q[1] * law.rows.mask()[1], q[2] * law.rows.mask()[2]];
        let u = blk.velocity(&r, &qm);
        let e = natural_map(law, r, u, true);
        let n = |x: &[f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        n(&e) / n(&r).max(n(&u)).max(n(&qm))
    }

    #[test]
    fn local_solutions_satisfy_the_exact_law() {
        let mut rng = SplitMix64(7);
        let mut worst = 0.0f64;
        let mut seen = [0usize; 10];
        for it in 0..20_000 {
            let law = random_law(&mut rng);
            let w = random_block(&mut rng, it % 2 == 0);
            let mut q = [sym(&mut rng), sym(&mut rng), sym(&mut rng)];
            if it % 5 == 0 {
                // Cohesion-like: a large compressive shift on the normal row.
                q[N] -= 1e3 * w[0][0];
            }
            let mut hint = OPEN;
            let r = LocalBlock::new(&law, &w).solve(q, &mut hint);
            seen[hint as usize] += 1;
            assert!(
                r.iter().all(|x| x.is_finite()),
                "law {law:?} w {w:?} q {q:?}"
            );
            let m = law.rows.mask();
            assert!(
                r[T] * (1.0 - m[T]) == 0.0 && r[R] * (1.0 - m[R]) == 0.0,
                "absent rows must be zero"
            );
            let e = relative_residual(&law, &w, q, r);
            assert!(
                e < 1e-12,
                "residual {e:e}: law {law:?} w {w:?} q {q:?} r {r:?}"
            );
            worst = worst.max(e);
        }
        // Every case must have been exercised.
        assert!(seen.iter().all(|&k| k > 50), "cases seen: {seen:?}");
    }

    #[test]
    fn capped_local_solutions_satisfy_the_truncated_law() {
        // The same random problems with the normal impulse bounded: every solution lies in
        // K ∩ {r_n ≤ cap} with a natural map (projection onto the truncated set) ≤ 1e-12, and
        // every capped case is exercised.
        let mut rng = SplitMix64(13);
        let mut seen = [0usize; 19];
        for it in 0..40_000 {
            let mut law = random_law(&mut rng);
            let w = random_block(&mut rng, it % 2 == 0);
            let mut q = [sym(&mut rng), sym(&mut rng), sym(&mut rng)];
            q[N] -= 3.0 * rng.unit() * w[0][0];
            law.cap = 0.05 + 2.0 * rng.unit();
            let mut hint = OPEN;
            let r = LocalBlock::new(&law, &w).solve(q, &mut hint);
            seen[hint as usize] += 1;
            assert!(r[N] <= law.cap, "cap {} exceeded: {r:?}", law.cap);
            let e = relative_residual(&law, &w, q, r);
            assert!(
                e < 1e-12,
                "residual {e:e}: law {law:?} w {w:?} q {q:?} r {r:?}"
            );
        }
        assert!(seen.iter().all(|&k| k > 20), "cases seen: {seen:?}");
        // Without a cap no capped case is ever taken.
        let law = ContactLaw::new(0.5, 0.2, 0.0);
        let w = [[1.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 2.0]];
        let mut hint = OPEN;
        let r = LocalBlock::new(&law, &w).solve([-1e9, 0.0, 0.0], &mut hint);
        assert!(
            hint < CAPPED && (r[N] - 1e9).abs() < 1e-3,
            "{r:?} case {hint}"
        );
    }

    #[test]
    fn fallback_picks_a_solution_when_one_exists() {
        // The fallback ranks all candidates by their natural-map residual; where a consistent
        // case exists, it must find a candidate as good as the exact one.
        let mut rng = SplitMix64(11);
        for it in 0..5_000 {
            let law = random_law(&mut rng);
            let w = random_block(&mut rng, it % 2 == 1);
            let q = [sym(&mut rng), sym(&mut rng), sym(&mut rng)];
            let blk = LocalBlock::new(&law, &w);
            let qm = [q[0], q[1] * law.rows.mask()[1], q[2] * law.rows.mask()[2]];
            let mut hint = OPEN;
            let r = blk.fallback(&qm, &mut hint);
            let e = relative_residual(&law, &w, q, r);
            assert!(
                e < 1e-12,
                "fallback residual {e:e}: law {law:?} w {w:?} q {q:?}"
            );
        }
    }

    #[test]
    fn boundary_cases_are_solved() {
        // Right at the stick/slip threshold and at grazing contact, where roundoff decides
        // between two cases (and possibly rejects both).
        let law = ContactLaw::new(0.5, 0.25, 0.0);
        let w = [[1.0, 0.0, 0.0], [0.0, 3.0, 0.7], [0.0, 0.7, 2.0]];
        for k in 0..2000 {
            let eps = (k as f64 - 1000.0) * 1e-16;
            // Stick solution r = −W⁻¹q with r_t = μ r_n (1 + ε): choose r, set q = −W r.
            let r = [1.0, 0.5 * (1.0 + eps), 0.1];
            let q: [f64; 3] = std::array::from_fn(|i| -(0..3).map(|j| w[i][j] * r[j]).sum::<f64>());
            let e = relative_residual(&law, &w, q, solve_local(&law, &w, q));
            assert!(e < 1e-12, "eps {eps:e}: residual {e:e}");
            let e = relative_residual(
                &law,
                &w,
                [eps, 0.3, -0.2],
                solve_local(&law, &w, [eps, 0.3, -0.2]),
            );
            assert!(e < 1e-12, "grazing eps {eps:e}: residual {e:e}");
        }
    }
}
