//! Side by side with Siconos (issue 6 item 4).
//!
//! Each recorded problem is exported in Siconos's format (`ccp_solvers::io::write_siconos`,
//! sparse-block storage beyond 50 contacts; dimension 2 = fc2d unless a contact has a rolling
//! row, then 3 = rolling fc2d) and solved by `siconos_solve.py` (Siconos numerics 4.4,
//! `F2D_NSGS` resp. `RFC2D_NSGS`, from r = u = 0, median time of `--repeat` driver calls, in a
//! subprocess on the same machine). Its solution (`--solution`, 17 significant digits) is read
//! back and judged by [`ccp_solvers::residuals`] on the *original* problem (Siconos's padding
//! rows are exactly 0, `notes/problem-files.md` §2), so its `siconos_error` column is computed
//! by the same code as kneader's; the script's own `error` (Siconos's `fc2d_compute_error`, 7
//! digits) goes to `detail`.
//!
//! **Same error, time ratio.** For a Siconos run that reached error `e_S` in time `t_S`,
//! kneader's cold NSGS (same start r = 0, sequential order, ω = 1, like Siconos's default) is
//! re-run with tolerances `tol·2^k` (k = 6, 5, …, −20) and the largest tolerance whose
//! `siconos_error ≤ e_S` is kept: its median time `t_K` gives the speed-up `t_S / t_K`.

use super::error::{CompareError, Result};
use super::record::Recorded;
use super::{Row, solve_one};
use ccp_solvers::io::{Storage, siconos_dimension, write_siconos_file};
use ccp_solvers::nsgs::{NsgsSettings, Order};
use ccp_solvers::{SolverSpec, residuals};
use serde::Deserialize;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Debian's interpreter, the one python3-siconos is built for.
pub const DEFAULT_PYTHON: &str = "/usr/bin/python3";

/// The repository's copy of `siconos_solve.py`.
pub fn default_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("solvers/tests/data/siconos/siconos_solve.py")
}

/// How to call Siconos.
#[derive(Clone, Debug)]
pub struct Siconos {
    /// Python interpreter.
    pub python: PathBuf,
    /// `siconos_solve.py`.
    pub script: PathBuf,
}

impl Siconos {
    /// `Err(why)` when the interpreter, the script or the `siconos.numerics` module is missing.
    pub fn check(&self) -> Result<(), Unavailable> {
        if !self.script.is_file() {
            return Err(Unavailable::NoScript(self.script.clone()));
        }
        match Command::new(&self.python)
            .args(["-c", "import siconos.numerics"])
            .output()
        {
            Err(error) => Err(Unavailable::Python {
                python: self.python.clone(),
                error,
            }),
            Ok(o) if !o.status.success() => Err(Unavailable::NoModule(self.python.clone())),
            Ok(_) => Ok(()),
        }
    }
}

/// Why Siconos cannot be called (`compare --siconos` then skips it, printing this line, so the
/// cause is part of the message).
#[derive(Debug, thiserror::Error)]
pub enum Unavailable {
    /// The script is not there.
    #[error("{} not found", .0.display())]
    NoScript(PathBuf),
    /// The interpreter cannot be started.
    #[error("cannot run {}: {error}", .python.display())]
    Python {
        /// The interpreter.
        python: PathBuf,
        /// Why (part of the message, so not a `source`).
        error: std::io::Error,
    },
    /// `import siconos.numerics` fails.
    #[error("{} cannot import siconos.numerics (install python3-siconos)", .0.display())]
    NoModule(PathBuf),
}

/// Result of one Siconos run.
#[derive(Clone, Debug, PartialEq)]
pub struct SiconosRun {
    /// `F2D_NSGS` or `RFC2D_NSGS`.
    pub solver: String,
    /// Iterations done.
    pub iterations: usize,
    /// Siconos's own error (7 digits).
    pub error: f64,
    /// Median driver time (s).
    pub time_s: f64,
    /// Driver return code (0 = converged by its own test).
    pub info: i64,
    /// Solution in kneader's layout (absent rows 0).
    pub r: Vec<[f64; 3]>,
}

/// Export `rec` to `dir/<name>.dat`; returns the path and the dimension.
pub fn export(rec: &Recorded, dir: &Path) -> Result<(PathBuf, usize)> {
    let path = dir.join(format!("{}.dat", rec.name));
    let d = write_siconos_file(&path, &rec.ccp, Storage::for_contacts(rec.ccp.len()))?;
    Ok((path, d))
}

/// Run Siconos's NSGS for dimension `d` on `file` to `tol`.
pub fn run(
    s: &Siconos,
    file: &Path,
    d: usize,
    nc: usize,
    tol: f64,
    max_iter: usize,
    repeats: usize,
) -> Result<SiconosRun> {
    let solver = if d == 3 { "RFC2D_NSGS" } else { "F2D_NSGS" };
    let sol = file.with_extension(format!("sol-{tol:e}.csv"));
    let out = Command::new(&s.python)
        .arg(&s.script)
        .arg(file)
        .arg(solver)
        .arg(format!("{tol:e}"))
        .args([
            "--max-iter",
            &max_iter.to_string(),
            "--repeat",
            &repeats.max(1).to_string(),
            "--header",
            "--solution",
        ])
        .arg(&sol)
        .output()
        .map_err(|source| CompareError::Run {
            program: s.python.clone(),
            source,
        })?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(CompareError::SiconosFailed {
            file: file.to_path_buf(),
            reason: err.lines().last().unwrap_or("").trim().to_string(),
        });
    }
    let text = String::from_utf8_lossy(&out.stdout);
    // Only the first data line counts, as the script prints one.
    let line: SolveLine = csv_rows(&text)
        .next()
        .ok_or_else(|| CompareError::SiconosNoData {
            file: file.to_path_buf(),
        })?
        .map_err(|BadLine { line, source }| CompareError::SiconosLine {
            file: file.to_path_buf(),
            line,
            source,
        })?;
    let r = read_solution(&sol, d, nc)?;
    std::fs::remove_file(&sol).ok();
    Ok(SiconosRun {
        solver: solver.into(),
        iterations: line.iterations,
        error: line.error,
        time_s: line.time_s,
        info: line.info,
        r,
    })
}

/// The data line `siconos_solve.py` prints under its `--header`
/// (`solver,tolerance,iterations,error,time_s,info,solver_residual,nc,storage`), by column
/// name; the columns not named here are not used.
#[derive(Deserialize)]
struct SolveLine {
    iterations: usize,
    error: f64,
    time_s: f64,
    info: i64,
}

/// A line of its `--solution` file, `contact,row,r,u` (`u` is not used).
#[derive(Deserialize)]
struct SolutionLine {
    contact: usize,
    row: usize,
    r: f64,
}

/// A line of the child's CSV that does not read: the line as printed, and why.
struct BadLine {
    line: String,
    source: csv::Error,
}

/// The data lines of CSV `text` (header first) as `T`, by column name. Flexible, so that a
/// short line reaches serde and is reported with its text rather than as a length mismatch.
fn csv_rows<T: DeserializeOwned>(text: &str) -> impl Iterator<Item = Result<T, BadLine>> + '_ {
    let mut rdr = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    // `text` is UTF-8 and the reader flexible: reading the header cannot fail, an empty
    // text has an empty one (and no rows).
    let headers = rdr.headers().cloned().unwrap_or_default();
    rdr.into_records().map(move |rec| {
        let rec = rec.map_err(|source| BadLine {
            line: String::new(),
            source,
        })?;
        rec.deserialize(Some(&headers)).map_err(|source| BadLine {
            line: rec.iter().collect::<Vec<_>>().join(","),
            source,
        })
    })
}

/// Read `contact,row,r,u` (d rows per contact) into kneader's `[r_n, r_t, r_r]` layout.
fn read_solution(path: &Path, d: usize, nc: usize) -> Result<Vec<[f64; 3]>> {
    let text = std::fs::read_to_string(path).map_err(|source| CompareError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let mut r = vec![[0.0; 3]; nc];
    let mut seen = 0;
    for line in csv_rows::<SolutionLine>(&text) {
        let l = line.map_err(|BadLine { line, source }| CompareError::SolutionLine {
            path: path.to_path_buf(),
            line,
            source,
        })?;
        if l.contact >= nc || l.row >= d {
            return Err(CompareError::SolutionRange {
                path: path.to_path_buf(),
                contact: l.contact,
                row: l.row,
            });
        }
        r[l.contact][l.row] = l.r;
        seen += 1;
    }
    if seen != d * nc {
        return Err(CompareError::SolutionRows {
            path: path.to_path_buf(),
            seen,
            expected: d * nc,
        });
    }
    Ok(r)
}

/// The Siconos run as a table row, judged by kneader's residuals on the original problem.
pub fn row_of(rec: &Recorded, tol: f64, run: &SiconosRun, repeats: usize) -> Row {
    let mut r = run.r.clone();
    for (x, law) in r.iter_mut().zip(&rec.ccp.laws) {
        for (k, v) in x.iter_mut().enumerate() {
            if !law.rows.has(k) {
                *v = 0.0;
            }
        }
    }
    let res = residuals(&rec.ccp, &r);
    Row {
        problem: rec.name.clone(),
        step: rec.meta.step,
        contacts: rec.ccp.len(),
        rows: rec.ccp.row_count(),
        solver: format!("siconos-{}", run.solver),
        tol,
        status: if run.info == 0 {
            "converged".into()
        } else {
            format!("not_converged(info={})", run.info)
        },
        iterations: run.iterations,
        inner_iterations: run.iterations,
        residual_exact: res.exact,
        residual_relaxed: res.relaxed,
        siconos_error: res.siconos,
        max_penetration_velocity: res.max_penetration_velocity,
        time_s: run.time_s,
        time_min_s: f64::NAN,
        repeats,
        warm_start: "zero",
        detail: format!("siconos own error {:e}", run.error),
    }
}

/// Kneader's cold sequential NSGS tuned to reach `siconos_error ≤ target` with the largest
/// tolerance `tol·2^k`, k = 6 … −20; `None` if none reaches it. The row carries `tol` (the
/// Siconos run's) and the tuned tolerance is returned beside it.
pub fn matched_nsgs(
    rec: &Recorded,
    tol: f64,
    target: f64,
    max_iter: usize,
    repeats: usize,
) -> Option<(Row, f64)> {
    let cold = Recorded {
        warm: None,
        ..rec.clone()
    };
    let mut best: Option<(Row, f64)> = None;
    for k in (-20..=6).rev() {
        let c = SolverSpec::Nsgs(NsgsSettings {
            tol: tol * 2f64.powi(k),
            warm_start: false,
            order: Order::Sequential,
            max_iter,
            ..NsgsSettings::default()
        });
        // One untimed probe first; time only the accepted tolerance.
        let probe = solve_one(&cold, &c, 1);
        if probe.siconos_error.is_finite() && probe.siconos_error <= target {
            let mut row = solve_one(&cold, &c, repeats);
            row.solver = "nsgs-cold@siconos-error".into();
            row.detail = format!(
                "kneader tol {:e} tuned to siconos_error <= {target:e}",
                c.tol()
            );
            row.tol = tol;
            best = Some((row, c.tol()));
            break;
        }
    }
    best
}

/// Dimension a problem is exported with.
pub fn dimension(rec: &Recorded) -> usize {
    siconos_dimension(&rec.ccp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_line_is_read_by_column_name() {
        let text = "solver,tolerance,iterations,error,time_s,info,solver_residual,nc,storage\n\
                    F2D_NSGS,1e-06,17,3.5e-07,1.25e-03,0,3.5e-07,4,dense\n";
        let l: SolveLine = csv_rows(text).next().unwrap().ok().unwrap();
        assert_eq!(
            (l.iterations, l.error, l.time_s, l.info),
            (17, 3.5e-7, 1.25e-3, 0)
        );
        // Another column order reads the same.
        let text = "info,time_s,error,iterations\n1,2.5,0.5,9\n";
        let l: SolveLine = csv_rows(text).next().unwrap().ok().unwrap();
        assert_eq!((l.iterations, l.error, l.time_s, l.info), (9, 0.5, 2.5, 1));
    }

    #[test]
    fn a_bad_line_is_reported_with_its_text() {
        let bad = |text: &str| match csv_rows::<SolutionLine>(text).nth(1).unwrap() {
            Ok(_) => panic!("{text:?} read"),
            Err(b) => b.line,
        };
        assert_eq!(bad("contact,row,r,u\n0,0,1.5,0\n0,1,x,0\n"), "0,1,x,0");
        assert_eq!(bad("contact,row,r,u\n0,0,1.5,0\n0,1\n"), "0,1");
        assert!(csv_rows::<SolveLine>("").next().is_none());
    }
}
