//! The cone complementarity problem (CCP) of one contact-dynamics time step.
//!
//! Unknowns are the shifted contact impulses `r̃_α = (r̃_n, r_t, m_r)` of every contact α
//! (normal, tangential, rolling), stored as `[f64; 3]` per contact in the order
//! [`N`, `T`, `R`]; a row a contact does not carry ([`Rows`]) is held at zero.
//! The contact velocities are affine in the impulses,
//!
//! ```text
//!   u = W r̃ + q,      W = H M⁻¹ Hᵀ (Delassus operator),   q = H v_free + b,
//! ```
//!
//! and the law per contact is `K_α ∋ r̃_α ⊥ û_α ∈ K_α*` with the polyhedral 2D cone
//! `K_α = { r̃_n ≥ 0, |r_t| ≤ μ r̃_n, |m_r| ≤ μ_R r̃_n }` and
//! `û = u + (μ|u_t| + μ_R|u_r|) e_n` (exact Coulomb / De Saxcé) or `û = u` (associated
//! relaxation). Cohesion is already folded into `q` (the shift `c_α = F_c h` is applied to the
//! free momentum once, see `notes/formulation.md`); [`ContactLaw::cohesion`] only records `c_α`
//! so that callers can recover the physical normal impulse `r_n = r̃_n − c_α`.
//!
//! Two operator forms exist:
//! - [`JacobianOp`]: matrix-free. Bodies have 3 degrees of freedom (x, y, θ) with a diagonal
//!   inverse mass (0 for kinematically driven bodies such as walls, whose `v_free` is their
//!   prescribed velocity). Each contact couples two bodies through 3×6 Jacobian rows.
//! - [`DelassusOp`]: `W` given directly as a block-sparse matrix of 3×3 blocks plus `q`
//!   (problems read from Siconos files, where `H` and `M` are not known).
//!
//! The crate knows nothing of particles: a body is any 2D rigid body.

use crate::error::ProblemError;

/// Index of the normal row in a contact's `[f64; 3]`.
pub const N: usize = 0;
/// Index of the tangential row.
pub const T: usize = 1;
/// Index of the rolling row.
pub const R: usize = 2;

/// Degrees of freedom per body (x, y, θ).
pub const DOF: usize = 3;

/// Relative distance to the cap within which [`ContactLaw::at_cap`] holds.
pub const AT_CAP: f64 = 1e-6;

/// Which rows a contact carries. The normal row is always present.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Rows {
    /// Normal only (frictionless, no rolling resistance).
    N,
    /// Normal + tangential (Coulomb friction).
    NT,
    /// Normal + rolling (rolling resistance without sliding friction).
    NR,
    /// Normal + tangential + rolling.
    NTR,
}

impl Rows {
    /// Rows a contact with friction coefficient `mu` and rolling coefficient `mu_r` needs.
    pub fn for_law(mu: f64, mu_r: f64) -> Rows {
        match (mu > 0.0, mu_r > 0.0) {
            (false, false) => Rows::N,
            (true, false) => Rows::NT,
            (false, true) => Rows::NR,
            (true, true) => Rows::NTR,
        }
    }
    /// Does the contact carry a tangential row?
    #[inline]
    pub fn has_t(self) -> bool {
        matches!(self, Rows::NT | Rows::NTR)
    }
    /// Does the contact carry a rolling row?
    #[inline]
    pub fn has_r(self) -> bool {
        matches!(self, Rows::NR | Rows::NTR)
    }
    /// Number of rows (1, 2 or 3).
    #[inline]
    pub fn count(self) -> usize {
        1 + self.has_t() as usize + self.has_r() as usize
    }
    /// Is row `k` (one of [`N`], [`T`], [`R`]) present?
    #[inline]
    pub fn has(self, k: usize) -> bool {
        match k {
            N => true,
            T => self.has_t(),
            R => self.has_r(),
            _ => false,
        }
    }
    /// Row mask as 0/1 factors, handy to zero absent rows.
    #[inline]
    pub fn mask(self) -> [f64; 3] {
        [1.0, self.has_t() as u8 as f64, self.has_r() as u8 as f64]
    }
}

/// The law of one contact.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactLaw {
    /// Rows the contact carries.
    pub rows: Rows,
    /// Coulomb coefficient μ (dimensionless, ≥ 0). Must be 0 when there is no tangential row.
    pub mu: f64,
    /// Rolling-resistance coefficient μ_R (a length, ≥ 0). Must be 0 when there is no rolling row.
    pub mu_r: f64,
    /// Cohesion shift c_α = F_c·h (an impulse, ≥ 0), already included in `q`. Informational.
    pub cohesion: f64,
    /// Upper bound of the shifted normal impulse `r̃_n` (an impulse, > 0), `f64::INFINITY` for
    /// none: the cone is truncated to `K ∩ {r̃_n ≤ cap}` and at the bound the normal velocity may
    /// be negative (a wall contact that yields, `notes/decisions/0004-yielding-walls.md`).
    /// Newton does not take it (it refuses such problems); NSGS and Clarabel do.
    pub cap: f64,
}

impl ContactLaw {
    /// The law with exactly the rows `mu` and `mu_r` need.
    pub fn new(mu: f64, mu_r: f64, cohesion: f64) -> Self {
        ContactLaw {
            rows: Rows::for_law(mu, mu_r),
            mu,
            mu_r,
            cohesion,
            cap: f64::INFINITY,
        }
    }

    /// Is the normal impulse bounded above ([`ContactLaw::cap`])?
    #[inline]
    pub fn is_capped(&self) -> bool {
        self.cap < f64::INFINITY
    }

    /// Is the shifted normal impulse `r_n` at this contact's cap, within [`AT_CAP`] relative
    /// (so that an interior-point solution, which approaches the bound from inside, counts)?
    /// Always false without a cap. Where the law lets a contact penetrate: the residual's
    /// penetration velocity leaves it out, and the engine counts its penetration as plastic.
    #[inline]
    pub fn at_cap(&self, r_n: f64) -> bool {
        self.is_capped() && r_n >= self.cap * (1.0 - AT_CAP)
    }
}

/// Matrix-free operator: `W = H M⁻¹ Hᵀ`, `q = H v_free + b`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JacobianOp {
    /// Inverse mass per degree of freedom (length `3·bodies`); 0 for kinematic bodies.
    pub inv_mass: Vec<f64>,
    /// Free velocity per degree of freedom (length `3·bodies`): the velocity at the end of the
    /// step without contact impulses, cohesion shift included.
    pub v_free: Vec<f64>,
    /// The two bodies of each contact (`[i, j]`, normal pointing from i to j).
    pub bodies: Vec<[u32; 2]>,
    /// Jacobian rows of each contact: `jac[α][row][k]`, k = 0..3 the dofs of body i,
    /// k = 3..6 those of body j. Absent rows are ignored (keep them zero).
    pub jac: Vec<[[f64; 6]; 3]>,
    /// Constant term of each contact's rows (the gap term `g/h` on the normal row).
    pub b: Vec<[f64; 3]>,
}

/// Block-sparse Delassus operator: `u_α = Σ_β W_αβ r̃_β + q_α`.
///
/// Blocks are stored row by row (CSR over contacts): the blocks of block-row α are
/// `blocks[row_ptr[α]..row_ptr[α+1]]` with block-column indices `cols[..]`, sorted.
/// Every diagonal block is present. Entries of absent rows/columns are ignored.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DelassusOp {
    /// Block-row pointers, length `contacts + 1`.
    pub row_ptr: Vec<usize>,
    /// Block-column index of each stored block.
    pub cols: Vec<u32>,
    /// The 3×3 blocks, `blocks[k][row][col]`.
    pub blocks: Vec<[[f64; 3]; 3]>,
    /// Constant term per contact.
    pub q: Vec<[f64; 3]>,
}

/// How `u = W r̃ + q` is represented.
#[derive(Clone, Debug, PartialEq)]
pub enum Operator {
    /// Matrix-free, from bodies and Jacobian rows.
    Jacobian(JacobianOp),
    /// Explicit block-sparse Delassus matrix.
    Delassus(DelassusOp),
}

/// One time step's cone complementarity problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Ccp {
    /// Law of each contact.
    pub laws: Vec<ContactLaw>,
    /// The affine map from impulses to contact velocities.
    pub op: Operator,
}

impl Ccp {
    /// The start the iterative solvers (NSGS, Newton) share, after validating settings and
    /// problem: `r` must have one impulse per contact; a warm start must be finite and is masked
    /// to each contact's active rows, otherwise `r` starts at zero.
    pub(crate) fn start_impulses(
        &self,
        r: &mut [[f64; 3]],
        warm_start: bool,
    ) -> Result<(), crate::SolveError> {
        if r.len() != self.len() {
            return Err(crate::SolveError::ImpulseLength {
                expected: self.len(),
                found: r.len(),
            });
        }
        if !warm_start {
            r.fill([0.0; 3]);
            return Ok(());
        }
        if let Some(a) = r.iter().position(|x| !x.iter().all(|v| v.is_finite())) {
            return Err(ProblemError::NonFinite {
                what: "warm-start impulse",
                contact: a,
            }
            .into());
        }
        for (x, l) in r.iter_mut().zip(&self.laws) {
            let m = l.rows.mask();
            *x = [x[0] * m[0], x[1] * m[1], x[2] * m[2]];
        }
        Ok(())
    }

    /// The prologue of a first-order solve (APGD, ADMM): validate the problem and start the
    /// impulses ([`Ccp::start_impulses`]). For a problem without contacts it returns the
    /// finished answer (converged, nothing to do, timed from `start`), which the solver
    /// returns as it is.
    pub(crate) fn begin_solve(
        &self,
        r: &mut [[f64; 3]],
        warm_start: bool,
        start: std::time::Instant,
    ) -> Result<Option<crate::SolveInfo>, crate::SolveError> {
        self.validate()?;
        self.start_impulses(r, warm_start)?;
        if !self.is_empty() {
            return Ok(None);
        }
        let mut info = crate::SolveInfo::new(crate::Status::Converged);
        info.solver_residual = 0.0;
        info.time_s = start.elapsed().as_secs_f64();
        Ok(Some(info))
    }

    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.laws.len()
    }

    /// True when there are no contacts.
    pub fn is_empty(&self) -> bool {
        self.laws.is_empty()
    }

    /// Total number of rows carried by all contacts.
    pub fn row_count(&self) -> usize {
        self.laws.iter().map(|l| l.rows.count()).sum()
    }

    /// Check the problem for inconsistent data. Returns the first problem found.
    pub fn validate(&self) -> Result<(), ProblemError> {
        let nc = self.laws.len();
        for (a, l) in self.laws.iter().enumerate() {
            for (name, v) in [("mu", l.mu), ("mu_r", l.mu_r), ("cohesion", l.cohesion)] {
                if !v.is_finite() {
                    return Err(ProblemError::NonFinite {
                        what: name,
                        contact: a,
                    });
                }
                if v < 0.0 {
                    return Err(ProblemError::Negative {
                        what: name,
                        contact: a,
                        value: v,
                    });
                }
            }
            if !(l.cap > 0.0) {
                return Err(ProblemError::BadCap {
                    contact: a,
                    value: l.cap,
                });
            }
            if !l.rows.has_t() && l.mu > 0.0 {
                return Err(ProblemError::MissingRow {
                    row: "tangential",
                    coefficient: "mu",
                    contact: a,
                });
            }
            if !l.rows.has_r() && l.mu_r > 0.0 {
                return Err(ProblemError::MissingRow {
                    row: "rolling",
                    coefficient: "mu_r",
                    contact: a,
                });
            }
        }
        match &self.op {
            Operator::Jacobian(j) => {
                let nd = j.inv_mass.len();
                if nd % DOF != 0 || j.v_free.len() != nd {
                    return Err(ProblemError::Length {
                        what: "inv_mass/v_free",
                        expected: nd - nd % DOF,
                        found: j.v_free.len(),
                    });
                }
                for (what, len) in [
                    ("bodies", j.bodies.len()),
                    ("jac", j.jac.len()),
                    ("b", j.b.len()),
                ] {
                    if len != nc {
                        return Err(ProblemError::Length {
                            what,
                            expected: nc,
                            found: len,
                        });
                    }
                }
                let nb = nd / DOF;
                if let Some(k) = j.inv_mass.iter().position(|x| !x.is_finite() || *x < 0.0) {
                    return Err(ProblemError::BadDof {
                        what: "inv_mass",
                        dof: k,
                    });
                }
                if let Some(k) = j.v_free.iter().position(|x| !x.is_finite()) {
                    return Err(ProblemError::BadDof {
                        what: "v_free",
                        dof: k,
                    });
                }
                for a in 0..nc {
                    let [bi, bj] = j.bodies[a];
                    if bi as usize >= nb || bj as usize >= nb {
                        return Err(ProblemError::BodyIndex {
                            contact: a,
                            bodies: nb,
                        });
                    }
                    if bi == bj {
                        return Err(ProblemError::SelfContact { contact: a });
                    }
                    let finite = j.jac[a]
                        .iter()
                        .flatten()
                        .chain(j.b[a].iter())
                        .all(|x| x.is_finite());
                    if !finite {
                        return Err(ProblemError::NonFinite {
                            what: "jacobian or gap term",
                            contact: a,
                        });
                    }
                    // The normal row must see some mass, otherwise W_nn = 0 and the contact
                    // cannot be solved (two kinematic bodies).
                    let wnn = self.diagonal_block(a)[N][N];
                    if !(wnn > 0.0) {
                        return Err(ProblemError::SingularContact { contact: a });
                    }
                    // Finite data can still overflow in W = H M⁻¹ Hᵀ or q = H v_free + b
                    // (entries near 1e308). Finite diagonal blocks bound every block of W
                    // (|W_ab,ij| ≤ √(W_aa,ii W_bb,jj), W is positive semi-definite).
                    let w = self.diagonal_block(a);
                    let (oi, oj) = (bi as usize * DOF, bj as usize * DOF);
                    let rows = self.laws[a].rows;
                    let q_finite = (0..3).filter(|&row| rows.has(row)).all(|row| {
                        let mut s = j.b[a][row];
                        for k in 0..DOF {
                            s += j.jac[a][row][k] * j.v_free[oi + k];
                            s += j.jac[a][row][DOF + k] * j.v_free[oj + k];
                        }
                        s.is_finite()
                    });
                    if !(w.iter().flatten().all(|x| x.is_finite()) && q_finite) {
                        return Err(ProblemError::NonFinite {
                            what: "W or q computed from the Jacobian form (overflow)",
                            contact: a,
                        });
                    }
                }
            }
            Operator::Delassus(d) => {
                if d.row_ptr.len() != nc + 1 || d.q.len() != nc {
                    return Err(ProblemError::Length {
                        what: "row_ptr/q",
                        expected: nc + 1,
                        found: d.row_ptr.len(),
                    });
                }
                if d.row_ptr[0] != 0
                    || d.row_ptr[nc] != d.cols.len()
                    || d.cols.len() != d.blocks.len()
                {
                    return Err(ProblemError::Length {
                        what: "block storage",
                        expected: d.cols.len(),
                        found: d.blocks.len(),
                    });
                }
                for a in 0..nc {
                    let (lo, hi) = (d.row_ptr[a], d.row_ptr[a + 1]);
                    if lo > hi {
                        return Err(ProblemError::Length {
                            what: "row_ptr (decreasing)",
                            expected: lo,
                            found: hi,
                        });
                    }
                    let cols = &d.cols[lo..hi];
                    if cols.windows(2).any(|w| w[0] >= w[1])
                        || cols.iter().any(|&c| c as usize >= nc)
                    {
                        return Err(ProblemError::BlockColumns { contact: a });
                    }
                    if !cols.contains(&(a as u32)) {
                        return Err(ProblemError::MissingDiagonal { contact: a });
                    }
                    let finite = d.blocks[lo..hi]
                        .iter()
                        .flatten()
                        .flatten()
                        .chain(d.q[a].iter())
                        .all(|x| x.is_finite());
                    if !finite {
                        return Err(ProblemError::NonFinite {
                            what: "W or q",
                            contact: a,
                        });
                    }
                    let wnn = self.diagonal_block(a)[N][N];
                    if !(wnn > 0.0) {
                        return Err(ProblemError::SingularContact { contact: a });
                    }
                }
            }
        }
        Ok(())
    }

    /// The diagonal 3×3 block `W_αα` (entries of absent rows are zeroed).
    pub fn diagonal_block(&self, a: usize) -> [[f64; 3]; 3] {
        let m = self.laws[a].rows.mask();
        let mut w = [[0.0; 3]; 3];
        match &self.op {
            Operator::Jacobian(j) => {
                let [bi, bj] = j.bodies[a];
                let h = &j.jac[a];
                for r in 0..3 {
                    for c in 0..3 {
                        let mut s = 0.0;
                        for k in 0..DOF {
                            s += h[r][k] * j.inv_mass[bi as usize * DOF + k] * h[c][k];
                            s += h[r][DOF + k] * j.inv_mass[bj as usize * DOF + k] * h[c][DOF + k];
                        }
                        w[r][c] = s * m[r] * m[c];
                    }
                }
            }
            Operator::Delassus(d) => {
                let (lo, hi) = (d.row_ptr[a], d.row_ptr[a + 1]);
                if let Some(k) = (lo..hi).find(|&k| d.cols[k] as usize == a) {
                    for r in 0..3 {
                        for c in 0..3 {
                            w[r][c] = d.blocks[k][r][c] * m[r] * m[c];
                        }
                    }
                }
            }
        }
        w
    }

    /// Per contact the mean diagonal `tr W_αα / rows_α`, the scale of a contact's rows for
    /// first-order methods (APGD's step, ADMM's penalty). A contact whose diagonal block is
    /// (numerically) zero, between two driven bodies, gets the mean over the others (its
    /// impulse moves no velocity, so any positive scale serves); 1 when every block is zero.
    pub fn diagonal_scales(&self) -> Vec<f64> {
        let diag: Vec<f64> = (0..self.len())
            .map(|a| {
                let b = self.diagonal_block(a);
                (b[0][0] + b[1][1] + b[2][2]) / self.laws[a].rows.count() as f64
            })
            .collect();
        let positive: Vec<f64> = diag.iter().copied().filter(|d| *d > 0.0).collect();
        let mean = if positive.is_empty() {
            1.0
        } else {
            positive.iter().sum::<f64>() / positive.len() as f64
        };
        diag.iter()
            .map(|&d| if d > 1e-12 * mean { d } else { mean })
            .collect()
    }

    /// Body velocities `v = v_free + M⁻¹ Hᵀ r̃` (Jacobian form only; `None` for a Delassus form).
    pub fn body_velocities(&self, r: &[[f64; 3]]) -> Option<Vec<f64>> {
        let Operator::Jacobian(j) = &self.op else {
            return None;
        };
        let mut v = j.v_free.clone();
        for (a, ra) in r.iter().enumerate() {
            let m = self.laws[a].rows.mask();
            let [bi, bj] = j.bodies[a];
            for row in 0..3 {
                let x = ra[row] * m[row];
                if x == 0.0 {
                    continue;
                }
                for k in 0..DOF {
                    let di = bi as usize * DOF + k;
                    let dj = bj as usize * DOF + k;
                    v[di] += j.inv_mass[di] * j.jac[a][row][k] * x;
                    v[dj] += j.inv_mass[dj] * j.jac[a][row][DOF + k] * x;
                }
            }
        }
        Some(v)
    }

    /// Contact velocities `u = W r̃ + q` (absent rows are zero).
    pub fn velocities(&self, r: &[[f64; 3]]) -> Vec<[f64; 3]> {
        assert_eq!(r.len(), self.len(), "one impulse per contact");
        match &self.op {
            Operator::Jacobian(j) => {
                let v = self.body_velocities(r).expect("jacobian form");
                (0..self.len())
                    .map(|a| {
                        let m = self.laws[a].rows.mask();
                        let [bi, bj] = j.bodies[a];
                        let mut u = [0.0; 3];
                        for row in 0..3 {
                            let mut s = j.b[a][row];
                            for k in 0..DOF {
                                s += j.jac[a][row][k] * v[bi as usize * DOF + k];
                                s += j.jac[a][row][DOF + k] * v[bj as usize * DOF + k];
                            }
                            u[row] = s * m[row];
                        }
                        u
                    })
                    .collect()
            }
            Operator::Delassus(d) => (0..self.len())
                .map(|a| {
                    let m = self.laws[a].rows.mask();
                    let mut u = d.q[a];
                    for k in d.row_ptr[a]..d.row_ptr[a + 1] {
                        let b = d.cols[k] as usize;
                        let mb = self.laws[b].rows.mask();
                        for row in 0..3 {
                            for c in 0..3 {
                                u[row] += d.blocks[k][row][c] * r[b][c] * mb[c];
                            }
                        }
                    }
                    for row in 0..3 {
                        u[row] *= m[row];
                    }
                    u
                })
                .collect(),
        }
    }

    /// `out = W x` (the velocities without `q`; absent rows zero), matrix-free or block row by
    /// block row; `v` is a buffer for the body velocities of the matrix-free form.
    pub fn product(&self, x: &[[f64; 3]], v: &mut Vec<f64>, out: &mut [[f64; 3]]) {
        let p = self;
        match &p.op {
            Operator::Jacobian(j) => {
                v.clear();
                v.resize(j.inv_mass.len(), 0.0);
                for (a, xa) in x.iter().enumerate() {
                    let m = p.laws[a].rows.mask();
                    let [bi, bj] = j.bodies[a];
                    let (bi, bj) = (bi as usize * DOF, bj as usize * DOF);
                    for row in 0..3 {
                        let s = xa[row] * m[row];
                        if s == 0.0 {
                            continue;
                        }
                        let h = &j.jac[a][row];
                        for k in 0..DOF {
                            v[bi + k] += h[k] * s;
                            v[bj + k] += h[DOF + k] * s;
                        }
                    }
                }
                for (vk, im) in v.iter_mut().zip(&j.inv_mass) {
                    *vk *= im;
                }
                for (a, o) in out.iter_mut().enumerate() {
                    let m = p.laws[a].rows.mask();
                    let [bi, bj] = j.bodies[a];
                    let (bi, bj) = (bi as usize * DOF, bj as usize * DOF);
                    for row in 0..3 {
                        let h = &j.jac[a][row];
                        let mut s = 0.0;
                        for k in 0..DOF {
                            s += h[k] * v[bi + k] + h[DOF + k] * v[bj + k];
                        }
                        o[row] = s * m[row];
                    }
                }
            }
            Operator::Delassus(d) => {
                for (a, o) in out.iter_mut().enumerate() {
                    let m = p.laws[a].rows.mask();
                    let mut u = [0.0; 3];
                    for k in d.row_ptr[a]..d.row_ptr[a + 1] {
                        let b = d.cols[k] as usize;
                        let mb = p.laws[b].rows.mask();
                        for (row, ur) in u.iter_mut().enumerate() {
                            for c in 0..3 {
                                *ur += d.blocks[k][row][c] * x[b][c] * mb[c];
                            }
                        }
                    }
                    *o = [u[0] * m[0], u[1] * m[1], u[2] * m[2]];
                }
            }
        }
    }

    /// The constant term `q` (contact velocities at zero impulse).
    pub fn q(&self) -> Vec<[f64; 3]> {
        self.velocities(&vec![[0.0; 3]; self.len()])
    }

    /// Physical normal impulses `r_n = r̃_n − c_α` (negative under cohesive tension).
    pub fn physical_impulses(&self, r: &[[f64; 3]]) -> Vec<[f64; 3]> {
        r.iter()
            .zip(&self.laws)
            .map(|(x, l)| [x[N] - l.cohesion, x[T], x[R]])
            .collect()
    }
}

impl Ccp {
    /// The same problem in Delassus form: `W = H M⁻¹ Hᵀ` assembled block-sparse (3×3 blocks)
    /// through the bodies' contact lists, and `q = H v_free + b`. Two contacts couple when they
    /// share a body with non-zero inverse mass (kinematic bodies such as walls couple nothing).
    /// Blocks are stored sorted by column with every diagonal present; absent rows and columns
    /// are zero. A Delassus-form problem is returned as a clone. The problem should pass
    /// [`Ccp::validate`] (out-of-range body indices panic).
    pub fn to_delassus(&self) -> Ccp {
        let j = match &self.op {
            Operator::Delassus(_) => return self.clone(),
            Operator::Jacobian(j) => j,
        };
        let nc = self.len();
        let nb = j.inv_mass.len() / DOF;
        let masks: Vec<[f64; 3]> = self.laws.iter().map(|l| l.rows.mask()).collect();
        // Contacts of every movable body, with the side (0 = body i, 1 = body j) it is on.
        let mut touching: Vec<Vec<(u32, u8)>> = vec![Vec::new(); nb];
        for (a, pair) in j.bodies.iter().enumerate() {
            for (side, &body) in pair.iter().enumerate() {
                let b = body as usize;
                if j.inv_mass[b * DOF..b * DOF + DOF].iter().any(|&m| m != 0.0) {
                    touching[b].push((a as u32, side as u8));
                }
            }
        }
        let mut row_ptr = Vec::with_capacity(nc + 1);
        let mut cols = Vec::new();
        let mut blocks = Vec::new();
        let mut row: Vec<(u32, [[f64; 3]; 3])> = Vec::new();
        row_ptr.push(0);
        for a in 0..nc {
            row.clear();
            row.push((a as u32, [[0.0; 3]; 3]));
            for (side, &body) in j.bodies[a].iter().enumerate() {
                let b = body as usize;
                for &(beta, side_b) in &touching[b] {
                    let mut blk = [[0.0; 3]; 3];
                    for (r1, brow) in blk.iter_mut().enumerate() {
                        for (r2, x) in brow.iter_mut().enumerate() {
                            let mut s = 0.0;
                            for k in 0..DOF {
                                s += j.jac[a][r1][side * DOF + k]
                                    * j.inv_mass[b * DOF + k]
                                    * j.jac[beta as usize][r2][side_b as usize * DOF + k];
                            }
                            *x = s * masks[a][r1] * masks[beta as usize][r2];
                        }
                    }
                    row.push((beta, blk));
                }
            }
            // Sort by column (stable: deterministic summation order) and merge duplicates.
            row.sort_by_key(|&(c, _)| c);
            let mut k = 0;
            while k < row.len() {
                let (c, mut blk) = row[k];
                let mut l = k + 1;
                while l < row.len() && row[l].0 == c {
                    for (x, y) in blk.iter_mut().flatten().zip(row[l].1.iter().flatten()) {
                        *x += y;
                    }
                    l += 1;
                }
                cols.push(c);
                blocks.push(blk);
                k = l;
            }
            row_ptr.push(cols.len());
        }
        let q = self.q();
        Ccp {
            laws: self.laws.clone(),
            op: Operator::Delassus(DelassusOp {
                row_ptr,
                cols,
                blocks,
                q,
            }),
        }
    }
}
