//! The symmetric quasi-definite systems of both phases, factorised by faer's sparse LDLᵀ.
//!
//! Unknowns are the face multipliers `λ` ([`super::faces`]) and, in the Jacobian form, the
//! velocities `v` of the movable degrees of freedom. With `A` the face rows
//! (`A_f = ρ_fᵀ H_α`, movable dofs only), `P = Rᵀ W R` the Delassus operator in face
//! coordinates, and a positive diagonal `D⁻¹` per face, the systems are
//!
//! ```text
//!   body form (Jacobian):  [  M   −Aᵀ  ] [x_v]   [b_v]
//!                          [ −A   −D⁻¹ ] [x_λ] = [b_λ]        (3·movable + faces unknowns)
//!
//!   face form (Delassus):  [ −P − D⁻¹ ] [x_λ] = [b_λ]          (faces unknowns)
//! ```
//!
//! Both are quasi-definite (positive block on the dofs, negative on the faces), so an LDLᵀ
//! factorisation exists for every symmetric ordering and needs no pivoting: the AMD ordering and
//! the symbolic factorisation are computed once per pattern, and every Newton iteration only
//! refills the values and refactorises numerically. The pattern depends only on the contacts,
//! their rows and the Jacobian's sparsity, which often stay the same over several time steps
//! of a slow motion; a [`SymbolicCache`] kept by the solver across its solves then hands the
//! previous analysis back (AMD costs several numeric factorisations: measured 10–25 ms against
//! 2–5 ms on a 1194-contact step, `notes/newton.md`). The analysis is a function of the pattern
//! alone, so a reused one gives the same bits as a fresh one. A face can be
//! *inactive* (its multiplier pinned to zero): its couplings are set to zero and its diagonal
//! to −1, which keeps the pattern. Measured on a recorded 1300-contact kneading step
//! (`examples/factor_bench.rs`): 0.9 ms per numeric LDLᵀ against 54 ms for faer's LU of the
//! unsymmetric Alart–Curnier Newton matrix of the same size — the reason the method keeps every
//! system symmetric.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use std::sync::Arc;

use super::faces::Rays;
use crate::problem::{Ccp, DOF, JacobianOp, Operator};

const NONE: usize = usize::MAX;

/// A failure of the linear algebra.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearError {
    /// The symbolic analysis failed.
    #[error("symbolic LDLᵀ analysis failed: {0}")]
    Symbolic(String),
    /// The numeric factorisation failed.
    #[error("LDLᵀ factorisation failed: {0}")]
    Numeric(String),
    /// A solution is not finite.
    #[error("the Newton system's solution is not finite")]
    NonFinite,
}

/// Where the operator comes from.
enum Form {
    Body {
        /// Movable index of each dof (`NONE` for kinematic dofs).
        dof_of: Vec<usize>,
        /// Mass of each movable dof.
        mass: Vec<f64>,
        /// Free velocity of each movable dof.
        v_free: Vec<f64>,
        /// Per face: up to 6 `(movable dof, A_f,d)`.
        arow: Vec<[(usize, f64); 6]>,
        /// Per face: value positions of its couplings (parallel to `arow`).
        apos: Vec<[usize; 6]>,
        /// Constant part of each contact's velocity: `b + H_kinematic v_free`.
        u0: Vec<[f64; 3]>,
        /// Per contact: its Jacobian rows `H_k` on the coupling slots of its faces (the same
        /// movable dofs, in the same order, as each face's `arow`).
        hrow: Vec<[[f64; 6]; 3]>,
    },
    Face {
        /// `P` values (upper triangle, in pattern order), without the diagonal term.
        p_values: Vec<f64>,
        /// Per stored entry: its two faces `(row, col)`.
        entry_faces: Vec<(u32, u32)>,
        /// The masked blocks `W_αβ` (β ≥ α) that the entries come from.
        blocks: Vec<[[f64; 3]; 3]>,
        /// Per contribution to an entry: `(position, block, f, g)`, `f` a face of the block's
        /// row contact, `g` of its column contact.
        terms: Vec<(usize, u32, u32, u32)>,
    },
}

/// The system of one problem.
pub struct Kkt {
    form: Form,
    /// Rays per contact.
    pub rays: Vec<Rays>,
    /// Faces of contact α: `face_ptr[α]..face_ptr[α + 1]`.
    pub face_ptr: Vec<usize>,
    /// Contact of each face.
    contact_of: Vec<usize>,
    /// Number of faces.
    pub nf: usize,
    /// Number of movable dofs (0 in the face form).
    pub nm: usize,
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    /// Position of each face's diagonal.
    fdiag: Vec<usize>,
    symbolic: Arc<SymbolicCholesky<usize>>,
    l_values: Vec<f64>,
    signs: Vec<i8>,
    mem: std::cell::RefCell<MemBuffer>,
    factored: bool,
    work: std::cell::RefCell<Vec<f64>>,
}

/// A pattern (column pointers, row indices of the upper triangle) and its analysis.
type KeptAnalysis = (Vec<usize>, Vec<usize>, Arc<SymbolicCholesky<usize>>);

/// The symbolic analyses of the last [`SymbolicCache::KEEP`] patterns, for a solver to reuse
/// across its solves ([`Kkt::new_cached`]): a problem whose KKT pattern equals a kept one
/// skips the AMD ordering and the symbolic factorisation.
#[derive(Clone, Debug, Default)]
pub struct SymbolicCache {
    /// The kept analyses, the most recently used last.
    kept: Vec<KeptAnalysis>,
    /// Analyses reused and computed, for diagnostics.
    hits: usize,
    misses: usize,
}

impl SymbolicCache {
    /// How many patterns are kept (the body form and the face form of a step, which a solve
    /// with fallback attempts may both use).
    pub const KEEP: usize = 2;

    /// Analyses reused so far and analyses computed.
    pub fn counts(&self) -> (usize, usize) {
        (self.hits, self.misses)
    }

    /// The analysis of the pattern (`n` columns, upper triangle), reused when kept.
    fn analyse(
        &mut self,
        n: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
    ) -> Result<Arc<SymbolicCholesky<usize>>, LinearError> {
        if let Some(i) = self
            .kept
            .iter()
            .position(|(c, r, _)| c.as_slice() == col_ptr && r.as_slice() == row_idx)
        {
            let e = self.kept.remove(i);
            let sym = Arc::clone(&e.2);
            self.kept.push(e);
            self.hits += 1;
            return Ok(sym);
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, row_idx);
        let symbolic = Arc::new(
            factorize_symbolic_cholesky(
                sym,
                Side::Upper,
                SymmetricOrdering::Amd,
                CholeskySymbolicParams::default(),
            )
            .map_err(|e| LinearError::Symbolic(format!("{e:?}")))?,
        );
        if self.kept.len() >= Self::KEEP {
            self.kept.remove(0);
        }
        self.kept
            .push((col_ptr.to_vec(), row_idx.to_vec(), Arc::clone(&symbolic)));
        self.misses += 1;
        Ok(symbolic)
    }
}

fn sort_pattern(
    n: usize,
    mut entries: Vec<(usize, usize, usize)>,
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    // entries: (col, row, id), upper triangle (row <= col); returns (col_ptr, row_idx, pos).
    entries.sort_unstable();
    let mut col_ptr = vec![0usize; n + 1];
    let mut row_idx = Vec::with_capacity(entries.len());
    let mut pos = vec![0usize; entries.len()];
    let mut last = None;
    for &(c, r, id) in &entries {
        if last != Some((c, r)) {
            row_idx.push(r);
            col_ptr[c + 1] += 1;
            last = Some((c, r));
        }
        pos[id] = row_idx.len() - 1;
    }
    for c in 0..n {
        col_ptr[c + 1] += col_ptr[c];
    }
    (col_ptr, row_idx, pos)
}

impl Kkt {
    /// Analyse the system of `p` (validated).
    pub fn new(p: &Ccp) -> Result<Kkt, LinearError> {
        Self::new_cached(p, &mut SymbolicCache::default())
    }

    /// [`Kkt::new`], reusing the symbolic analysis kept in `cache` when the pattern is one of
    /// its patterns (and keeping this one's there).
    pub fn new_cached(p: &Ccp, cache: &mut SymbolicCache) -> Result<Kkt, LinearError> {
        Self::with_rays(p, p.laws.iter().map(Rays::of).collect(), cache)
    }

    /// [`Kkt::new_cached`] on other unknowns than the cone's rays: any `rays` per contact
    /// (e.g. [`Rays::coordinates`], which makes `P = W` on the contact's rows).
    pub fn with_rays(
        p: &Ccp,
        rays: Vec<Rays>,
        cache: &mut SymbolicCache,
    ) -> Result<Kkt, LinearError> {
        let nc = p.len();
        let mut face_ptr = Vec::with_capacity(nc + 1);
        face_ptr.push(0);
        for r in &rays {
            face_ptr.push(face_ptr.last().unwrap() + r.count);
        }
        let nf = *face_ptr.last().unwrap();
        let mut entries: Vec<(usize, usize, usize)> = Vec::new();
        let push = |entries: &mut Vec<(usize, usize, usize)>, r: usize, c: usize| {
            let id = entries.len();
            let (r, c) = if r <= c { (r, c) } else { (c, r) };
            entries.push((c, r, id));
            id
        };
        let (form, nm, parts) = match &p.op {
            Operator::Jacobian(j) => {
                let (dof_of, mass, v_free, nm) = movable(j);
                let mut arow = vec![[(NONE, 0.0); 6]; nf];
                let mut aid = vec![[NONE; 6]; nf];
                let mut fdiag_id = vec![0; nf];
                let mut dof_ids = vec![0; nm];
                for (d, id) in dof_ids.iter_mut().enumerate() {
                    *id = push(&mut entries, d, d);
                }
                let mut u0 = vec![[0.0; 3]; nc];
                let mut hrow = vec![[[0.0; 6]; 3]; nc];
                for a in 0..nc {
                    let [bi, bj] = j.bodies[a];
                    let m = p.laws[a].rows.mask();
                    for k in 0..3 {
                        let mut s = j.b[a][k];
                        for (side, b) in [bi, bj].into_iter().enumerate() {
                            for kk in 0..DOF {
                                let d = b as usize * DOF + kk;
                                if dof_of[d] == NONE {
                                    s += j.jac[a][k][side * DOF + kk] * j.v_free[d];
                                }
                            }
                        }
                        u0[a][k] = s * m[k];
                    }
                    for f in face_ptr[a]..face_ptr[a + 1] {
                        let ray = rays[a].rays[f - face_ptr[a]];
                        let mut slot = 0;
                        for (side, b) in [bi, bj].into_iter().enumerate() {
                            for kk in 0..DOF {
                                let d = b as usize * DOF + kk;
                                if dof_of[d] == NONE {
                                    continue;
                                }
                                let mut coef = 0.0;
                                for k in 0..3 {
                                    coef += ray[k] * m[k] * j.jac[a][k][side * DOF + kk];
                                }
                                arow[f][slot] = (dof_of[d], coef);
                                for k in 0..3 {
                                    hrow[a][k][slot] = m[k] * j.jac[a][k][side * DOF + kk];
                                }
                                aid[f][slot] = push(&mut entries, dof_of[d], nm + f);
                                slot += 1;
                            }
                        }
                        fdiag_id[f] = push(&mut entries, nm + f, nm + f);
                    }
                }
                let n = nm + nf;
                let (col_ptr, row_idx, pos) = sort_pattern(n, entries);
                let apos = aid
                    .iter()
                    .map(|ids| ids.map(|id| if id == NONE { NONE } else { pos[id] }))
                    .collect();
                let fdiag: Vec<usize> = fdiag_id.iter().map(|&id| pos[id]).collect();
                let mut values = vec![0.0; row_idx.len()];
                for (d, &id) in dof_ids.iter().enumerate() {
                    values[pos[id]] = mass[d];
                }
                let form = Form::Body {
                    dof_of,
                    mass,
                    v_free,
                    arow,
                    apos,
                    u0,
                    hrow,
                };
                (form, nm, (col_ptr, row_idx, fdiag, values, n))
            }
            Operator::Delassus(d) => {
                let mut fdiag_id = vec![0; nf];
                let mut ids: Vec<(usize, u32, u32, u32, f64)> = Vec::new();
                let mut blocks: Vec<[[f64; 3]; 3]> = Vec::new();
                for a in 0..nc {
                    let ma = p.laws[a].rows.mask();
                    for kb in d.row_ptr[a]..d.row_ptr[a + 1] {
                        let b = d.cols[kb] as usize;
                        if b < a {
                            continue;
                        }
                        let mb = p.laws[b].rows.mask();
                        let w = &d.blocks[kb];
                        let mut wm = [[0.0; 3]; 3];
                        for k in 0..3 {
                            for l in 0..3 {
                                wm[k][l] = ma[k] * w[k][l] * mb[l];
                            }
                        }
                        let bi = blocks.len() as u32;
                        blocks.push(wm);
                        for f in face_ptr[a]..face_ptr[a + 1] {
                            let rf = rays[a].rays[f - face_ptr[a]];
                            for g in face_ptr[b]..face_ptr[b + 1] {
                                if a == b && g < f {
                                    continue;
                                }
                                let rg = rays[b].rays[g - face_ptr[b]];
                                let v = bilinear(&rf, &wm, &rg);
                                let id = push(&mut entries, f, g);
                                ids.push((id, bi, f as u32, g as u32, v));
                                if f == g {
                                    fdiag_id[f] = id;
                                }
                            }
                        }
                    }
                }
                let n = nf;
                let (col_ptr, row_idx, pos) = sort_pattern(n, entries);
                let mut p_values = vec![0.0; row_idx.len()];
                let mut entry_faces = vec![(0u32, 0u32); row_idx.len()];
                let mut terms = Vec::with_capacity(ids.len());
                for &(id, bi, f, g, v) in &ids {
                    // W is symmetric: a block stored twice (α,β) and (β,α) is read once (β ≥ α).
                    p_values[pos[id]] += v;
                    entry_faces[pos[id]] = (f.min(g), f.max(g));
                    terms.push((pos[id], bi, f, g));
                }
                let fdiag: Vec<usize> = fdiag_id.iter().map(|&id| pos[id]).collect();
                let values = vec![0.0; row_idx.len()];
                let form = Form::Face {
                    p_values,
                    entry_faces,
                    blocks,
                    terms,
                };
                (form, 0, (col_ptr, row_idx, fdiag, values, n))
            }
        };
        let (col_ptr, row_idx, fdiag, values, n) = parts;
        Self::finish(
            form, rays, face_ptr, nf, nm, n, col_ptr, row_idx, values, fdiag, cache,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        form: Form,
        rays: Vec<Rays>,
        face_ptr: Vec<usize>,
        nf: usize,
        nm: usize,
        n: usize,
        col_ptr: Vec<usize>,
        row_idx: Vec<usize>,
        values: Vec<f64>,
        fdiag: Vec<usize>,
        cache: &mut SymbolicCache,
    ) -> Result<Kkt, LinearError> {
        let symbolic = cache.analyse(n, &col_ptr, &row_idx)?;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let mem =
            MemBuffer::try_new(req).map_err(|_| LinearError::Symbolic("out of memory".into()))?;
        let mut signs = vec![-1i8; n];
        for s in signs.iter_mut().take(nm) {
            *s = 1;
        }
        let mut contact_of = vec![0; nf];
        for a in 0..face_ptr.len() - 1 {
            for f in face_ptr[a]..face_ptr[a + 1] {
                contact_of[f] = a;
            }
        }
        Ok(Kkt {
            form,
            rays,
            face_ptr,
            contact_of,
            nf,
            nm,
            n,
            l_values: vec![0.0; symbolic.len_val()],
            col_ptr,
            row_idx,
            values,
            fdiag,
            symbolic,
            signs,
            mem: std::cell::RefCell::new(mem),
            factored: false,
            work: std::cell::RefCell::new(vec![0.0; n]),
        })
    }

    /// Size of the system.
    pub fn size(&self) -> usize {
        self.n
    }

    /// Stored entries (upper triangle) and entries of the factor.
    pub fn nnz(&self) -> (usize, usize) {
        (self.row_idx.len(), self.l_values.len())
    }

    /// Fill the values with face diagonal `dinv` (> 0) and the active mask (`None`: all
    /// active), and factorise.
    pub fn factor(&mut self, dinv: &[f64], active: Option<&[bool]>) -> Result<(), LinearError> {
        self.factor_shifted(dinv, active, None)
    }

    /// [`Kkt::factor`] with the couplings of every face of contact α changed from `A_f` to
    /// `A_f + c_α,t H_t + c_α,r H_r` (`shift`: per contact `[c_t, c_r]`), i.e. every ray
    /// `ρ_f` to `ρ_f + (0, c_t, c_r)`: the symmetrised Newton matrix whose face rows carry the
    /// derivative of the De Saxcé shift. In the face form `P` becomes `R'ᵀ W R'` with the
    /// changed rays, on the same pattern (the shift couples no new contacts).
    pub fn factor_shifted(
        &mut self,
        dinv: &[f64],
        active: Option<&[bool]>,
        shift: Option<&[[f64; 2]]>,
    ) -> Result<(), LinearError> {
        let on = |f: usize| active.is_none_or(|a| a[f]);
        match &self.form {
            Form::Body {
                arow, apos, hrow, ..
            } => {
                for f in 0..self.nf {
                    let act = on(f);
                    let a = self.contact_of[f];
                    for s in 0..6 {
                        let pos = apos[f][s];
                        if pos != NONE {
                            let mut coef = arow[f][s].1;
                            if let Some(sh) = shift {
                                coef += sh[a][0] * hrow[a][1][s] + sh[a][1] * hrow[a][2][s];
                            }
                            self.values[pos] = if act { -coef } else { 0.0 };
                        }
                    }
                    self.values[self.fdiag[f]] = if act { -dinv[f] } else { -1.0 };
                }
            }
            Form::Face {
                p_values,
                entry_faces,
                blocks,
                terms,
            } => {
                if let Some(sh) = shift {
                    self.values.fill(0.0);
                    let ray = |f: usize| {
                        let a = self.contact_of[f];
                        let mut r = self.rays[a].rays[f - self.face_ptr[a]];
                        r[1] += sh[a][0] * r[0];
                        r[2] += sh[a][1] * r[0];
                        r
                    };
                    for &(pos, b, f, g) in terms {
                        let (f, g) = (f as usize, g as usize);
                        if on(f) && on(g) {
                            self.values[pos] -= bilinear(&ray(f), &blocks[b as usize], &ray(g));
                        }
                    }
                } else {
                    for (k, &(f, g)) in entry_faces.iter().enumerate() {
                        let (f, g) = (f as usize, g as usize);
                        self.values[k] = if on(f) && on(g) { -p_values[k] } else { 0.0 };
                    }
                }
                for f in 0..self.nf {
                    self.values[self.fdiag[f]] -= if on(f) { dinv[f] } else { 1.0 };
                }
            }
        }
        if self.values.iter().any(|v| !v.is_finite()) {
            return Err(LinearError::NonFinite);
        }
        let sym = SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        let a = SparseColMatRef::new(sym, &self.values);
        self.factored = false;
        self.symbolic
            .factorize_numeric_ldlt(
                &mut self.l_values,
                a,
                Side::Upper,
                LdltRegularization {
                    dynamic_regularization_signs: Some(&self.signs),
                    dynamic_regularization_delta: 1e-13,
                    dynamic_regularization_epsilon: 1e-15,
                },
                Par::Seq,
                MemStack::new(&mut self.mem.borrow_mut()),
                Default::default(),
            )
            .map_err(|e| LinearError::Numeric(format!("{e:?}")))?;
        self.factored = true;
        Ok(())
    }

    /// Solve with the current factorisation: `x = [x_v; x_λ]` holds the right-hand side on
    /// entry (length `nm + nf`). One step of iterative refinement.
    pub fn solve(&self, x: &mut [f64]) -> Result<(), LinearError> {
        assert!(self.factored, "factor before solving");
        let b = x.to_vec();
        self.solve_raw(x);
        // r = b − K x (K symmetric, upper triangle stored).
        let mut r = self.work.borrow_mut();
        r.copy_from_slice(&b);
        for c in 0..self.n {
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                let row = self.row_idx[k];
                let v = self.values[k];
                r[row] -= v * x[c];
                if row != c {
                    r[c] -= v * x[row];
                }
            }
        }
        self.solve_raw(&mut r);
        for (xi, ri) in x.iter_mut().zip(r.iter()) {
            *xi += ri;
        }
        if x.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LinearError::NonFinite)
        }
    }

    /// Solve with the current factorisation, no refinement (a preconditioner application).
    pub fn solve_unrefined(&self, x: &mut [f64]) -> Result<(), LinearError> {
        assert!(self.factored, "factor before solving");
        self.solve_raw(x);
        if x.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LinearError::NonFinite)
        }
    }

    fn solve_raw(&self, x: &mut [f64]) {
        let ldlt = LdltRef::<'_, usize, f64>::new(&self.symbolic, &self.l_values);
        ldlt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(x, self.n, 1),
            Par::Seq,
            MemStack::new(&mut self.mem.borrow_mut()),
        );
    }

    /// The linear part of the face slacks: `A v` (body form) or `P λ` (face form), into `out`
    /// (per face).
    pub fn slack_linear(&self, v: &[f64], lambda: &[f64], out: &mut [f64]) {
        match &self.form {
            Form::Body { arow, .. } => {
                for f in 0..self.nf {
                    let mut s = 0.0;
                    for &(d, c) in &arow[f] {
                        if d != NONE {
                            s += c * v[d];
                        }
                    }
                    out[f] = s;
                }
            }
            Form::Face {
                p_values,
                entry_faces,
                ..
            } => {
                out.fill(0.0);
                for (k, &(f, g)) in entry_faces.iter().enumerate() {
                    let (f, g) = (f as usize, g as usize);
                    out[f] += p_values[k] * lambda[g];
                    if f != g {
                        out[g] += p_values[k] * lambda[f];
                    }
                }
            }
        }
    }

    /// Body form: the dual residual `M (v − v_free) − Aᵀ λ` (per movable dof); empty otherwise.
    pub fn dual_residual(&self, v: &[f64], lambda: &[f64], out: &mut [f64]) {
        if let Form::Body {
            mass, v_free, arow, ..
        } = &self.form
        {
            for d in 0..self.nm {
                out[d] = mass[d] * (v[d] - v_free[d]);
            }
            for f in 0..self.nf {
                for &(d, c) in &arow[f] {
                    if d != NONE {
                        out[d] -= c * lambda[f];
                    }
                }
            }
        }
    }

    /// Body form: the movable velocities of impulses `λ` (`v = v_free + M⁻¹ Aᵀ λ`).
    pub fn velocities_of(&self, lambda: &[f64], v: &mut [f64]) {
        if let Form::Body {
            mass, v_free, arow, ..
        } = &self.form
        {
            v.copy_from_slice(v_free);
            for f in 0..self.nf {
                for &(d, c) in &arow[f] {
                    if d != NONE {
                        v[d] += c * lambda[f] / mass[d];
                    }
                }
            }
        }
    }

    /// Body form: contact velocities `u = H v + b` from movable velocities (absent rows 0).
    pub fn contact_velocities(&self, p: &Ccp, v: &[f64], u: &mut [[f64; 3]]) {
        if let (Form::Body { dof_of, u0, .. }, Operator::Jacobian(j)) = (&self.form, &p.op) {
            for (a, ua) in u.iter_mut().enumerate() {
                let [bi, bj] = j.bodies[a];
                let m = p.laws[a].rows.mask();
                for k in 0..3 {
                    let mut s = u0[a][k];
                    for (side, b) in [bi, bj].into_iter().enumerate() {
                        for kk in 0..DOF {
                            let d = dof_of[b as usize * DOF + kk];
                            if d != NONE {
                                s += j.jac[a][k][side * DOF + kk] * v[d];
                            }
                        }
                    }
                    ua[k] = s * m[k];
                }
            }
        }
    }

    /// Body form: the linear part `H v` of the contact velocities (no constant), absent rows 0.
    pub fn contact_velocities_linear(&self, p: &Ccp, v: &[f64], u: &mut [[f64; 3]]) {
        if let (Form::Body { dof_of, .. }, Operator::Jacobian(j)) = (&self.form, &p.op) {
            for (a, ua) in u.iter_mut().enumerate() {
                let [bi, bj] = j.bodies[a];
                let m = p.laws[a].rows.mask();
                for k in 0..3 {
                    let mut s = 0.0;
                    for (side, b) in [bi, bj].into_iter().enumerate() {
                        for kk in 0..DOF {
                            let d = dof_of[b as usize * DOF + kk];
                            if d != NONE {
                                s += j.jac[a][k][side * DOF + kk] * v[d];
                            }
                        }
                    }
                    ua[k] = s * m[k];
                }
            }
        }
    }

    /// Is this the body (Jacobian) form?
    pub fn is_body(&self) -> bool {
        matches!(self.form, Form::Body { .. })
    }
}

/// `xᵀ W y` for a 3×3 block.
fn bilinear(x: &[f64; 3], w: &[[f64; 3]; 3], y: &[f64; 3]) -> f64 {
    let mut v = 0.0;
    for k in 0..3 {
        for l in 0..3 {
            v += x[k] * w[k][l] * y[l];
        }
    }
    v
}

/// Movable dofs of a Jacobian-form problem: index map, masses, free velocities, count.
fn movable(j: &JacobianOp) -> (Vec<usize>, Vec<f64>, Vec<f64>, usize) {
    let mut dof_of = vec![NONE; j.inv_mass.len()];
    let (mut mass, mut v_free) = (Vec::new(), Vec::new());
    for (d, &im) in j.inv_mass.iter().enumerate() {
        if im > 0.0 {
            dof_of[d] = mass.len();
            mass.push(1.0 / im);
            v_free.push(j.v_free[d]);
        }
    }
    let nm = mass.len();
    (dof_of, mass, v_free, nm)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The upper triangle of a tridiagonal `n × n` pattern.
    fn tridiagonal(n: usize) -> (Vec<usize>, Vec<usize>) {
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for c in 0..n {
            if c > 0 {
                row_idx.push(c - 1);
            }
            row_idx.push(c);
            col_ptr.push(row_idx.len());
        }
        (col_ptr, row_idx)
    }

    #[test]
    fn the_cache_hands_back_a_kept_pattern_and_forgets_the_least_recent() {
        let mut cache = SymbolicCache::default();
        let pats: Vec<_> = [5, 6, 7].iter().map(|&n| (n, tridiagonal(n))).collect();
        let mut get = |k: usize| {
            let (n, (c, r)) = &pats[k];
            cache.analyse(*n, c, r).unwrap()
        };
        let a = get(0);
        get(1);
        let a2 = get(0);
        assert!(Arc::ptr_eq(&a, &a2), "a kept pattern was analysed again");
        get(2); // evicts pattern 1, the least recently used
        get(1);
        let a3 = get(0); // pattern 0 was evicted by pattern 1's return
        assert!(!Arc::ptr_eq(&a, &a3));
        assert_eq!(cache.counts(), (1, 5));
        assert_eq!(cache.kept.len(), SymbolicCache::KEEP);
    }
}
