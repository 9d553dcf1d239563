//! Cost of the sparse factorisations a Newton step could use, on one recorded problem:
//! faer LU of the body-space KKT matrix (what `newton` factorises), LDLᵀ of the symmetric
//! quasi-definite KKT `[M Hᵀ; H −C]`, and LLᵀ of the body-space matrix `M + Hᵀ C⁻¹ H`
//! (movable dofs only; `C` a compliance of 1e-3/ρ per row). Development diagnostic.
//!
//! ```text
//! cargo run --release -p ccp-solvers --example factor_bench -- REC/step_00000300.ccp
//! ```

use std::time::Instant;

use ccp_solvers::io::read_problem_file;
use ccp_solvers::{DOF, Operator};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Par, Side};

/// Median wall time of 7 calls of `f` (what it returns is dropped after the clock stops).
fn median_time<R>(mut f: impl FnMut() -> R) -> f64 {
    let mut v: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            let out = f();
            let dt = t.elapsed().as_secs_f64();
            drop(out);
            dt
        })
        .collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// The mass diagonal of the movable dofs (`dof_of[d]` their index, `usize::MAX` if fixed).
fn mass_triplets(inv_mass: &[f64], dof_of: &[usize]) -> Vec<Triplet<usize, usize, f64>> {
    (0..inv_mass.len())
        .filter(|&d| dof_of[d] != usize::MAX)
        .map(|d| Triplet::new(dof_of[d], dof_of[d], 1.0 / inv_mass[d]))
        .collect()
}

/// AMD symbolic Cholesky of an upper triangle, and its time.
fn symbolic(m: &SparseColMat<usize, f64>) -> (SymbolicCholesky<usize>, f64) {
    let t = Instant::now();
    let sym = factorize_symbolic_cholesky(
        m.symbolic(),
        Side::Upper,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .unwrap();
    (sym, t.elapsed().as_secs_f64())
}

fn main() {
    let f = std::env::args().nth(1).expect("problem file");
    let (p, _, _) = read_problem_file(&f, None).expect("problem");
    let Operator::Jacobian(j) = &p.op else {
        panic!("Jacobian form needed")
    };
    let nc = p.len();
    let rho: Vec<[f64; 3]> = (0..nc)
        .map(|a| {
            let w = p.diagonal_block(a);
            [
                1.0 / w[0][0],
                1.0 / w[1][1].max(1e-300),
                1.0 / w[2][2].max(1e-300),
            ]
        })
        .collect();
    let comp: Vec<[f64; 3]> = rho.iter().map(|x| x.map(|v| 1e-3 / v)).collect();

    // Movable dofs.
    let mut dof_of = vec![usize::MAX; j.inv_mass.len()];
    let mut nm = 0;
    for (d, &im) in j.inv_mass.iter().enumerate() {
        if im != 0.0 {
            dof_of[d] = nm;
            nm += 1;
        }
    }
    let mut rows = Vec::new();
    for a in 0..nc {
        for k in 0..3 {
            if p.laws[a].rows.has(k) {
                rows.push((a, k));
            }
        }
    }
    let nr = rows.len();
    // 2. SQD KKT, upper triangle.
    let mut trip = mass_triplets(&j.inv_mass, &dof_of);
    for (i, &(a, k)) in rows.iter().enumerate() {
        let [bi, bj] = j.bodies[a];
        for (s, b) in [bi, bj].into_iter().enumerate() {
            for kk in 0..DOF {
                let d = b as usize * DOF + kk;
                if dof_of[d] != usize::MAX && j.jac[a][k][s * DOF + kk] != 0.0 {
                    trip.push(Triplet::new(dof_of[d], nm + i, j.jac[a][k][s * DOF + kk]));
                }
            }
        }
        trip.push(Triplet::new(nm + i, nm + i, -comp[a][k]));
    }
    let n = nm + nr;
    let trip_sqd = trip.clone();
    let kkt = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip).unwrap();
    let (sym, t_sym) = symbolic(&kkt);
    let mut lv = vec![0.0; sym.len_val()];
    let mut signs = vec![1i8; n];
    for s in signs.iter_mut().skip(nm) {
        *s = -1;
    }
    let req = StackReq::any_of(&[
        sym.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
        sym.solve_in_place_scratch::<f64>(1, Par::Seq),
    ]);
    let mut mem = MemBuffer::new(req);
    let t_num = median_time(|| {
        sym.factorize_numeric_ldlt(
            &mut lv,
            kkt.as_ref(),
            Side::Upper,
            faer::linalg::cholesky::ldlt::factor::LdltRegularization {
                dynamic_regularization_signs: Some(&signs),
                dynamic_regularization_delta: 1e-14,
                dynamic_regularization_epsilon: 1e-30,
            },
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .unwrap();
    });
    println!(
        "LDLt sqd kkt n={n} nnz={} L={} symbolic {t_sym:.2e} s numeric median {t_num:.2e} s",
        kkt.compute_nnz(),
        sym.len_val(),
    );

    // 2b. faer's LU of the same matrix (full storage): what an unsymmetric Newton matrix of
    // this pattern costs.
    let mut full = Vec::new();
    for t in &trip_sqd {
        full.push(Triplet::new(t.row, t.col, t.val));
        if t.row != t.col {
            full.push(Triplet::new(t.col, t.row, t.val));
        }
    }
    let kf = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &full).unwrap();
    let t_lu = median_time(|| kf.sp_lu().unwrap());
    println!("LU (symbolic+numeric) of the same matrix: median {t_lu:.2e} s");

    // 3. Body space M + Hᵀ C⁻¹ H (upper triangle via triplets; duplicates summed).
    let mut trip = mass_triplets(&j.inv_mass, &dof_of);
    for &(a, k) in &rows {
        let [bi, bj] = j.bodies[a];
        let ents: Vec<(usize, f64)> = [bi, bj]
            .into_iter()
            .enumerate()
            .flat_map(|(s, b)| (0..DOF).map(move |kk| (b as usize * DOF + kk, s * DOF + kk)))
            .filter(|&(d, _)| dof_of[d] != usize::MAX)
            .map(|(d, c)| (dof_of[d], j.jac[a][k][c]))
            .collect();
        for &(x, hx) in &ents {
            for &(y, hy) in &ents {
                if x <= y {
                    trip.push(Triplet::new(x, y, hx * hy / comp[a][k]));
                }
            }
        }
    }
    let kb = SparseColMat::<usize, f64>::try_new_from_triplets(nm, nm, &trip).unwrap();
    let (sym, t_sym) = symbolic(&kb);
    let mut lv = vec![0.0; sym.len_val()];
    let req = sym.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
    let mut mem = MemBuffer::new(req);
    let t_num = median_time(|| {
        sym.factorize_numeric_llt(
            &mut lv,
            kb.as_ref(),
            Side::Upper,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .unwrap();
    });
    println!(
        "LLt body n={nm} nnz={} L={} symbolic {t_sym:.2e} s numeric median {t_num:.2e} s",
        kb.compute_nnz(),
        sym.len_val(),
    );
}
