//! Property tests of the problem-file readers (issue 18): mutated native `.ccp` files (Jacobian
//! and Delassus form) and Siconos `.dat` files (dimension 2 and 3, dense and sparse-block).
//!
//! Property, for every mutant read through `read_problem_file` (the CLI's path, format
//! detected): either an `Err` whose message is one line naming the file, or a problem that
//! validates, writes back and reads back bit for bit (native), exports to Siconos and reads
//! back, and that NSGS and Clarabel solve without panic and without NaN in the impulses
//! (unless the status says numerical failure). A panic or an abort fails the test.
//!
//! Seeded runners (`mutate::runner`): the same cases every run. The normal run tries
//! `CASES` mutants per base file; `cargo test --release -p ccp-solvers --test
//! fuzz_problem_files -- --ignored` runs 100× more. Failures found are kept below as
//! regression tests with their bytes.

mod io_common;
mod mutate;

use ccp_solvers::clarabel::{Clarabel, ClarabelSettings};
use ccp_solvers::io::{
    Storage, read_native, read_problem_file, read_siconos, write_native, write_siconos,
};
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::{Ccp, Solver, Status};
use io_common::{Mix, random_problem, scratch};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Mutants per base file in the normal run.
const CASES: u32 = 800;

fn native(p: &Ccp) -> Vec<u8> {
    let mut b = Vec::new();
    let meta = ccp_solvers::io::Meta {
        step: Some(7),
        t: Some(0.25),
        dt: Some(1e-3),
        source: Some("fuzz base".into()),
        extra: vec![("warm_start".into(), "step_00000007.warm.csv".into())],
    };
    write_native(&mut b, p, &meta).expect("write native");
    b
}

fn siconos(p: &Ccp, s: Storage) -> Vec<u8> {
    let mut b = Vec::new();
    write_siconos(&mut b, p, s).expect("write siconos");
    b
}

/// Solve with a small budget; the impulses must be finite unless the status says why not.
fn solve_checked(name: &str, s: &mut dyn Solver, p: &Ccp) -> Result<(), String> {
    let mut r = vec![[0.0; 3]; p.len()];
    let info = s
        .solve(p, &mut r)
        .map_err(|e| format!("{name}: a valid problem was refused: {e}"))?;
    let finite = r.iter().flatten().all(|x| x.is_finite());
    if !finite && info.status != Status::NumericalFailure {
        return Err(format!(
            "{name}: non-finite impulses with status {} ({})",
            info.status, info.detail
        ));
    }
    if info.status == Status::Converged && !finite {
        return Err(format!("{name}: converged with non-finite impulses"));
    }
    Ok(())
}

/// What an accepted problem must satisfy.
fn accepted(p: &Ccp) -> Result<(), String> {
    p.validate()
        .map_err(|e| format!("accepted but invalid: {e}"))?;
    let text = native(p);
    let (q, _) = read_native(&text[..]).map_err(|e| format!("written back, not read: {e}"))?;
    // Shortest round-trip formatting tells every bit apart (−0 too), so equal texts are
    // equal bits.
    if native(&q) != text {
        return Err("native round trip changed the problem".into());
    }
    for s in [Storage::Dense, Storage::SparseBlock] {
        let mut b = Vec::new();
        write_siconos(&mut b, p, s).map_err(|e| format!("Siconos export failed: {e}"))?;
        read_siconos(&b[..]).map_err(|e| format!("exported Siconos file not read: {e}"))?;
    }
    let mut nsgs = Nsgs::new(NsgsSettings {
        max_iter: 30,
        ..Default::default()
    });
    solve_checked("nsgs", &mut nsgs, p)?;
    for exact in [true, false] {
        let mut c = Clarabel::new(ClarabelSettings {
            exact,
            max_outer: 5,
            max_iter: 50,
            ..Default::default()
        });
        solve_checked(&c.name(), &mut c, p)?;
    }
    Ok(())
}

static CASE: AtomicUsize = AtomicUsize::new(0);

/// The property of one mutant, read from a file in `dir`.
fn property(dir: &Path, bytes: &[u8]) -> Result<(), String> {
    let path = dir.join(format!("case{}.dat", CASE.fetch_add(1, Ordering::Relaxed)));
    std::fs::write(&path, bytes).map_err(|e| e.to_string())?;
    let res = read_problem_file(&path, None);
    std::fs::remove_file(&path).ok();
    match res {
        Err(e) => mutate::one_line_naming(&e.to_string(), &path.display().to_string()),
        Ok((p, _, _)) => accepted(&p),
    }
}

fn bases_native() -> Vec<Vec<u8>> {
    let j = random_problem(3, 5, 7, Mix::Rolling, true);
    let d = random_problem(4, 4, 5, Mix::Rolling, true).to_delassus();
    vec![native(&j), native(&d)]
}

fn bases_siconos(d3: bool) -> Vec<Vec<u8>> {
    let mix = if d3 { Mix::Rolling } else { Mix::Planar };
    let p = random_problem(5, 4, 5, mix, false);
    let mut v = vec![
        siconos(&p, Storage::Dense),
        siconos(&p, Storage::SparseBlock),
    ];
    let shipped: &[&str] = if d3 {
        &["tiny_rfc2d_dense.dat"]
    } else {
        &["tiny_fc2d_dense.dat", "tiny_fc2d_sbm.dat"]
    };
    for f in shipped {
        v.push(std::fs::read(io_common::example(f)).expect("shipped example"));
    }
    v
}

fn run(name: &str, bases: Vec<Vec<u8>>, cases: u32, seed: u64) {
    let dir = scratch(&format!("fuzz-{name}"));
    // Every base is valid: the property holds trivially there, and it must (else the test
    // would only exercise the error path).
    for b in &bases {
        let path = dir.join("base.dat");
        std::fs::write(&path, b).unwrap();
        let (p, _, _) = read_problem_file(&path, None).expect("base file reads");
        accepted(&p).expect("base file is accepted");
    }
    mutate::fuzz(name, &bases, cases * bases.len() as u32, seed, |b| {
        property(&dir, b)
    });
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn native_files_mutated() {
    run("native", bases_native(), CASES, 1);
}

#[test]
fn siconos_d2_files_mutated() {
    run("siconos-d2", bases_siconos(false), CASES, 2);
}

#[test]
fn siconos_d3_files_mutated() {
    run("siconos-d3", bases_siconos(true), CASES, 3);
}

#[test]
#[ignore = "long run (100x the cases, minutes): cargo test --release -p ccp-solvers --test fuzz_problem_files -- --ignored"]
fn long_run_all_formats() {
    run("native-long", bases_native(), 100 * CASES, 11);
    run("siconos-d2-long", bases_siconos(false), 100 * CASES, 12);
    run("siconos-d3-long", bases_siconos(true), 100 * CASES, 13);
}

/// The format detection sees the first bytes only; a file that is neither is an error naming
/// it (regression: also for bytes that are not UTF-8).
#[test]
fn not_utf8_is_an_error_naming_the_file() {
    let dir = scratch("fuzz-utf8");
    let path = dir.join("bad.ccp");
    std::fs::write(&path, b"kneader-ccp 1\n\xff\xfe\n").unwrap();
    let e = read_problem_file(&path, None).unwrap_err().to_string();
    mutate::one_line_naming(&e, &path.display().to_string()).unwrap();
}

/// Regression (found by the long run): format detection sliced the first 256 bytes inside a
/// multi-byte character and panicked. Here 'ü' occupies bytes 255..257.
#[test]
fn regression_detection_cuts_at_a_character_boundary() {
    let dir = scratch("fuzz-boundary");
    let path = dir.join("boundary.ccp");
    let mut text = String::from("kneader-ccp 1\n#");
    while text.len() < 255 {
        text.push('a');
    }
    text.push_str("\u{fc}\ncontacts 0\noperator delassus\nblocks 0\nend\n");
    assert_eq!(&text.as_bytes()[255..257], "\u{fc}".as_bytes());
    let (p, _, _) = read_problem_file(path_with(&path, &text), None).expect("valid file");
    assert!(p.is_empty());
}

/// Regression (found by the normal run): a valid-looking Jacobian problem whose entries near
/// 1e308 overflow in W = H M⁻¹ Hᵀ made the Siconos writer panic ("exponent form") on an
/// infinite entry; such a problem is now refused by `validate`, naming the contact.
#[test]
fn regression_overflowing_w_is_refused_by_name() {
    let dir = scratch("fuzz-overflow");
    let text = "kneader-ccp 1\ncontacts 1\nlaw 0 N 0e0 0e0 0e0\noperator jacobian\nbodies 2\n\
                body 0 0e0 0e0 0e0 0e0 0e0 0e0\nbody 1 1e0 1e0 1e0 0e0 0e0 0e0\ncontact 0 0 1\n\
                jac 0 N 0e0 0e0 0e0 0e0 1e308 0e0\njac 0 T 0e0 0e0 0e0 0e0 0e0 0e0\n\
                jac 0 R 0e0 0e0 0e0 0e0 0e0 0e0\nb 0 0e0 0e0 0e0\nend\n";
    let path = path_with(&dir.join("overflow.ccp"), text);
    let e = read_problem_file(&path, None).unwrap_err().to_string();
    mutate::one_line_naming(&e, &path.display().to_string()).unwrap();
    assert!(e.contains("contact 0") && e.contains("overflow"), "{e}");
}

fn path_with(path: &Path, text: &str) -> std::path::PathBuf {
    std::fs::write(path, text).unwrap();
    path.to_path_buf()
}

/// Regression (found by the long run): a Siconos file whose W_nn is subnormal (1e-320) with
/// μ = 0 gave the local solver r_n = ∞ and a clamp bound 0·∞ = NaN, and `f64::clamp` panicked
/// inside NSGS. Now the NaN reaches the residual and the solve reports it.
#[test]
fn regression_subnormal_w_nn_does_not_panic() {
    let dir = scratch("fuzz-subnormal");
    let text = "2\n1\n0\n2\n2\n2\t2\n1e-320 0\n0 1\n-1 0\n0\n";
    let path = path_with(&dir.join("subnormal.dat"), text);
    let (p, _, _) = read_problem_file(&path, None).expect("a valid file");
    accepted(&p).unwrap();
    let mut r = vec![[0.0; 3]; 1];
    let info = Nsgs::default().solve(&p, &mut r).unwrap();
    assert!(
        r.iter().flatten().all(|x| x.is_finite()) || info.status == Status::NumericalFailure,
        "{info:?} {r:?}"
    );
}

/// Regression (found by the long run): the symmetry check scaled its tolerance by the largest
/// entry of W, so one entry of 1e308 let the reader accept a W whose blocks (0, 1) and (1, 0)
/// differ by 1, which Clarabel's dual form (a check of its own, on fewer rows) then refused.
/// The check is now local (√(W_ii W_jj)) and shared by the reader and Clarabel.
#[test]
fn regression_one_huge_entry_does_not_hide_asymmetry() {
    let dir = scratch("fuzz-asym");
    // d = 2, two contacts, dense: W_01 (n,n) = 1, W_10 (n,n) = 0, W_tt of contact 1 = 1e308.
    let text = "2\n2\n0\n4\n4\n4\t4\n\
                1 0 0 0\n0 1 0 0\n1 0 1 0\n0 0 0 1e308\n\
                -1 0 -1 0\n0 0\n";
    let path = path_with(&dir.join("asym.dat"), text);
    let e = read_problem_file(&path, None).unwrap_err().to_string();
    mutate::one_line_naming(&e, &path.display().to_string()).unwrap();
    assert!(e.contains("not symmetric"), "{e}");
}
