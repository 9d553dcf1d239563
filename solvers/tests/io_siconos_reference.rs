//! Against real Siconos (numerics 4.4 through Debian's python3-siconos): kneader-written files
//! are solved by Siconos, and
//! - Siconos's own error (`fc2d_compute_error` / `rolling_fc2d_compute_error`, called at full
//!   precision by `tests/data/siconos/siconos_error.py`) equals our
//!   [`ccp_solvers::Residuals::siconos`] on the same impulses, on the imported (padded) problem
//!   and on the original one;
//! - the `error` column of `siconos_solve.py` (printed to 7 digits) agrees likewise;
//! - Siconos's solution equals our NSGS solution of the original problem, padding rows zero.
//!
//! SKIPS (prints why) when `/usr/bin/python3 -c "import siconos.numerics"` fails; CI installs
//! Siconos, so it runs there.

mod io_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use ccp_solvers::io::{Storage, read_siconos_file, write_siconos_file};
use ccp_solvers::nsgs::{Nsgs, NsgsSettings};
use ccp_solvers::{Ccp, Solver, Status, residuals};
use io_common::{Mix, example, random_problem, scratch};

const PY: &str = "/usr/bin/python3";

fn siconos_available() -> bool {
    let ok = Command::new(PY)
        .args(["-c", "import siconos.numerics"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!(
            "SKIPPED: `{PY} -c \"import siconos.numerics\"` fails (install python3-siconos to run this test)"
        );
    }
    ok
}

fn run(args: &[&str]) -> String {
    let out = Command::new(PY).args(args).output().expect("run python");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

struct SiconosRun {
    error: f64,
    info: i64,
    r: Vec<[f64; 3]>,
}

/// Solve `file` with Siconos's `solver`; the solution is read from its CSV (all d rows).
fn siconos_solve(
    file: &Path,
    solver: &str,
    tol: f64,
    max_iter: usize,
    d: usize,
    sol: &Path,
) -> SiconosRun {
    let script = example("siconos_solve.py");
    let line = run(&[
        script.to_str().unwrap(),
        file.to_str().unwrap(),
        solver,
        &tol.to_string(),
        "--max-iter",
        &max_iter.to_string(),
        "--repeat",
        "1",
        "--solution",
        sol.to_str().unwrap(),
    ]);
    // solver,tolerance,iterations,error,time_s,info,solver_residual,nc,storage
    let f: Vec<&str> = line.trim().split(',').collect();
    let error: f64 = f[3].parse().unwrap();
    let info: i64 = f[5].parse().unwrap();
    let nc: usize = f[7].parse().unwrap();
    let mut r = vec![[0.0; 3]; nc];
    for l in std::fs::read_to_string(sol).unwrap().lines().skip(1) {
        let v: Vec<&str> = l.split(',').collect();
        let (c, k): (usize, usize) = (v[0].parse().unwrap(), v[1].parse().unwrap());
        assert!(k < d);
        r[c][k] = v[2].parse().unwrap();
    }
    SiconosRun { error, info, r }
}

/// Siconos's error of the impulses in each CSV, full precision.
fn siconos_errors(file: &Path, csvs: &[PathBuf]) -> Vec<f64> {
    let script = example("siconos_error.py");
    let mut args = vec![
        script.to_str().unwrap().to_string(),
        file.to_str().unwrap().to_string(),
    ];
    args.extend(csvs.iter().map(|p| p.to_str().unwrap().to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&args)
        .lines()
        .map(|l| l.trim().parse().unwrap())
        .collect()
}

fn write_csv(path: &Path, r: &[[f64; 3]], d: usize) {
    let mut s = String::from("contact,row,r\n");
    for (a, x) in r.iter().enumerate() {
        for (k, v) in x.iter().take(d).enumerate() {
            s += &format!("{a},{k},{v:e}\n");
        }
    }
    std::fs::write(path, s).unwrap();
}

fn nsgs(p: &Ccp) -> Vec<[f64; 3]> {
    let mut r = vec![[0.0; 3]; p.len()];
    let info = Nsgs::new(NsgsSettings {
        tol: 1e-13,
        max_iter: 200_000,
        ..NsgsSettings::default()
    })
    .solve(p, &mut r)
    .unwrap();
    assert_eq!(info.status, Status::Converged);
    r
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs())
}

#[test]
fn siconos_error_and_solution_match_on_kneader_written_files() {
    if !siconos_available() {
        return;
    }
    let dir = scratch("siconos-ref");
    let cases = [
        (
            "fc2d-mixed",
            random_problem(41, 10, 8, Mix::Planar, true),
            "F2D_NSGS",
            2,
            true,
        ),
        (
            "fc2d-nt",
            random_problem(42, 10, 9, Mix::AllNT, false),
            "F2D_NSGS",
            2,
            false,
        ),
        (
            "rfc2d-mixed",
            random_problem(43, 10, 8, Mix::Rolling, true),
            "RFC2D_NSGS",
            3,
            true,
        ),
        (
            "rfc2d-ntr",
            random_problem(44, 10, 7, Mix::AllNTR, false),
            "RFC2D_NSGS",
            3,
            false,
        ),
    ];
    let mut discriminating = [false; 2];
    for (name, p, solver, d, both_storages) in cases {
        let ours = nsgs(&p);
        let storages: &[Storage] = if both_storages {
            &[Storage::Dense, Storage::SparseBlock]
        } else {
            &[Storage::SparseBlock]
        };
        for &storage in storages {
            let file = dir.join(format!("{name}-{storage:?}.dat"));
            assert_eq!(write_siconos_file(&file, &p, storage).unwrap(), d);
            let (imp, _) = read_siconos_file(&file).unwrap();
            let tag = format!("{name} {storage:?}");

            // 1. A rough iterate (5 sweeps): the error is far from round-off, so the formulas
            //    must agree to ~1e-10 relative.
            let rough = dir.join(format!("{name}-{storage:?}-rough.csv"));
            let sr = siconos_solve(&file, solver, 1e-14, 5, d, &rough);
            // 2. A tight solve.
            let tight = dir.join(format!("{name}-{storage:?}-tight.csv"));
            let st = siconos_solve(&file, solver, 1e-12, 100_000, d, &tight);
            assert_eq!(st.info, 0, "{tag}: Siconos did not converge");
            // 3. Our own solution and a perturbation of it, judged by Siconos.
            let ours_csv = dir.join(format!("{name}-{storage:?}-ours.csv"));
            let pert_csv = dir.join(format!("{name}-{storage:?}-pert.csv"));
            let pad = |r: &[[f64; 3]]| -> Vec<[f64; 3]> {
                r.iter()
                    .zip(&p.laws)
                    .map(|(x, l)| {
                        let m = l.rows.mask();
                        [x[0] * m[0], x[1] * m[1], x[2] * m[2]]
                    })
                    .collect()
            };
            let pert: Vec<[f64; 3]> = pad(&ours
                .iter()
                .map(|x| [3.0 * x[0] + 1e-3, 0.8 * x[1], 1.2 * x[2] - 1e-4])
                .collect::<Vec<_>>());
            write_csv(&ours_csv, &pad(&ours), d);
            write_csv(&pert_csv, &pert, d);
            let full = siconos_errors(&file, &[rough.clone(), tight.clone(), ours_csv, pert_csv]);

            for (what, r, e_sic) in [("rough", &sr.r, full[0]), ("perturbed", &pert, full[3])] {
                let e_imp = residuals(&imp, r).siconos;
                assert!(e_sic > 1e-6, "{tag} {what}: not a rough iterate ({e_sic})");
                assert!(
                    rel(e_imp, e_sic) < 1e-10,
                    "{tag} {what}: ours {e_imp:e} vs Siconos {e_sic:e}"
                );
                // The unpadded original judges the same impulses identically.
                let e_orig = residuals(&p, r).siconos;
                assert!(
                    rel(e_orig, e_sic) < 1e-10,
                    "{tag} {what}: original {e_orig:e} vs Siconos {e_sic:e}"
                );
                // Track whether the normalisations could be told apart (fc2d: max(‖r‖, ‖u‖, ‖q‖);
                // rolling: ‖q‖).
                let norm = |v: &[[f64; 3]]| v.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
                let (nr, nu, nq) = (norm(r), norm(&imp.velocities(r)), norm(&imp.q()));
                discriminating[d - 2] |= nr.max(nu) > 1.1 * nq;
            }
            // The printed error column (7 significant digits).
            let e_imp = residuals(&imp, &sr.r).siconos;
            assert!(
                rel(e_imp, sr.error) < 1e-6,
                "{tag}: column {} vs ours {e_imp:e}",
                sr.error
            );
            // Near the solution the errors are round-off sized: absolute agreement.
            for (what, r, e_sic) in [
                ("siconos tight", &st.r, full[1]),
                ("nsgs tight", &pad(&ours), full[2]),
            ] {
                let e = residuals(&imp, r).siconos;
                assert!(
                    e_sic < 1e-11 && (e - e_sic).abs() < 1e-13,
                    "{tag} {what}: ours {e:e} vs Siconos {e_sic:e}"
                );
            }
            // Solutions agree; padding rows stay zero.
            let scale = ours.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            for a in 0..p.len() {
                for k in 0..d {
                    let want = if p.laws[a].rows.has(k) {
                        ours[a][k]
                    } else {
                        0.0
                    };
                    assert!(
                        (st.r[a][k] - want).abs() <= 1e-8 * scale,
                        "{tag} contact {a} row {k}: {} vs {want}",
                        st.r[a][k]
                    );
                }
            }
        }
    }
    assert_eq!(
        discriminating,
        [true, true],
        "some evaluation must have max(‖r‖, ‖u‖) > ‖q‖ in each class"
    );
}

#[test]
fn siconos_error_matches_on_the_shipped_stacks() {
    if !siconos_available() {
        return;
    }
    let dir = scratch("siconos-stacks");
    for (name, solver, d) in [
        ("stack10_sbm.dat", "F2D_NSGS", 2),
        ("rstack10_sbm.dat", "RFC2D_NSGS", 3),
    ] {
        let file = example(name);
        let (p, _) = read_siconos_file(&file).unwrap();
        let csv = dir.join(format!("{name}.csv"));
        let s = siconos_solve(&file, solver, 1e-4, 100_000, d, &csv);
        let e_sic = siconos_errors(&file, &[csv])[0];
        let e = residuals(&p, &s.r).siconos;
        assert!(
            e_sic > 1e-6 && rel(e, e_sic) < 1e-10,
            "{name}: ours {e:e} vs Siconos {e_sic:e}"
        );
        assert!(
            rel(e, s.error) < 1e-6,
            "{name}: column {} vs ours {e:e}",
            s.error
        );
    }
}
