//! Siconos `.dat` import/export: round trips, the shipped examples (the 10-disc stacks solved
//! to their analytic answer), padding, and refusal of malformed files.

mod io_common;

use ccp_solvers::io::{
    Format, IoError, SiconosHeader, Storage, read_problem_file, read_siconos, read_siconos_file,
    write_siconos,
};
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::{Ccp, N, Operator, R, Rows, Solver, Status, T, residuals};
use io_common::{Mix, dense_w, example, random_problem};

fn export(p: &Ccp, s: Storage) -> String {
    let mut buf = Vec::new();
    write_siconos(&mut buf, p, s).expect("export");
    String::from_utf8(buf).unwrap()
}

fn import(text: &str) -> Result<(Ccp, SiconosHeader), IoError> {
    read_siconos(text.as_bytes())
}

fn w_entry(p: &Ccp, a: usize, b: usize, i: usize, j: usize) -> f64 {
    let Operator::Delassus(d) = &p.op else {
        panic!("delassus")
    };
    (d.row_ptr[a]..d.row_ptr[a + 1])
        .find(|&k| d.cols[k] as usize == b)
        .map_or(0.0, |k| d.blocks[k][i][j])
}

#[test]
fn export_then_import_reproduces_w_q_and_the_laws_with_decoupled_padding() {
    for (seed, mix, d) in [(11, Mix::Planar, 2), (12, Mix::Rolling, 3)] {
        let p = random_problem(seed, 10, 12, mix, true);
        let w = dense_w(&p);
        let q = p.q();
        for storage in [Storage::Dense, Storage::SparseBlock] {
            let (s, h) = import(&export(&p, storage)).expect("import");
            assert_eq!(
                h,
                SiconosHeader {
                    dimension: d,
                    storage
                }
            );
            assert_eq!(s.len(), p.len());
            let wmax = w
                .iter()
                .flatten()
                .flatten()
                .flatten()
                .fold(0.0f64, |m, x| m.max(x.abs()));
            let Operator::Delassus(sd) = &s.op else {
                panic!()
            };
            for a in 0..p.len() {
                let (la, ls) = (p.laws[a], s.laws[a]);
                assert_eq!(ls.rows, if d == 2 { Rows::NT } else { Rows::NTR });
                assert_eq!(ls.mu, if la.rows.has_t() { la.mu } else { 0.0 });
                assert_eq!(ls.mu_r, if la.rows.has_r() { la.mu_r } else { 0.0 });
                for i in 0..d {
                    let expect_q = if la.rows.has(i) { q[a][i] } else { 0.0 };
                    assert_eq!(sd.q[a][i], expect_q, "q contact {a} row {i}");
                    for b in 0..p.len() {
                        for j in 0..d {
                            let lb = p.laws[b];
                            let got = w_entry(&s, a, b, i, j);
                            let want = if la.rows.has(i) && lb.rows.has(j) {
                                w[a][b][i][j]
                            } else if a == b && i == j {
                                w[a][a][N][N] // decoupled padding row
                            } else {
                                0.0
                            };
                            assert!(
                                (got - want).abs() <= 1e-14 * wmax,
                                "W ({a},{b}) [{i}][{j}]: {got} vs {want}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn kneader_written_files_read_back_identically() {
    for (seed, mix) in [
        (21, Mix::AllNT),
        (22, Mix::AllNTR),
        (23, Mix::Planar),
        (24, Mix::Rolling),
    ] {
        let p = random_problem(seed, 8, 10, mix, false);
        for storage in [Storage::Dense, Storage::SparseBlock] {
            let text = export(&p, storage);
            let (s, _) = import(&text).expect("import");
            let again = export(&s, storage);
            assert_eq!(
                again, text,
                "seed {seed} {storage:?}: re-export is byte-identical"
            );
            let (s2, _) = import(&again).expect("re-import");
            assert_eq!(s2, s, "seed {seed} {storage:?}");
        }
        // Both storages describe the same problem.
        let (sd, _) = import(&export(&p, Storage::Dense)).unwrap();
        let (ss, _) = import(&export(&p, Storage::SparseBlock)).unwrap();
        let r: Vec<[f64; 3]> = (0..p.len()).map(|a| [0.1 + a as f64, -0.2, 0.05]).collect();
        assert_eq!(sd.velocities(&r), ss.velocities(&r));
    }
}

#[test]
fn packings_with_mixed_rows_and_cohesion_round_trip() {
    use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
    for (seed, mu_r) in [(5, 0.0), (6, 0.2)] {
        let opts = RandomCcpOptions {
            mixed_rows: mu_r > 0.0,
            mu_r,
            cohesion: 0.03,
            ..RandomCcpOptions::packing(6, 5)
        };
        let p = random_ccp(seed, opts);
        let d = if p.laws.iter().any(|l| l.rows.has_r()) {
            3
        } else {
            2
        };
        for storage in [Storage::Dense, Storage::SparseBlock] {
            let text = export(&p, storage);
            let (s, h) = import(&text).unwrap();
            assert_eq!(h.dimension, d);
            assert_eq!(export(&s, storage), text);
            // Same velocities for any impulses on the present rows.
            let r: Vec<[f64; 3]> = p
                .laws
                .iter()
                .enumerate()
                .map(|(a, l)| {
                    let m = l.rows.mask();
                    [0.3 + 0.01 * a as f64, -0.05 * m[T], 0.02 * m[R]]
                })
                .collect();
            let (u0, u1) = (p.velocities(&r), s.velocities(&r));
            for a in 0..p.len() {
                for k in 0..3 {
                    let want = if p.laws[a].rows.has(k) { u0[a][k] } else { 0.0 };
                    assert!((u1[a][k] - want).abs() < 1e-12, "contact {a} row {k}");
                }
            }
        }
    }
}

#[test]
fn padded_files_are_solved_by_clarabel_in_dual_form() {
    // Padding rows carry μ = 0 (or μ_R = 0): their cone is x_t = 0 with x_n ≥ 0 stated
    // explicitly (the faces μ x_n ± x_t ≥ 0 no longer imply it). Regression test.
    use ccp_solvers::clarabel::{Clarabel, ClarabelSettings, Form};
    for (seed, mix) in [(51, Mix::Planar), (52, Mix::Rolling)] {
        let p = random_problem(seed, 10, 8, mix, true);
        let (s, _) = import(&export(&p, Storage::SparseBlock)).unwrap();
        for exact in [false, true] {
            let mut c = Clarabel::new(ClarabelSettings {
                exact,
                form: Form::Dual,
                tol: 1e-9,
                ..ClarabelSettings::default()
            });
            let mut r = vec![[0.0; 3]; s.len()];
            let info = c.solve(&s, &mut r).expect("solve");
            let res = residuals(&s, &r);
            assert_eq!(
                info.status,
                Status::Converged,
                "seed {seed} exact {exact}: {info:?}"
            );
            let judged = if exact { res.exact } else { res.relaxed };
            assert!(
                judged < 1e-7 && res.max_cone_violation < 1e-9,
                "seed {seed} exact {exact}: {res:?}"
            );
        }
    }
}

#[test]
fn padding_leaves_the_solution_and_the_error_unchanged() {
    for (seed, mix) in [(31, Mix::Planar), (32, Mix::Rolling)] {
        let p = random_problem(seed, 10, 8, mix, true);
        let mut nsgs = Nsgs::new(NsgsSettings {
            tol: 1e-13,
            max_iter: 100_000,
            ..NsgsSettings::default()
        });
        let mut r = vec![[0.0; 3]; p.len()];
        let info = nsgs.solve(&p, &mut r).expect("solve");
        assert_eq!(info.status, Status::Converged);
        let (s, _) = import(&export(&p, Storage::SparseBlock)).unwrap();
        let mut rs = vec![[0.0; 3]; s.len()];
        let info = nsgs.solve(&s, &mut rs).expect("solve imported");
        assert_eq!(info.status, Status::Converged);
        let scale = r.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        for a in 0..p.len() {
            for k in [N, T, R] {
                let want = if p.laws[a].rows.has(k) { r[a][k] } else { 0.0 };
                assert!(
                    (rs[a][k] - want).abs() <= 1e-9 * scale,
                    "contact {a} row {k}: {} vs {want}",
                    rs[a][k]
                );
            }
        }
        // The padded problem judges any impulses as the original does (same errors, same norms);
        // compared away from the solution, where the residual is not round-off.
        let rp: Vec<[f64; 3]> = r
            .iter()
            .map(|x| [0.9 * x[N] + 0.01, 0.5 * x[T] - 0.002, 1.1 * x[R]])
            .collect();
        let rp_padded: Vec<[f64; 3]> = rp
            .iter()
            .zip(&p.laws)
            .map(|(x, l)| {
                let m = l.rows.mask();
                [x[0] * m[0], x[1] * m[1], x[2] * m[2]]
            })
            .collect();
        let (e0, e1) = (residuals(&p, &rp), residuals(&s, &rp_padded));
        assert!(e0.siconos > 1e-3, "{e0:?}");
        assert!(
            (e0.siconos - e1.siconos).abs() <= 1e-12 * e0.siconos.max(1e-300) + 1e-18,
            "{e0:?} vs {e1:?}"
        );
        assert!(
            (e0.exact - e1.exact).abs() <= 1e-12 * e0.exact.max(1e-300) + 1e-18,
            "{e0:?} vs {e1:?}"
        );
    }
}

#[test]
fn every_shipped_example_is_read() {
    let dir = example("");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "dat"))
        .collect();
    names.sort();
    assert!(names.len() >= 5, "{names:?}");
    for path in names {
        let (p, h) = read_siconos_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let (p2, _, f) = read_problem_file(&path, None).unwrap();
        assert_eq!((p2, f), (p.clone(), Format::Siconos));
        let name = path.file_name().unwrap().to_str().unwrap();
        let rolling = name.starts_with("r") || name.contains("rfc2d");
        assert_eq!(h.dimension, if rolling { 3 } else { 2 }, "{name}");
        assert_eq!(
            h.storage,
            if name.contains("dense") {
                Storage::Dense
            } else {
                Storage::SparseBlock
            },
            "{name}"
        );
        // Our writer reproduces the same problem from it.
        let (back, _) = import(&export(&p, h.storage)).unwrap();
        assert_eq!(back, p, "{name}");
    }
    // The stacks were written by Siconos's own writer (%32.24e): ours reproduces them byte for byte.
    for name in ["stack10_sbm.dat", "rstack10_sbm.dat"] {
        let text = std::fs::read_to_string(example(name)).unwrap();
        let (p, _) = import(&text).unwrap();
        assert!(
            export(&p, Storage::SparseBlock) == text,
            "{name}: re-export differs from the Siconos-written file"
        );
    }
    // The two tiny fc2d files hold the same problem in the two storages.
    let (a, _) = read_siconos_file(example("tiny_fc2d_dense.dat")).unwrap();
    let (b, _) = read_siconos_file(example("tiny_fc2d_sbm.dat")).unwrap();
    assert_eq!(a, b);
}

/// Solve tightly with NSGS, from zero.
fn nsgs(p: &Ccp, tol: f64) -> Vec<[f64; 3]> {
    let mut r = vec![[0.0; 3]; p.len()];
    let info = Nsgs::new(NsgsSettings {
        tol,
        max_iter: 200_000,
        ..NsgsSettings::default()
    })
    .solve(p, &mut r)
    .expect("solve");
    assert_eq!(info.status, Status::Converged, "{info:?}");
    r
}

#[test]
fn tiny_examples_solve_to_their_hand_solution() {
    // tiny_fc2d: W = [[2,0,1,0],[0,6,0,-1],[1,0,2,0],[0,-1,0,6]], q = (-1, 0.2, -0.4, -0.1),
    // μ = (0.3, 0.5). Contact 1 open (r = 0); contact 0 sticks: 2 r_n = 1, 6 r_t = −0.2, and
    // then u_1n = r_0n − 0.4 = 0.1 > 0, |r_0t| = 1/30 ≤ 0.3 · 0.5.
    let (p, _) = read_siconos_file(example("tiny_fc2d_sbm.dat")).unwrap();
    let r = nsgs(&p, 1e-14);
    let want = [[0.5, -1.0 / 30.0, 0.0], [0.0, 0.0, 0.0]];
    for a in 0..2 {
        for k in 0..3 {
            assert!((r[a][k] - want[a][k]).abs() < 1e-12, "{r:?}");
        }
    }
    assert!(residuals(&p, &r).siconos < 1e-12);
    // tiny_rfc2d: one contact, W = [[2,0,0],[0,6,0.5],[0,0.5,4]], q = (−1, 0.3, 0.2), μ = 0.5,
    // μ_R = 0.1. Sticking and rolling-locked: r_n = 0.5 and (r_t, m_r) solves the 2×2 system
    // [[6, 0.5],[0.5, 4]] (r_t, m_r) = −(0.3, 0.2), inside the cone (|r_t| ≤ 0.25, |m_r| ≤ 0.05).
    let (p, _) = read_siconos_file(example("tiny_rfc2d_dense.dat")).unwrap();
    let r = nsgs(&p, 1e-14);
    let det: f64 = 6.0 * 4.0 - 0.25;
    let (rt, mr) = (
        -(0.3 * 4.0 - 0.5 * 0.2) / det,
        -(6.0 * 0.2 - 0.5 * 0.3) / det,
    );
    assert!(rt.abs() <= 0.25 && mr.abs() <= 0.05);
    let want = [0.5, rt, mr];
    for k in 0..3 {
        assert!((r[0][k] - want[k]).abs() < 1e-12, "{r:?} vs {want:?}");
    }
}

#[test]
fn ten_disc_stacks_solve_to_the_analytic_impulses() {
    // Discs of radius R = 0.5 (W_nn = 1/m = 4/π at the ground contact), stacked on the ground:
    // contact 0 is ground–disc 0, contact k joins disc k−1 and disc k. In one step of h = 0.01
    // under g = 9.81 contact k carries the weight impulse of the N − k discs above it.
    let (m, g, h, nd) = (std::f64::consts::PI * 0.25, 9.81, 0.01, 10usize);
    for (name, d) in [("stack10_sbm.dat", 2), ("rstack10_sbm.dat", 3)] {
        let (p, hd) = read_siconos_file(example(name)).unwrap();
        assert_eq!((hd.dimension, p.len()), (d, nd));
        assert!(
            (p.diagonal_block(0)[N][N] - 1.0 / m).abs() < 1e-14,
            "R = 0.5 discs"
        );
        let r = nsgs(&p, 1e-13);
        for (k, rk) in r.iter().enumerate() {
            let want = (nd - k) as f64 * m * g * h;
            assert!(
                (rk[N] - want).abs() <= 1e-9 * want,
                "{name} contact {k}: r_n = {} vs {want}",
                rk[N]
            );
            assert!(
                rk[T].abs() <= 1e-10 * want && rk[R].abs() <= 1e-10 * want,
                "{name} contact {k}: {rk:?}"
            );
        }
        assert!(residuals(&p, &r).siconos < 1e-10);
    }
}

fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "test edit: '{from}' not in file");
    text.replacen(from, to, 1)
}

fn tokens_replaced(text: &str, index: usize, with: &str) -> String {
    // Replace the index-th whitespace token (0-based), keeping the line layout.
    let mut count = 0;
    let mut out = String::new();
    for line in text.split_inclusive('\n') {
        let mut l = String::new();
        for (i, piece) in line
            .split_inclusive(|c: char| c.is_whitespace())
            .enumerate()
        {
            let _ = i;
            let tok = piece.trim_end();
            if !tok.is_empty() {
                if count == index {
                    l.push_str(with);
                    l.push_str(&piece[tok.len()..]);
                } else {
                    l.push_str(piece);
                }
                count += 1;
            } else {
                l.push_str(piece);
            }
        }
        out.push_str(&l);
    }
    out
}

#[test]
fn malformed_siconos_files_are_refused_with_a_named_reason() {
    let dense = std::fs::read_to_string(example("tiny_fc2d_dense.dat")).unwrap();
    let sbm = std::fs::read_to_string(example("tiny_fc2d_sbm.dat")).unwrap();
    let roll = std::fs::read_to_string(example("tiny_rfc2d_dense.dat")).unwrap();
    // Tokens of tiny_fc2d_dense: d nc st n n n n (lines 1-6) | 16 entries (7..23, lines 7-10, one
    // column a line) | q (23..27, line 11) | mu (27, 28, line 12).
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "truncated",
            dense[..dense.len() - 5].to_string(),
            &["unexpected end of file", "mu[1]"],
        ),
        (
            "cut in q",
            dense[..dense.len() - 13].to_string(),
            &["unexpected end of file", "q[3]"],
        ),
        (
            "empty",
            String::new(),
            &["unexpected end of file", "dimension"],
        ),
        (
            "wrong nc",
            edit(&dense, "2\n2\n0\n4", "2\n3\n0\n4"),
            &["line 4", "row count", "expected 6"],
        ),
        (
            "dimension",
            edit(&dense, "2\n2\n0", "4\n2\n0"),
            &["line 1", "dimension 4"],
        ),
        (
            "huge nc",
            edit(&dense, "2\n2\n0", "2\n100000000000\n0"),
            &["unexpected end of file", "100000000000 contacts"],
        ),
        (
            "huge dense",
            edit(&dense, "2\n2\n0\n4\n4\n4\t4", "2\n20\n0\n40\n40\n40\t40"),
            &["40×40 dense"],
        ),
        (
            "csparse",
            edit(&dense, "2\n2\n0\n", "2\n2\n2\n"),
            &["storage type 2", "CSparse", "dense (0) or sparse-block (1)"],
        ),
        (
            "storage 7",
            edit(&dense, "2\n2\n0\n", "2\n2\n7\n"),
            &["line 3", "unknown storage type 7"],
        ),
        (
            "nan in W",
            tokens_replaced(&dense, 8, "nan"),
            &["line 7", "not a finite number", "row 1, column 0"],
        ),
        (
            "nan in q",
            tokens_replaced(&dense, 24, "NaN"),
            &["line 11", "q[1]", "not a finite number"],
        ),
        (
            "inf in mu",
            tokens_replaced(&dense, 27, "inf"),
            &["line 12", "mu[0]", "not a finite number"],
        ),
        (
            "word",
            tokens_replaced(&dense, 12, "x1.0"),
            &["line 8", "expected a number", "x1.0"],
        ),
        (
            "negative mu",
            tokens_replaced(&dense, 28, "-0.5"),
            &["line 12", "mu[1] = -0.5 is negative"],
        ),
        (
            "negative mu_r",
            tokens_replaced(&roll, 20, "-0.1"),
            &["mu_r[0] = -0.1 is negative"],
        ),
        (
            "non-symmetric",
            tokens_replaced(&dense, 9, "0.5"),
            &["not symmetric", "(0, 1)"],
        ),
        (
            "trailing",
            format!("{dense}0.7\n"),
            &["line 13", "unexpected '0.7'"],
        ),
        (
            "no mu_r",
            roll.lines()
                .take(roll.lines().count() - 1)
                .collect::<Vec<_>>()
                .join("\n"),
            &["unexpected end of file", "mu_r", "3D friction-contact"],
        ),
        (
            "singular",
            tokens_replaced(&dense, 7, "0.0"),
            &["contact 0", "W_nn is not positive"],
        ),
    ];
    for (name, text, needles) in &cases {
        let err = import(text).map(|_| ()).expect_err(name).to_string();
        assert!(!err.contains('\n'), "{name}: one line: {err}");
        for n in *needles {
            assert!(err.contains(n), "{name}: '{err}' lacks '{n}'");
        }
    }
    // Sparse-block specifics. Tokens: d nc st n n nb bn bn | rs(2) cs(2) | f1 f2 | rowptr(3) cols(4) | blocks.
    let sbm_cases: Vec<(&str, String, &[&str])> = vec![
        // Drop block (0, 0): 3 blocks, row pointers 0 1 3, columns 1 0 1, then blocks 0..2.
        (
            "missing diagonal",
            {
                let head = "2\n2\n1\n4\n4\n3\n2\n2\n2\t4\n2\t4\n3\n3\n0\t1\t3\n1\t0\t1\n";
                let blocks =
                    "0\n1.0\n0.0\n0.0\n-1.0\n1\n1.0\n0.0\n0.0\n-1.0\n2\n2.0\n0.0\n0.0\n6.0\n";
                format!("{head}{blocks}-1.0 0.2 -0.4 -0.1\n0.3 0.5\n")
            },
            &["contact 0", "diagonal block missing"],
        ),
        (
            "block size",
            edit(&sbm, "2\t4\n2\t4", "3\t4\n2\t4"),
            &["line 9", "cumulative block-row size 0"],
        ),
        (
            "row pointers",
            edit(&sbm, "0\t2\t4", "0\t2\t5"),
            &["line 13", "block row pointer"],
        ),
        (
            "column order",
            edit(&sbm, "0\t1\t0\t1", "1\t0\t0\t1"),
            &["line 14", "not increasing"],
        ),
        (
            "block number",
            edit(&sbm, "\n3\n2.0", "\n5\n2.0"),
            &["the number of block 3 is 5"],
        ),
    ];
    for (name, text, needles) in &sbm_cases {
        let err = import(text).map(|_| ()).expect_err(name).to_string();
        for n in *needles {
            assert!(err.contains(n), "{name}: '{err}' lacks '{n}'");
        }
    }
}

/// Writes a ~1000-contact packing (`testing::random_ccp`, 18 × 18 discs, cohesion; with and
/// without rolling) as native and Siconos sparse-block files into `$KNEADER_IO_EXPORT` (for the
/// measurements in `notes/problem-files.md`). Run with
/// `KNEADER_IO_EXPORT=/tmp/pk cargo test --release -p ccp-solvers --test io_siconos -- --ignored --nocapture`.
#[test]
#[ignore = "writes measurement files; needs KNEADER_IO_EXPORT"]
fn export_packing_for_measurements() {
    use ccp_solvers::io::{Meta, write_native_file, write_siconos_file};
    use ccp_solvers::testing::{RandomCcpOptions, random_ccp};
    let Some(dir) = std::env::var_os("KNEADER_IO_EXPORT") else {
        eprintln!("set KNEADER_IO_EXPORT to a directory");
        return;
    };
    let dir = std::path::PathBuf::from(dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, mu_r) in [("packing18", 0.2), ("packing18-fc2d", 0.0)] {
        let p = random_ccp(
            1,
            RandomCcpOptions {
                mu_r,
                cohesion: 0.02,
                ..RandomCcpOptions::packing(18, 18)
            },
        );
        let meta = Meta {
            source: Some(format!("testing::random_ccp seed 1, 18x18, mu_r {mu_r}")),
            ..Meta::default()
        };
        let t = std::time::Instant::now();
        write_native_file(dir.join(format!("{name}.ccp")), &p, &meta).unwrap();
        let t_native = t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        write_siconos_file(
            dir.join(format!("{name}_sbm.dat")),
            &p,
            Storage::SparseBlock,
        )
        .unwrap();
        let t_sbm = t.elapsed().as_secs_f64();
        eprintln!(
            "{name}: {} contacts, {} rows; write native {t_native:.3} s, sbm {t_sbm:.3} s",
            p.len(),
            p.row_count()
        );
    }
}
