//! numpy arrays in and out: per-contact triples `[f64; 3]` as `(n, 3)` arrays, checked shapes
//! with one-line `ValueError`s naming the argument.

use numpy::ndarray::Array2;
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::value_error;

/// `(n, d)` or flat `(n·d,)` float array `x` as `n` triples (entries beyond `d` zero). The
/// values are taken as they are (finiteness is the problem validation's business, so that its
/// message names the contact).
pub fn triples(
    name: &str,
    x: &PyReadonlyArrayDyn<'_, f64>,
    n: usize,
    d: usize,
) -> PyResult<Vec<[f64; 3]>> {
    let a = x.as_array();
    let shape = a.shape().to_vec();
    let ok = match shape.as_slice() {
        [m, k] => *m == n && *k == d,
        [m] => *m == n * d,
        _ => false,
    };
    if !ok {
        return Err(value_error(format!(
            "{name}: expected shape ({n}, {d}) or ({},), found {shape:?}",
            n * d
        )));
    }
    let flat: Vec<f64> = a.iter().copied().collect();
    Ok(flat
        .chunks(d)
        .map(|c| {
            let mut t = [0.0; 3];
            t[..d].copy_from_slice(c);
            t
        })
        .collect())
}

/// A 1-D float array of length `n` (`None` for `n` unknown: any length).
pub fn vector(name: &str, x: &PyReadonlyArrayDyn<'_, f64>, n: Option<usize>) -> PyResult<Vec<f64>> {
    let a = x.as_array();
    if a.ndim() != 1 || n.is_some_and(|n| a.len() != n) {
        return Err(value_error(match n {
            Some(n) => format!("{name}: expected shape ({n},), found {:?}", a.shape()),
            None => format!("{name}: expected a 1-D array, found shape {:?}", a.shape()),
        }));
    }
    Ok(a.iter().copied().collect())
}

/// Triples as an `(n, 3)` array.
pub fn to_array<'py>(py: Python<'py>, x: &[[f64; 3]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = x.iter().flatten().copied().collect();
    Array2::from_shape_vec((x.len(), 3), flat)
        .expect("n triples are n x 3")
        .into_pyarray(py)
}

/// A vector as a 1-D array.
pub fn to_vector<'py, T: numpy::Element>(py: Python<'py>, x: Vec<T>) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_vec(py, x)
}
