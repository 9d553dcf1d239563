//! `kneader._native`: the PyO3 extension behind the Python package `kneader`
//! (`python/kneader/__init__.py` wraps it with the scipy conversions).
//!
//! Everything here is a thin layer over `ccp-solvers`: a [`problem::Problem`] holds one
//! [`ccp_solvers::Ccp`], a [`solve::Solver`] one registry solver, and the residuals are
//! [`ccp_solvers::residuals`], the same function `kneader solve` prints. Three rules hold for
//! every entry point:
//!
//! - errors are Python exceptions carrying the library's one-line message (the text `kneader
//!   solve` prints after `kneader: error:`): `ValueError` for bad data, settings and names,
//!   `OSError` for files that cannot be opened;
//! - no panic crosses into Python: every call into the library runs inside
//!   [`guard`] (`catch_unwind`), and a panic becomes a `RuntimeError` naming it;
//! - solves release the GIL (`Python::detach`), so Python threads can solve in parallel.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod arrays;
mod problem;
mod settings;
mod solve;

/// A `ValueError` with `msg`.
pub(crate) fn value_error(msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(msg.to_string())
}

/// The Python exception of a problem-file error: `OSError` when the file could not be read
/// or written, `ValueError` when its content is wrong. The message is the one the CLI prints.
pub(crate) fn io_error(e: ccp_solvers::io::IoError) -> PyErr {
    use ccp_solvers::io::IoError;
    let os = match &e {
        IoError::Os(_) => true,
        IoError::File { inner, .. } => matches!(**inner, IoError::Os(_)),
        _ => false,
    };
    if os {
        PyOSError::new_err(e.to_string())
    } else {
        value_error(e)
    }
}

/// Run `f`, turning a panic into a `RuntimeError` (the library's contract is that it does not
/// panic on any input; this is the second line of defence, so that Python never sees pyo3's
/// `PanicException`, which is not an `Exception`).
pub(crate) fn guard<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in {what} (a bug, please report): {msg}"
            )))
        }
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<problem::Problem>()?;
    m.add_class::<solve::Solver>()?;
    m.add_class::<solve::SolveResult>()?;
    m.add_function(wrap_pyfunction!(problem::residuals, m)?)?;
    m.add_function(wrap_pyfunction!(problem::read_warm, m)?)?;
    m.add_function(wrap_pyfunction!(problem::torture, m)?)?;
    m.add_function(wrap_pyfunction!(problem::torture_classes, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solvers, m)?)?;
    m.add_function(wrap_pyfunction!(settings::settings_of, m)?)?;
    Ok(())
}
