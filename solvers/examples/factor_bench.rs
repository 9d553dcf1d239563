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
    CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Par, Side};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn main() {
    let f = std::env::args().nth(1).expect("problem file");
    let (p, _, _) = read_problem_file(&f, None).expect("problem");
    let Operator::Jacobian(j) = &p.op else {
        panic!("Jacobian form needed")
    };
    let nc = p.len();
    let r = vec![[1.0, 0.0, 0.0]; nc];
    let u = p.velocities(&r);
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
    let _ = u;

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
    let mut trip = Vec::new();
    for d in 0..j.inv_mass.len() {
        if dof_of[d] != usize::MAX {
            trip.push(Triplet::new(dof_of[d], dof_of[d], 1.0 / j.inv_mass[d]));
        }
    }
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
    let t = Instant::now();
    let sym = factorize_symbolic_cholesky(
        kkt.symbolic(),
        Side::Upper,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .unwrap();
    let t_sym = t.elapsed().as_secs_f64();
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
    let times: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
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
            t.elapsed().as_secs_f64()
        })
        .collect();
    println!(
        "LDLt sqd kkt n={n} nnz={} L={} symbolic {:.2e} s numeric median {:.2e} s",
        kkt.compute_nnz(),
        sym.len_val(),
        t_sym,
        median(times)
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
    let times: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            let lu = kf.sp_lu().unwrap();
            let _ = &lu;
            t.elapsed().as_secs_f64()
        })
        .collect();
    println!(
        "LU (symbolic+numeric) of the same matrix: median {:.2e} s",
        median(times)
    );

    // 3. Body space M + Hᵀ C⁻¹ H (upper triangle via triplets; duplicates summed).
    let mut trip = Vec::new();
    for d in 0..j.inv_mass.len() {
        if dof_of[d] != usize::MAX {
            trip.push(Triplet::new(dof_of[d], dof_of[d], 1.0 / j.inv_mass[d]));
        }
    }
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
    let t = Instant::now();
    let sym = factorize_symbolic_cholesky(
        kb.symbolic(),
        Side::Upper,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .unwrap();
    let t_sym = t.elapsed().as_secs_f64();
    let mut lv = vec![0.0; sym.len_val()];
    let req = sym.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
    let mut mem = MemBuffer::new(req);
    let times: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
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
            t.elapsed().as_secs_f64()
        })
        .collect();
    println!(
        "LLt body n={nm} nnz={} L={} symbolic {:.2e} s numeric median {:.2e} s",
        kb.compute_nnz(),
        sym.len_val(),
        t_sym,
        median(times)
    );
}
