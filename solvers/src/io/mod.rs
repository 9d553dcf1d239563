//! Problem files: the native `kneader-ccp` text format and Siconos's `.dat` text formats.
//!
//! - [`native`]: a versioned, line-oriented format that keeps everything a [`Ccp`] holds (laws
//!   with their row structure, the Jacobian form with masses, free velocities, Jacobian rows and
//!   gap terms, or the Delassus form with its blocks and `q`) plus step metadata ([`Meta`]).
//!   Numbers are written with Rust's shortest round-trip formatting, so
//!   `read_native(write_native(p)) == p` bit for bit.
//! - [`siconos`]: Siconos numerics 4.4 `FrictionContactProblem` (dimension 2) and
//!   `RollingFrictionContactProblem` (dimension 3), dense and sparse-block storage. Export pads
//!   contacts with fewer rows by decoupled rows of zero coefficient, which leaves the solution and
//!   every norm unchanged; import gives a Delassus-form problem in which every contact has all
//!   `d` rows.
//!
//! - [`warm`]: the warm-start sidecar `contact,r_n,r_t,r_r` written beside recorded steps.
//!
//! The formats are specified in `notes/problem-files.md`. Malformed files are refused with a
//! one-line [`IoError`] naming the problem (and the line where it is known), never a panic.

// Index loops mirror the matrix layout (row i, column j of a block).
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod native;
pub mod siconos;
pub mod warm;

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::Path;

pub use error::IoError;
pub use native::{MAGIC, VERSION, read_native, write_native};
pub use siconos::{SiconosHeader, Storage, read_siconos, siconos_dimension, write_siconos};
pub use warm::{format_warm, parse_warm, read_warm};

use crate::error::ProblemError;
use crate::problem::{Ccp, ContactLaw, DelassusOp};

/// Metadata of a recorded step problem (all optional; not part of the problem itself).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Meta {
    /// Time-step index.
    pub step: Option<u64>,
    /// Simulated time at the start of the step (time units of the scene).
    pub t: Option<f64>,
    /// Time-step length h.
    pub dt: Option<f64>,
    /// Where the problem comes from (scene file, Siconos file, ...). One line.
    pub source: Option<String>,
    /// Further `key value` pairs, in file order (keys without whitespace, values one line).
    pub extra: Vec<(String, String)>,
}

/// A problem file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// `kneader-ccp` native text format.
    Native,
    /// Siconos numerics `.dat` text format (dimension 2 or 3).
    Siconos,
}

impl Format {
    /// Guess the format from the start of a file: the native magic word, or a digit (Siconos
    /// files start with the dimension).
    pub fn detect(head: &str) -> Result<Format, IoError> {
        let first = head.split_whitespace().next().unwrap_or("");
        if first == MAGIC {
            Ok(Format::Native)
        } else if first.starts_with(|c: char| c.is_ascii_digit()) {
            Ok(Format::Siconos)
        } else if first.is_empty() {
            Err(IoError::UnknownFormat("the file is empty".into()))
        } else {
            let shown: String = first.chars().take(32).collect();
            Err(IoError::UnknownFormat(format!(
                "starts with '{shown}', neither '{MAGIC}' (native) nor a number (Siconos)"
            )))
        }
    }
}

/// Read a problem file of format `format` (guessed from the content when `None`).
/// Siconos files give a default [`Meta`] with `source` set to the path.
pub fn read_problem_file(
    path: impl AsRef<Path>,
    format: Option<Format>,
) -> Result<(Ccp, Meta, Format), IoError> {
    let path = path.as_ref();
    let inner = || -> Result<(Ccp, Meta, Format), IoError> {
        let mut text = String::new();
        File::open(path)?.read_to_string(&mut text)?;
        let format = match format {
            Some(f) => f,
            None => {
                // The first 256 bytes, cut at a character boundary (slicing inside a
                // multi-byte character would panic).
                let mut end = text.len().min(256);
                while !text.is_char_boundary(end) {
                    end -= 1;
                }
                Format::detect(&text[..end])?
            }
        };
        match format {
            Format::Native => {
                let (p, m) = read_native(text.as_bytes())?;
                Ok((p, m, format))
            }
            Format::Siconos => {
                let (p, _) = read_siconos(text.as_bytes())?;
                let meta = Meta {
                    source: Some(path.display().to_string()),
                    ..Meta::default()
                };
                Ok((p, meta, format))
            }
        }
    };
    inner().map_err(|e| e.in_file(path))
}

/// Read a native problem file.
pub fn read_native_file(path: impl AsRef<Path>) -> Result<(Ccp, Meta), IoError> {
    let path = path.as_ref();
    let f = File::open(path).map_err(|e| IoError::from(e).in_file(path))?;
    read_native(BufReader::new(f)).map_err(|e| e.in_file(path))
}

/// Write a native problem file.
pub fn write_native_file(path: impl AsRef<Path>, p: &Ccp, meta: &Meta) -> Result<(), IoError> {
    let path = path.as_ref();
    let inner = || -> Result<(), IoError> {
        let mut w = BufWriter::new(File::create(path)?);
        write_native(&mut w, p, meta)?;
        w.flush()?;
        Ok(())
    };
    inner().map_err(|e| e.in_file(path))
}

/// Read a Siconos problem file.
pub fn read_siconos_file(path: impl AsRef<Path>) -> Result<(Ccp, SiconosHeader), IoError> {
    let path = path.as_ref();
    let f = File::open(path).map_err(|e| IoError::from(e).in_file(path))?;
    read_siconos(BufReader::new(f)).map_err(|e| e.in_file(path))
}

/// Write a Siconos problem file; returns its dimension (2 or 3).
pub fn write_siconos_file(
    path: impl AsRef<Path>,
    p: &Ccp,
    storage: Storage,
) -> Result<usize, IoError> {
    let path = path.as_ref();
    let inner = || -> Result<usize, IoError> {
        let mut w = BufWriter::new(File::create(path)?);
        let d = write_siconos(&mut w, p, storage)?;
        w.flush()?;
        Ok(d)
    };
    inner().map_err(|e| e.in_file(path))
}

/// Relative tolerance of the symmetry check of `W` (round-off of `H M⁻¹ Hᵀ` is ~1e-16).
pub const SYMMETRY_TOL: f64 = 1e-9;

/// Check that a Delassus operator is symmetric on the rows the contacts carry:
/// `|W_ab[i][j] − W_ba[j][i]| ≤ SYMMETRY_TOL · s` with the local scale
/// `s = max(√|W_aa[i][i] W_bb[j][j]|, |W_ab[i][j]|, |W_ba[j][i]|)` (a missing block counts as
/// zero). For a positive semi-definite `W`, `|W_ij| ≤ √(W_ii W_jj)`, and the round-off of
/// `H M⁻¹ Hᵀ` is a few ulps of that bound. The scale is local, not the largest entry of `W`:
/// with a global scale one huge entry (1e308) would let every other pair be anything.
pub fn check_symmetric(laws: &[ContactLaw], d: &DelassusOp) -> Result<(), ProblemError> {
    let nc = laws.len();
    let find = |a: usize, b: usize| -> Option<usize> {
        let (lo, hi) = (d.row_ptr[a], d.row_ptr[a + 1]);
        d.cols[lo..hi]
            .binary_search(&(b as u32))
            .ok()
            .map(|i| lo + i)
    };
    let diag: Vec<[f64; 3]> = (0..nc)
        .map(|a| {
            let m = laws[a].rows.mask();
            find(a, a).map_or([0.0; 3], |k| {
                [0, 1, 2].map(|i| (d.blocks[k][i][i] * m[i]).abs())
            })
        })
        .collect();
    for a in 0..nc {
        let ma = laws[a].rows.mask();
        for k in d.row_ptr[a]..d.row_ptr[a + 1] {
            let b = d.cols[k] as usize;
            if b < a && find(b, a).is_some() {
                continue; // the pair was checked from row b
            }
            let mb = laws[b].rows.mask();
            let t = find(b, a).map(|kt| d.blocks[kt]);
            for i in 0..3 {
                for j in 0..3 {
                    let w = d.blocks[k][i][j] * ma[i] * mb[j];
                    let wt = t.map_or(0.0, |t| t[j][i]) * ma[i] * mb[j];
                    let diff = (w - wt).abs();
                    let scale = (diag[a][i] * diag[b][j]).sqrt().max(w.abs()).max(wt.abs());
                    if diff > SYMMETRY_TOL * scale {
                        return Err(ProblemError::NotSymmetric { a, b, diff });
                    }
                }
            }
        }
    }
    Ok(())
}

/// Format `x` so that parsing gives back the same bits (Rust's shortest round-trip form).
pub(crate) fn fmt_f64(x: f64) -> String {
    format!("{x:e}")
}

/// Parse a finite f64; `what` names the quantity in the error.
pub(crate) fn parse_f64(
    tok: &str,
    line: usize,
    what: &dyn std::fmt::Display,
) -> Result<f64, IoError> {
    match tok.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(IoError::syntax(
            line,
            format!("{what} is '{tok}', not a finite number"),
        )),
        Err(_) => Err(IoError::syntax(
            line,
            format!("expected a number for {what}, found '{tok}'"),
        )),
    }
}

/// Parse a non-negative integer; `what` names the quantity in the error.
pub(crate) fn parse_usize(
    tok: &str,
    line: usize,
    what: &dyn std::fmt::Display,
) -> Result<usize, IoError> {
    tok.parse::<usize>().map_err(|_| {
        IoError::syntax(
            line,
            format!("expected a non-negative integer for {what}, found '{tok}'"),
        )
    })
}
