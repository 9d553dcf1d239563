//! A truncated coarse correction between sweeps (the TNNMG idea, Gräser & Kornhuber 2009;
//! Gräser & Sander 2017), Jacobian form.
//!
//! Gauss–Seidel moves a load one contact layer per sweep. After a few sweeps each contact's
//! case (open, or closed with every friction row sticking or sliding; the sweep's hints) is
//! usually the final one, and on the set of impulses that keep those cases the problem is
//! linear. The correction minimises, over that *smooth subspace* through the current `r`,
//! the convex energy of the relaxed problem with the De Saxcé shift frozen at the current
//! velocities (as the outer fixed point of exact-law Clarabel does),
//!
//! ```text
//!   Φ(r) = ½ rᵀ W r + (q + s)ᵀ r,   s_α = (μ|u_t| + μ_R|u_r|) e_n,   ∇Φ = u + s =: g,
//! ```
//!
//! where `r = r_cur + P x` and each contact contributes the columns of its case
//! ([`LocalBlock::smooth_basis`]: `d = e_n − Σ_slip s_k μ_k e_k` for the normal unknown, `e_k`
//! for each stick row; an open contact none, i.e. it is *truncated*). Along `d` the gradient is
//! `dᵀg = u_n` when the slip velocity has the mode's sign, so the stationarity conditions are
//! exactly the closed case's equations `u_n = 0`, `u_k = 0 (stick)` of the exact law, for the
//! frozen shift. With `J = Pᵀ H` (reduced Jacobian) and a proximal term `δ` per unknown
//! (granular packings are hyperstatic: `J M⁻¹ Jᵀ` is singular along self-stresses), the
//! Newton step `(J M⁻¹ Jᵀ + δ) x = −Pᵀ g` is solved as the quasi-definite system
//!
//! ```text
//!   [  M   −Jᵀ ] [y]   [  0  ]
//!   [ −J   −δ  ] [x] = [ Pᵀ g ]
//! ```
//!
//! by faer's sparse LDLᵀ. Its pattern does not depend on the cases (every contact keeps three
//! unknown slots, an unused one has zero couplings and diagonal −1), so the AMD analysis is
//! done once per contact set and kept across solves while the contacts stay the same.
//!
//! The step is then made feasible and monotone: `δr_α = Π_K(r_α + (P x)_α) − r_α` (each cone
//! convex, so `r + t δr ∈ K` for `t ∈ [0, 1]`), and `t` minimises the quadratic `Φ(r + t δr)`
//! on `[0, 1]` exactly: `t = min(1, −gᵀδr / δrᵀ W δr)`, rejected if `gᵀδr ≥ 0`. So `Φ`
//! never increases; the sweeps after it resolve what the truncation froze.
//!
//! The matrix depends only on the cases (the frozen shift is in the right-hand side), so a
//! correction whose cases are all those of the last factorisation of the solve reuses it.
//!
//! **Inexact solves** (modifier `iK`, [`super::NsgsSettings::coarse_pcg`]): instead of a fresh
//! factorisation per correction, at most `K` CG iterations on the Schur complement
//! `S = J M⁻¹ Jᵀ + δ` (identity on the unused slots), preconditioned by the solve's last
//! factorisation `S₀` (applied as the quasi-definite solve with right-hand side `[0; z]`), to
//! `‖S x − b‖ ≤ 10⁻² ‖b‖`. Every CG iterate from zero minimises the quadratic model over its
//! Krylov space, so it is a descent direction whatever `K` (inexact inner solves, Gräser &
//! Sander 2017); stopping at `K` asks for a fresh factorisation at the next correction. Measured
//! (`notes/fast-solver.md`): the cases change so much between corrections that `S₀` is a poor
//! preconditioner (CG stops at its cap nearly always) and one CG iteration costs about a
//! seventh of a factorisation, so it saves nothing over the exact corrections.
//!
//! **The proximal weight** `δ = p · diag(J M⁻¹ Jᵀ)` (default `p = 1e-2`, measured best of
//! 1e-8 … 1 on recorded N = 1000 kneading steps, `notes/fast-solver.md`) sets how far the step
//! goes along the self-stresses, where `Φ` restricted to the subspace is linear: that part of
//! `x` is `b_null / δ`. With `p = 1e-6` it is ~10³ times the impulses, the projection cuts the
//! step to `t ≈ 1e-6` and nothing is gained; a *range* step that drops it (a second solve with
//! right-hand side `J M⁻¹ Jᵀ x₁`) converged in 7× more sweeps than `p = 1e-2` with it — the
//! drift of impulses along self-stresses is part of what the sweeps are slow at.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use std::sync::Arc;

use super::sweep::{JacContact, Workspace, apply_increment, contact_velocity};
use crate::cone::project;
use crate::problem::{ContactLaw, DOF, JacobianOp, N, R, T};

const NONE: usize = usize::MAX;

/// Relative residual at which the inexact mode's PCG stops (`‖S x − b‖ ≤ PCG_TOL ‖b‖`).
const PCG_TOL: f64 = 1e-2;

/// What one correction did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Outcome {
    /// The step length `t` taken (0: rejected, not a descent direction).
    pub step: f64,
    /// Unknowns of the smooth subspace.
    pub unknowns: usize,
    /// A factorisation or solution failed (non-finite): the step is not taken.
    pub failed: bool,
}

/// The correction's system and buffers (kept in the solver across solves).
#[derive(Clone, Debug, Default)]
pub(crate) struct Coarse {
    /// Movable index of each dof, and the movable dofs' masses.
    dof_of: Vec<usize>,
    mass: Vec<f64>,
    nm: usize,
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    /// Per contact: value position of the coupling with each of its 6 dofs, for slot 0 (slots
    /// 1 and 2 follow at the same offsets in their own columns: `pos + s · stride[α]`).
    pos: Vec<[usize; 6]>,
    stride: Vec<usize>,
    /// Value position of each unknown's diagonal.
    diag: Vec<usize>,
    symbolic: Option<Arc<SymbolicCholesky<usize>>>,
    l_values: Vec<f64>,
    /// Scratch size of the factorisation and solve (allocated per correction).
    req: Option<StackReq>,
    signs: Vec<i8>,
    /// The pattern's key: the contacts' dof pairs and the movable dofs.
    key: (Vec<[u32; 2]>, Vec<usize>),
    /// Buffers: basis per contact, right-hand side / solution, gradient, step, velocity change.
    basis: Vec<[[f64; 3]; 3]>,
    x: Vec<f64>,
    g: Vec<[f64; 3]>,
    dr: Vec<[f64; 3]>,
    dv: Vec<f64>,
    /// The bases of the factorisation in `l_values`, if it is of this solve (`None` after
    /// [`Coarse::begin`]): a correction whose cases are all the same reuses it.
    factored: Option<Vec<[[f64; 3]; 3]>>,
    /// Inexact mode ([`Coarse::correct`] with `pcg_max > 0`): the factorisation in `l_values`
    /// is of an earlier correction's matrix of this solve, usable as the preconditioner; and
    /// whether the last PCG asked for a fresh one.
    valid: bool,
    refactor: bool,
    /// Per unknown slot: its row of `J` on the contact's 6 dofs and its proximal weight (0 and
    /// inactive: the slot's row of the matrix is the identity's).
    jrow: Vec<[f64; 6]>,
    dl: Vec<f64>,
    active: Vec<bool>,
    /// Per contact: the movable index of each of its 6 dofs (`NONE`: fixed).
    dofm: Vec<[usize; 6]>,
    /// PCG buffers (slot space, and the dof space of the matrix–vector product).
    pcg_r: Vec<f64>,
    pcg_z: Vec<f64>,
    pcg_p: Vec<f64>,
    pcg_q: Vec<f64>,
    pcg_w: Vec<f64>,
    pcg_x: Vec<f64>,
    /// PCG iterations of this solve (diagnostics).
    pub pcg_iterations: usize,
    /// Numeric factorisations done and skipped in this solve (diagnostics).
    pub factorisations: usize,
    pub refactor_skipped: usize,
    /// Analyses computed and reused (diagnostics).
    pub analyses: usize,
    pub reused: usize,
}

impl Coarse {
    /// Start a solve: the problem's values changed, so no factorisation is reusable.
    /// The inexact mode's preconditioner goes too: kept across solves it would make a solve's
    /// result depend on the solver's history (a run resumed from a checkpoint would differ from
    /// one that was not interrupted), and measured across kneading steps it gained nothing
    /// (`notes/fast-solver.md`).
    pub fn begin(&mut self) {
        self.factored = None;
        self.valid = false;
        self.refactor = false;
        self.factorisations = 0;
        self.refactor_skipped = 0;
        self.pcg_iterations = 0;
    }

    /// Build (or keep) the pattern and its analysis for this problem's contacts.
    fn prepare(&mut self, jac: &[JacContact], j: &JacobianOp) -> Result<(), String> {
        let dofs = j.inv_mass.len();
        let key_pairs: Vec<[u32; 2]> = jac.iter().map(|c| [c.di, c.dj]).collect();
        let movable: Vec<usize> = (0..dofs).filter(|&d| j.inv_mass[d] > 0.0).collect();
        if self.symbolic.is_some() && self.key.0 == key_pairs && self.key.1 == movable {
            self.reused += 1;
            return Ok(());
        }
        let nc = jac.len();
        self.dof_of.clear();
        self.dof_of.resize(dofs, NONE);
        self.mass.clear();
        for (k, &d) in movable.iter().enumerate() {
            self.dof_of[d] = k;
            self.mass.push(1.0 / j.inv_mass[d]);
        }
        let nm = movable.len();
        let n = nm + 3 * nc;
        // Upper triangle, column by column: a dof column holds its diagonal; a slot column the
        // contact's movable dofs (ascending) and its diagonal (last: every dof < nm ≤ slot).
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        let mut diag = vec![0; n];
        col_ptr.push(0);
        for (k, d) in diag.iter_mut().enumerate().take(nm) {
            *d = row_idx.len();
            row_idx.push(k);
            col_ptr.push(row_idx.len());
        }
        self.pos.clear();
        self.stride.clear();
        self.dofm.clear();
        for (a, c) in jac.iter().enumerate() {
            let mut rows: Vec<(usize, usize)> = (0..6)
                .filter_map(|k| {
                    let d = if k < DOF {
                        c.di as usize + k
                    } else {
                        c.dj as usize + k - DOF
                    };
                    let m = self.dof_of[d];
                    (m != NONE).then_some((m, k))
                })
                .collect();
            let mut dm = [NONE; 6];
            for &(m, k) in &rows {
                dm[k] = m;
            }
            self.dofm.push(dm);
            rows.sort_unstable();
            let mut pos = [NONE; 6];
            let stride = rows.len() + 1;
            for s in 0..3 {
                let start = row_idx.len();
                for (i, &(m, k)) in rows.iter().enumerate() {
                    row_idx.push(m);
                    if s == 0 {
                        pos[k] = start + i;
                    }
                }
                let u = nm + 3 * a + s;
                diag[u] = row_idx.len();
                row_idx.push(u);
                col_ptr.push(row_idx.len());
            }
            self.pos.push(pos);
            self.stride.push(stride);
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let symbolic = Arc::new(
            factorize_symbolic_cholesky(
                sym,
                Side::Upper,
                SymmetricOrdering::Amd,
                CholeskySymbolicParams::default(),
            )
            .map_err(|e| format!("{e:?}"))?,
        );
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        self.l_values = vec![0.0; symbolic.len_val()];
        self.values = vec![0.0; row_idx.len()];
        self.signs = (0..n).map(|i| if i < nm { 1 } else { -1 }).collect();
        self.symbolic = Some(symbolic);
        self.req = Some(req);
        self.col_ptr = col_ptr;
        self.row_idx = row_idx;
        self.diag = diag;
        self.nm = nm;
        self.n = n;
        self.key = (key_pairs, movable);
        self.analyses += 1;
        self.factored = None;
        self.valid = false;
        Ok(())
    }

    /// One correction of `r` (and of the workspace's velocities), proximal weight `delta_rel`
    /// relative to each unknown's diagonal of `J M⁻¹ Jᵀ`.
    pub fn correct(
        &mut self,
        ws: &mut Workspace,
        j: &JacobianOp,
        laws: &[ContactLaw],
        r: &mut [[f64; 3]],
        delta_rel: f64,
        pcg_max: usize,
    ) -> Outcome {
        let mut out = Outcome::default();
        if self.prepare(&ws.jac, j).is_err() {
            out.failed = true;
            return out;
        }
        let (nm, n, nc) = (self.nm, self.n, ws.jac.len());
        self.basis.clear();
        self.g.clear();
        self.x.clear();
        self.x.resize(n, 0.0);
        self.jrow.clear();
        self.jrow.resize(3 * nc, [0.0; 6]);
        self.dl.clear();
        self.dl.resize(3 * nc, 0.0);
        self.active.clear();
        self.active.resize(3 * nc, false);
        for (k, m) in self.mass.iter().enumerate() {
            self.values[self.diag[k]] = *m;
        }
        for a in 0..nc {
            let c = &ws.jac[a];
            let blk = &ws.blocks[a];
            let u = contact_velocity(c, &ws.v);
            let s = blk.mu * u[T].abs() + blk.mr * u[R].abs();
            let g = [u[N] + s, u[T], u[R]];
            let basis = blk.smooth_basis(ws.hints[a]);
            for (s, p) in basis.iter().enumerate() {
                let unknown = nm + 3 * a + s;
                let active = *p != [0.0; 3];
                // Couplings −J (J = pᵀ H on the movable dofs) and the diagonal of J M⁻¹ Jᵀ.
                let mut jmj = 0.0;
                for k in 0..6 {
                    let pk = self.pos[a][k];
                    if pk == NONE {
                        continue;
                    }
                    let jk = p[0] * c.h[0][k] + p[1] * c.h[1][k] + p[2] * c.h[2][k];
                    let d = if k < DOF {
                        c.di as usize + k
                    } else {
                        c.dj as usize + k - DOF
                    };
                    jmj += jk * jk * j.inv_mass[d];
                    self.values[pk + s * self.stride[a]] = if active { -jk } else { 0.0 };
                    self.jrow[3 * a + s][k] = jk;
                }
                let on = active && jmj > 0.0;
                if on {
                    out.unknowns += 1;
                    // Smallest proximal weight allowed: keeps the pivots off round-off.
                    let dl = delta_rel.max(1e-14) * jmj;
                    self.values[self.diag[unknown]] = -dl;
                    self.dl[3 * a + s] = dl;
                    self.active[3 * a + s] = true;
                    self.x[unknown] = p[0] * g[0] + p[1] * g[1] + p[2] * g[2];
                } else {
                    self.jrow[3 * a + s] = [0.0; 6];
                    for k in 0..6 {
                        let pk = self.pos[a][k];
                        if pk != NONE {
                            self.values[pk + s * self.stride[a]] = 0.0;
                        }
                    }
                    self.values[self.diag[unknown]] = -1.0;
                }
            }
            self.basis.push(basis);
            self.g.push(g);
        }
        if out.unknowns == 0 {
            return out;
        }
        let solved = if pcg_max > 0 && self.valid && !self.refactor {
            self.solve_pcg(pcg_max)
        } else {
            self.solve_factored()
        };
        if !solved {
            out.failed = true;
            return out;
        }
        self.line_search(ws, laws, r, &mut out);
        out
    }

    /// `x ← −S⁻¹ x` on the slots by a fresh factorisation (or the one of the same cases of
    /// this solve); `false` if it failed.
    fn solve_factored(&mut self) -> bool {
        let n = self.n;
        let symbolic = self.symbolic.as_ref().expect("prepared");
        let Ok(mut mem) = MemBuffer::try_new(self.req.expect("prepared")) else {
            return false;
        };
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let mat = SparseColMatRef::new(sym, &self.values);
        // The matrix depends on the cases only (the frozen shift is in the right-hand side).
        let same = self.factored.as_ref() == Some(&self.basis);
        if same {
            self.refactor_skipped += 1;
        } else if symbolic
            .factorize_numeric_ldlt(
                &mut self.l_values,
                mat,
                Side::Upper,
                LdltRegularization {
                    dynamic_regularization_signs: Some(&self.signs),
                    dynamic_regularization_delta: 1e-13,
                    dynamic_regularization_epsilon: 1e-15,
                },
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .is_err()
        {
            self.factored = None;
            self.valid = false;
            return false;
        } else {
            self.factorisations += 1;
            self.factored = Some(self.basis.clone());
            self.valid = true;
            self.refactor = false;
        }
        let ldlt = LdltRef::<'_, usize, f64>::new(symbolic, &self.l_values);
        ldlt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.x, n, 1),
            Par::Seq,
            MemStack::new(&mut mem),
        );
        drop(mem);
        self.x.iter().all(|v| v.is_finite())
    }

    /// Apply the kept factorisation as the preconditioner: `z ← S₀⁻¹ z` on the slots (the
    /// quasi-definite solve with right-hand side `[0; z]` gives `−S₀⁻¹ z` there).
    fn precondition(&mut self, mem: &mut MemBuffer) {
        let (n, nm) = (self.n, self.nm);
        let symbolic = self.symbolic.as_ref().expect("prepared");
        self.pcg_x.clear();
        self.pcg_x.resize(nm, 0.0);
        self.pcg_x.extend_from_slice(&self.pcg_z);
        let ldlt = LdltRef::<'_, usize, f64>::new(symbolic, &self.l_values);
        ldlt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.pcg_x, n, 1),
            Par::Seq,
            MemStack::new(mem),
        );
        for (z, x) in self.pcg_z.iter_mut().zip(&self.pcg_x[nm..]) {
            *z = -x;
        }
    }

    /// `q ← S p` with `S = J M⁻¹ Jᵀ + δ` on the active slots and the identity on the others.
    fn apply_s(&mut self) {
        self.pcg_w.clear();
        self.pcg_w.resize(self.nm, 0.0);
        for (u, (row, &pu)) in self.jrow.iter().zip(&self.pcg_p).enumerate() {
            if !self.active[u] || pu == 0.0 {
                continue;
            }
            let dm = &self.dofm[u / 3];
            for k in 0..6 {
                if dm[k] != NONE {
                    self.pcg_w[dm[k]] += row[k] * pu;
                }
            }
        }
        for (w, m) in self.pcg_w.iter_mut().zip(&self.mass) {
            *w /= m;
        }
        self.pcg_q.clear();
        for (u, row) in self.jrow.iter().enumerate() {
            let pu = self.pcg_p[u];
            if !self.active[u] {
                self.pcg_q.push(pu);
                continue;
            }
            let dm = &self.dofm[u / 3];
            let mut y = self.dl[u] * pu;
            for k in 0..6 {
                if dm[k] != NONE {
                    y += row[k] * self.pcg_w[dm[k]];
                }
            }
            self.pcg_q.push(y);
        }
    }

    /// `x ← −S⁻¹ x` on the slots, inexactly: at most `max` preconditioned CG iterations from
    /// zero, preconditioned by the kept factorisation, to a relative residual of
    /// [`PCG_TOL`]. Each CG iterate minimises the quadratic model over its Krylov space, so
    /// the step is a descent direction of `Φ` on the subspace whatever the iteration count
    /// (the inexact inner solves of Gräser & Sander 2017). Stopping at `max` asks for a fresh
    /// factorisation at the next correction. `false` if it broke down (non-finite).
    fn solve_pcg(&mut self, max: usize) -> bool {
        let nm = self.nm;
        let Ok(mut mem) = MemBuffer::try_new(self.req.expect("prepared")) else {
            return false;
        };
        // b = −Pᵀg on the slots (zero on inactive ones).
        self.pcg_r.clear();
        self.pcg_r.extend(self.x[nm..].iter().map(|v| -v));
        let b2: f64 = self.pcg_r.iter().map(|v| v * v).sum();
        let mut sol = vec![0.0; self.pcg_r.len()];
        self.pcg_z.clone_from(&self.pcg_r);
        self.precondition(&mut mem);
        self.pcg_p.clone_from(&self.pcg_z);
        let mut rz: f64 = self.pcg_r.iter().zip(&self.pcg_z).map(|(a, b)| a * b).sum();
        let mut done = false;
        for _ in 0..max {
            self.pcg_iterations += 1;
            self.apply_s();
            let pq: f64 = self.pcg_p.iter().zip(&self.pcg_q).map(|(a, b)| a * b).sum();
            if !(pq > 0.0 && rz.is_finite()) {
                break;
            }
            let alpha = rz / pq;
            for (x, p) in sol.iter_mut().zip(&self.pcg_p) {
                *x += alpha * p;
            }
            for (r, q) in self.pcg_r.iter_mut().zip(&self.pcg_q) {
                *r -= alpha * q;
            }
            let r2: f64 = self.pcg_r.iter().map(|v| v * v).sum();
            if r2 <= PCG_TOL * PCG_TOL * b2 {
                done = true;
                break;
            }
            self.pcg_z.clone_from(&self.pcg_r);
            self.precondition(&mut mem);
            let rz_new: f64 = self.pcg_r.iter().zip(&self.pcg_z).map(|(a, b)| a * b).sum();
            let beta = rz_new / rz;
            rz = rz_new;
            for (p, z) in self.pcg_p.iter_mut().zip(&self.pcg_z) {
                *p = z + beta * *p;
            }
        }
        if !done {
            self.refactor = true;
        }
        for (x, s) in self.x[nm..].iter_mut().zip(&sol) {
            *x = *s;
        }
        self.x.iter().all(|v| v.is_finite())
    }

    /// Project the subspace step `P x` onto the cones and take its exact line search on `Φ`.
    fn line_search(
        &mut self,
        ws: &mut Workspace,
        laws: &[ContactLaw],
        r: &mut [[f64; 3]],
        out: &mut Outcome,
    ) {
        let (nm, nc) = (self.nm, ws.jac.len());
        // Projected step and its exact line search on Φ.
        self.dr.clear();
        let mut slope = 0.0;
        for a in 0..nc {
            let b = &self.basis[a];
            let xs = &self.x[nm + 3 * a..nm + 3 * a + 3];
            let mut t = r[a];
            for (s, p) in b.iter().enumerate() {
                for row in 0..3 {
                    t[row] += xs[s] * p[row];
                }
            }
            let t = project(&laws[a], t);
            let d = [t[0] - r[a][0], t[1] - r[a][1], t[2] - r[a][2]];
            slope += d[0] * self.g[a][0] + d[1] * self.g[a][1] + d[2] * self.g[a][2];
            self.dr.push(d);
        }
        if !(slope < 0.0) {
            return;
        }
        self.dv.clear();
        self.dv.resize(ws.v.len(), 0.0);
        for (c, d) in ws.jac.iter().zip(&self.dr) {
            apply_increment(c, &mut self.dv, d);
        }
        let mut curv = 0.0;
        for (c, d) in ws.jac.iter().zip(&self.dr) {
            let hu = contact_velocity(c, &self.dv);
            // contact_velocity adds b: remove it.
            curv += d[0] * (hu[0] - c.b[0]) + d[1] * (hu[1] - c.b[1]) + d[2] * (hu[2] - c.b[2]);
        }
        let t = if curv > 0.0 {
            (-slope / curv).min(1.0)
        } else {
            1.0
        };
        if !(t > 0.0 && t.is_finite()) {
            return;
        }
        for (x, d) in r.iter_mut().zip(&self.dr) {
            for row in 0..3 {
                x[row] += t * d[row];
            }
        }
        for (v, dv) in ws.v.iter_mut().zip(&self.dv) {
            *v += t * dv;
        }
        out.step = t;
    }
}
