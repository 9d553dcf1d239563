//! `Problem`: one [`Ccp`] (with the step metadata of its file), built from numpy arrays or
//! read from a native / Siconos file, and the free functions on problems (residuals, warm-start
//! sidecars, the torture generator).

use std::path::PathBuf;

use ccp_solvers::io::{self, Format, Meta, Storage};
use ccp_solvers::problem::{ContactLaw, DelassusOp, JacobianOp, Operator, Rows};
use ccp_solvers::torture::{Class, generate};
use ccp_solvers::{Ccp, residuals as shared_residuals};
use numpy::{PyArray1, PyArray2, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// A function of the package's Python half (`kneader/_convert.py`).
fn convert<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("kneader._convert")?.getattr(name)
}

use crate::arrays::{to_array, to_vector, triples, vector};
use crate::{guard, io_error, value_error};

/// One cone complementarity problem (immutable). Build it with `Problem.read`,
/// `kneader.Problem.from_jacobian` / `from_delassus` (numpy / scipy.sparse), or `torture`.
#[pyclass(module = "kneader._native", frozen)]
pub struct Problem {
    pub ccp: Ccp,
    pub meta: Meta,
}

fn rows_name(r: Rows) -> &'static str {
    match r {
        Rows::N => "n",
        Rows::NT => "nt",
        Rows::NR => "nr",
        Rows::NTR => "ntr",
    }
}

fn parse_rows(s: &str) -> PyResult<Rows> {
    match s.to_ascii_lowercase().as_str() {
        "n" => Ok(Rows::N),
        "nt" => Ok(Rows::NT),
        "nr" => Ok(Rows::NR),
        "ntr" => Ok(Rows::NTR),
        _ => Err(value_error(format!(
            "rows: unknown row set '{s}' (choose one of: n, nt, nr, ntr)"
        ))),
    }
}

/// The laws of `n` contacts from per-contact coefficient arrays; rows default to what the
/// coefficients need ([`Rows::for_law`]).
#[allow(clippy::too_many_arguments)]
fn laws(
    n: usize,
    mu: &PyReadonlyArrayDyn<'_, f64>,
    mu_r: &PyReadonlyArrayDyn<'_, f64>,
    cohesion: &PyReadonlyArrayDyn<'_, f64>,
    cap: Option<&PyReadonlyArrayDyn<'_, f64>>,
    rows: Option<Vec<String>>,
) -> PyResult<Vec<ContactLaw>> {
    let mu = vector("mu", mu, Some(n))?;
    let mu_r = vector("mu_r", mu_r, Some(n))?;
    let c = vector("cohesion", cohesion, Some(n))?;
    let cap = match cap {
        Some(x) => vector("cap", x, Some(n))?,
        None => vec![f64::INFINITY; n],
    };
    let rows = match rows {
        Some(r) if r.len() != n => {
            return Err(value_error(format!(
                "rows: expected {n} entries, found {}",
                r.len()
            )));
        }
        Some(r) => r
            .iter()
            .map(|s| parse_rows(s))
            .collect::<PyResult<Vec<_>>>()?,
        None => (0..n).map(|a| Rows::for_law(mu[a], mu_r[a])).collect(),
    };
    Ok((0..n)
        .map(|a| ContactLaw {
            rows: rows[a],
            mu: mu[a],
            mu_r: mu_r[a],
            cohesion: c[a],
            cap: cap[a],
        })
        .collect())
}

/// A validated problem, or the library's `invalid problem: ...` as a `ValueError`.
fn checked(ccp: Ccp, meta: Meta) -> PyResult<Problem> {
    ccp.validate()
        .map_err(|e| value_error(format!("invalid problem: {e}")))?;
    Ok(Problem { ccp, meta })
}

fn meta_dict<'py>(py: Python<'py>, m: &Meta) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    if let Some(s) = m.step {
        d.set_item("step", s)?;
    }
    if let Some(t) = m.t {
        d.set_item("t", t)?;
    }
    if let Some(dt) = m.dt {
        d.set_item("dt", dt)?;
    }
    if let Some(s) = &m.source {
        d.set_item("source", s)?;
    }
    for (k, v) in &m.extra {
        d.set_item(k, v)?;
    }
    Ok(d)
}

impl Problem {
    /// `r` checked against the problem: `(n, 3)` (or flat `3n`).
    pub fn impulses(&self, r: &PyReadonlyArrayDyn<'_, f64>) -> PyResult<Vec<[f64; 3]>> {
        triples("r", r, self.ccp.len(), 3)
    }
}

#[pymethods]
impl Problem {
    /// Read a problem file: `format` "native", "siconos" or None (guessed from the content).
    #[staticmethod]
    #[pyo3(signature = (path, format=None))]
    fn read(py: Python<'_>, path: PathBuf, format: Option<&str>) -> PyResult<Problem> {
        let format = match format {
            None => None,
            Some("native") => Some(Format::Native),
            Some("siconos") => Some(Format::Siconos),
            Some(f) => {
                return Err(value_error(format!(
                    "unknown problem file format '{f}' (choose one of: native, siconos)"
                )));
            }
        };
        py.detach(|| {
            guard("Problem.read", || {
                let (ccp, meta, _) = io::read_problem_file(&path, format).map_err(io_error)?;
                Ok(Problem { ccp, meta })
            })
        })
    }

    /// Jacobian form from arrays: `inv_mass`, `v_free` per dof (3 per body), `bodies` (n, 2)
    /// integer, `jac` (n, 3, 6), `b` (n, 3), per-contact `mu`, `mu_r`, `cohesion`, optional
    /// `cap` and `rows`. Use `kneader.Problem.from_jacobian` for the scipy.sparse form.
    #[staticmethod]
    #[pyo3(signature = (inv_mass, v_free, bodies, jac, b, mu, mu_r, cohesion, cap=None, rows=None))]
    #[allow(clippy::too_many_arguments)]
    fn _from_jacobian_blocks(
        inv_mass: PyReadonlyArrayDyn<'_, f64>,
        v_free: PyReadonlyArrayDyn<'_, f64>,
        bodies: PyReadonlyArrayDyn<'_, i64>,
        jac: PyReadonlyArrayDyn<'_, f64>,
        b: PyReadonlyArrayDyn<'_, f64>,
        mu: PyReadonlyArrayDyn<'_, f64>,
        mu_r: PyReadonlyArrayDyn<'_, f64>,
        cohesion: PyReadonlyArrayDyn<'_, f64>,
        cap: Option<PyReadonlyArrayDyn<'_, f64>>,
        rows: Option<Vec<String>>,
    ) -> PyResult<Problem> {
        let bo = bodies.as_array();
        if bo.ndim() != 2 || bo.shape()[1] != 2 {
            return Err(value_error(format!(
                "bodies: expected shape (n, 2), found {:?}",
                bo.shape()
            )));
        }
        let n = bo.shape()[0];
        let inv_mass = vector("inv_mass", &inv_mass, None)?;
        let v_free = vector("v_free", &v_free, Some(inv_mass.len()))?;
        let nb = inv_mass.len() / 3;
        if inv_mass.len() % 3 != 0 {
            return Err(value_error(format!(
                "inv_mass: length {} is not 3 per body",
                inv_mass.len()
            )));
        }
        let mut pairs = Vec::with_capacity(n);
        for a in 0..n {
            let (i, j) = (bo[[a, 0]], bo[[a, 1]]);
            if i < 0 || j < 0 || i as usize >= nb || j as usize >= nb {
                return Err(value_error(format!(
                    "invalid problem: contact {a}: body index out of range (problem has {nb} bodies)"
                )));
            }
            pairs.push([i as u32, j as u32]);
        }
        let ja = jac.as_array();
        if ja.shape() != [n, 3, 6] {
            return Err(value_error(format!(
                "jac: expected shape ({n}, 3, 6), found {:?}",
                ja.shape()
            )));
        }
        let mut rows_j = vec![[[0.0; 6]; 3]; n];
        for ((a, r, k), x) in ja.indexed_iter().map(|(ix, x)| ((ix[0], ix[1], ix[2]), x)) {
            rows_j[a][r][k] = *x;
        }
        let b = triples("b", &b, n, 3)?;
        let laws = laws(n, &mu, &mu_r, &cohesion, cap.as_ref(), rows)?;
        let ccp = Ccp {
            laws,
            op: Operator::Jacobian(JacobianOp {
                inv_mass,
                v_free,
                bodies: pairs,
                jac: rows_j,
                b,
            }),
        };
        checked(ccp, Meta::default())
    }

    /// Delassus form from a scalar CSR matrix of order `d·n` (`indptr`, `indices`, `data`,
    /// `d` = 2 or 3 rows per contact: n, t[, r]) and `q` (n, d). Use
    /// `kneader.Problem.from_delassus` for scipy.sparse / dense `W`.
    #[staticmethod]
    #[pyo3(signature = (indptr, indices, data, d, q, mu, mu_r, cohesion, cap=None, rows=None))]
    #[allow(clippy::too_many_arguments)]
    fn _from_delassus_csr(
        indptr: PyReadonlyArrayDyn<'_, i64>,
        indices: PyReadonlyArrayDyn<'_, i64>,
        data: PyReadonlyArrayDyn<'_, f64>,
        d: usize,
        q: PyReadonlyArrayDyn<'_, f64>,
        mu: PyReadonlyArrayDyn<'_, f64>,
        mu_r: PyReadonlyArrayDyn<'_, f64>,
        cohesion: PyReadonlyArrayDyn<'_, f64>,
        cap: Option<PyReadonlyArrayDyn<'_, f64>>,
        rows: Option<Vec<String>>,
    ) -> PyResult<Problem> {
        if !(d == 2 || d == 3) {
            return Err(value_error(format!(
                "W: {d} rows per contact (must be 2: n, t or 3: n, t, r)"
            )));
        }
        let ip = indptr.as_array();
        let ix = indices.as_array();
        let da = data.as_array();
        let order = ip.len().saturating_sub(1);
        if !order.is_multiple_of(d) {
            return Err(value_error(format!(
                "W: order {order} is not {d} rows per contact"
            )));
        }
        let n = order / d;
        if ix.len() != da.len() || ip.iter().any(|&p| p < 0 || p as usize > da.len()) {
            return Err(value_error("W: inconsistent CSR arrays"));
        }
        let q = triples("q", &q, n, d)?;
        let laws = laws(n, &mu, &mu_r, &cohesion, cap.as_ref(), rows)?;
        if d == 2
            && let Some(a) = laws.iter().position(|l| l.rows.has_r())
        {
            return Err(value_error(format!(
                "contact {a}: a rolling row (mu_r > 0 or rows with 'r'), but W has 2 rows (n, t) per contact"
            )));
        }
        // Blocks of each block row, by block column (BTreeMap: sorted, deterministic).
        let mut row_ptr = vec![0usize];
        let mut cols = Vec::new();
        let mut blocks: Vec<[[f64; 3]; 3]> = Vec::new();
        for a in 0..n {
            let mut row: std::collections::BTreeMap<u32, [[f64; 3]; 3]> = Default::default();
            row.insert(a as u32, [[0.0; 3]; 3]);
            for i in 0..d {
                let s = a * d + i;
                let (lo, hi) = (ip[s] as usize, ip[s + 1] as usize);
                if lo > hi {
                    return Err(value_error("W: CSR indptr decreases"));
                }
                for k in lo..hi {
                    let c = ix[k];
                    if c < 0 || c as usize >= order {
                        return Err(value_error(format!(
                            "W: column index {c} out of range (order {order})"
                        )));
                    }
                    let (beta, j) = (c as usize / d, c as usize % d);
                    row.entry(beta as u32).or_insert([[0.0; 3]; 3])[i][j] += da[k];
                }
            }
            for (c, blk) in row {
                cols.push(c);
                blocks.push(blk);
            }
            row_ptr.push(cols.len());
        }
        let ccp = Ccp {
            laws,
            op: Operator::Delassus(DelassusOp {
                row_ptr,
                cols,
                blocks,
                q,
            }),
        };
        checked(ccp, Meta::default())
    }

    /// Jacobian form `W = H M⁻¹ Hᵀ`, `q = H v_free + b` from numpy / scipy.sparse:
    /// `from_jacobian(H, M, v_free, b, mu, mu_r, cohesion, cap=None, rows=None, inv_mass=None)`
    /// (`kneader._convert.from_jacobian` documents the shapes).
    #[staticmethod]
    #[pyo3(signature = (*args, **kwargs))]
    fn from_jacobian(
        py: Python<'_>,
        args: &Bound<'_, PyTuple>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Py<Problem>> {
        Ok(convert(py, "from_jacobian")?
            .call(args, kwargs)?
            .extract()?)
    }

    /// Delassus form `u = W r + q` from numpy / scipy.sparse:
    /// `from_delassus(W, q, mu, mu_r, cohesion, cap=None, rows=None)` with 2 (n, t) or 3
    /// (n, t, r) rows per contact (`kneader._convert.from_delassus`).
    #[staticmethod]
    #[pyo3(signature = (*args, **kwargs))]
    fn from_delassus(
        py: Python<'_>,
        args: &Bound<'_, PyTuple>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Py<Problem>> {
        Ok(convert(py, "from_delassus")?
            .call(args, kwargs)?
            .extract()?)
    }

    /// `(W, q)`: W a (3n, 3n) `scipy.sparse.csr_matrix` (rows n, t, r per contact, absent rows
    /// and columns empty), q (n, 3).
    fn delassus<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        convert(slf.py(), "delassus")?.call1((slf,))
    }

    /// The Jacobian form as a dict (`H` a (3n, 3m) `scipy.sparse.csr_matrix`, `inv_mass`,
    /// `v_free`, `b`, `bodies`, `jac`), or None for a Delassus-form problem.
    fn jacobian<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        convert(slf.py(), "jacobian")?.call1((slf,))
    }

    /// Write the native `kneader-ccp` file (exact: reads back bit for bit).
    fn write_native(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| {
            guard("Problem.write_native", || {
                io::write_native_file(&path, &self.ccp, &self.meta).map_err(io_error)
            })
        })
    }

    /// Write a Siconos `.dat` file; `storage` "dense", "sparse" or None (dense up to 50
    /// contacts). Returns the dimension written (2, or 3 with rolling rows).
    #[pyo3(signature = (path, storage=None))]
    fn write_siconos(
        &self,
        py: Python<'_>,
        path: PathBuf,
        storage: Option<&str>,
    ) -> PyResult<usize> {
        let storage = match storage {
            None => Storage::for_contacts(self.ccp.len()),
            Some("dense") => Storage::Dense,
            Some("sparse") => Storage::SparseBlock,
            Some(s) => {
                return Err(value_error(format!(
                    "unknown Siconos storage '{s}' (choose one of: dense, sparse)"
                )));
            }
        };
        py.detach(|| {
            guard("Problem.write_siconos", || {
                io::write_siconos_file(&path, &self.ccp, storage).map_err(io_error)
            })
        })
    }

    /// Check the problem; raises `ValueError("invalid problem: ...")`.
    fn validate(&self) -> PyResult<()> {
        guard("Problem.validate", || {
            self.ccp
                .validate()
                .map_err(|e| value_error(format!("invalid problem: {e}")))
        })
    }

    /// Number of contacts.
    #[getter]
    fn contacts(&self) -> usize {
        self.ccp.len()
    }

    fn __len__(&self) -> usize {
        self.ccp.len()
    }

    /// Number of rows the contacts carry.
    #[getter]
    fn row_count(&self) -> usize {
        self.ccp.row_count()
    }

    /// "jacobian" or "delassus".
    #[getter]
    fn form(&self) -> &'static str {
        match self.ccp.op {
            Operator::Jacobian(_) => "jacobian",
            Operator::Delassus(_) => "delassus",
        }
    }

    /// Row set per contact ("n", "nt", "nr", "ntr").
    #[getter]
    fn rows(&self) -> Vec<&'static str> {
        self.ccp.laws.iter().map(|l| rows_name(l.rows)).collect()
    }

    /// (n, 3) boolean-valued mask of the rows present (1.0 / 0.0).
    #[getter]
    fn row_mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m: Vec<[f64; 3]> = self.ccp.laws.iter().map(|l| l.rows.mask()).collect();
        to_array(py, &m)
    }

    #[getter]
    fn mu<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, self.ccp.laws.iter().map(|l| l.mu).collect())
    }

    #[getter]
    fn mu_r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, self.ccp.laws.iter().map(|l| l.mu_r).collect())
    }

    #[getter]
    fn cohesion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, self.ccp.laws.iter().map(|l| l.cohesion).collect())
    }

    #[getter]
    fn cap<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, self.ccp.laws.iter().map(|l| l.cap).collect())
    }

    /// q = H v_free + b (Delassus form: q itself), (n, 3), absent rows zero.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = guard("Problem.q", || Ok(self.ccp.q()))?;
        Ok(to_array(py, &q))
    }

    /// The step metadata of a native file (step, t, dt, source, and `meta` extras such as
    /// `warm_start`), as a dict.
    #[getter]
    fn meta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        meta_dict(py, &self.meta)
    }

    /// u = W r + q for impulses r (n, 3).
    fn velocities<'py>(
        &self,
        py: Python<'py>,
        r: PyReadonlyArrayDyn<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let r = self.impulses(&r)?;
        let u = guard("Problem.velocities", || Ok(self.ccp.velocities(&r)))?;
        Ok(to_array(py, &u))
    }

    /// The same problem in Delassus form (W assembled from H, M).
    fn to_delassus(&self) -> PyResult<Problem> {
        guard("Problem.to_delassus", || {
            Ok(Problem {
                ccp: self.ccp.to_delassus(),
                meta: self.meta.clone(),
            })
        })
    }

    /// W as scalar CSR arrays of order 3n (`indptr`, `indices`, `data`; rows n, t, r of each
    /// contact; absent rows and columns left out) and q (n, 3).
    #[allow(clippy::type_complexity)]
    fn _delassus_csr<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyArray1<i64>>,
        Bound<'py, PyArray1<i64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        let (ip, ix, da, q) = guard("Problem.delassus", || {
            let p = self.ccp.to_delassus();
            let Operator::Delassus(d) = &p.op else {
                unreachable!("to_delassus gives the Delassus form")
            };
            let masks: Vec<[f64; 3]> = p.laws.iter().map(|l| l.rows.mask()).collect();
            let (mut ip, mut ix, mut da) = (vec![0i64], Vec::new(), Vec::new());
            for a in 0..p.len() {
                for i in 0..3 {
                    if masks[a][i] != 0.0 {
                        for k in d.row_ptr[a]..d.row_ptr[a + 1] {
                            let b = d.cols[k] as usize;
                            for j in 0..3 {
                                if masks[b][j] != 0.0 {
                                    ix.push((3 * b + j) as i64);
                                    da.push(d.blocks[k][i][j]);
                                }
                            }
                        }
                    }
                    ip.push(ix.len() as i64);
                }
            }
            Ok((ip, ix, da, p.q()))
        })?;
        Ok((
            to_vector(py, ip),
            to_vector(py, ix),
            to_vector(py, da),
            to_array(py, &q),
        ))
    }

    /// The Jacobian form's arrays (inv_mass, v_free, bodies, jac, b) as a dict, or None for a
    /// Delassus-form problem.
    fn _jacobian_arrays<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Operator::Jacobian(j) = &self.ccp.op else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("inv_mass", to_vector(py, j.inv_mass.clone()))?;
        d.set_item("v_free", to_vector(py, j.v_free.clone()))?;
        let bodies: Vec<i64> = j.bodies.iter().flatten().map(|&b| b as i64).collect();
        d.set_item(
            "bodies",
            to_vector(py, bodies).reshape([j.bodies.len(), 2])?,
        )?;
        let jac: Vec<f64> = j.jac.iter().flatten().flatten().copied().collect();
        d.set_item("jac", to_vector(py, jac).reshape([j.jac.len(), 3, 6])?)?;
        d.set_item("b", to_array(py, &j.b))?;
        Ok(Some(d))
    }

    fn __repr__(&self) -> String {
        format!(
            "Problem({} contacts, {} rows, {} form)",
            self.ccp.len(),
            self.ccp.row_count(),
            self.form()
        )
    }
}

use numpy::prelude::*;

/// The shared residuals of impulses `r` (n, 3) on `problem`, as a dict: `exact` (the measure
/// every solver is judged by), `relaxed`, `siconos`, `exact_max`, `max_penetration_velocity`,
/// `max_cone_violation` (`ccp_solvers::residuals`, the numbers `kneader solve` prints).
#[pyfunction]
pub fn residuals<'py>(
    py: Python<'py>,
    problem: &Problem,
    r: PyReadonlyArrayDyn<'_, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let r = problem.impulses(&r)?;
    if let Some(a) = r.iter().position(|x| !x.iter().all(|v| v.is_finite())) {
        return Err(value_error(format!(
            "r: contact {a}: impulse is not finite"
        )));
    }
    let res = guard("residuals", || Ok(shared_residuals(&problem.ccp, &r)))?;
    residual_dict(py, &res)
}

pub fn residual_dict<'py>(
    py: Python<'py>,
    res: &ccp_solvers::Residuals,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("exact", res.exact)?;
    d.set_item("relaxed", res.relaxed)?;
    d.set_item("siconos", res.siconos)?;
    d.set_item("exact_max", res.exact_max)?;
    d.set_item("max_penetration_velocity", res.max_penetration_velocity)?;
    d.set_item("max_cone_violation", res.max_cone_violation)?;
    Ok(d)
}

/// Read a warm-start sidecar (`contact,r_n,r_t,r_r`) for a problem of `n` contacts: (n, 3).
#[pyfunction]
pub fn read_warm<'py>(
    py: Python<'py>,
    path: PathBuf,
    n: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let r = py.detach(|| guard("read_warm", || io::read_warm(&path, n).map_err(io_error)))?;
    Ok(to_array(py, &r))
}

/// The torture classes' names (`torture(name, seed)`).
#[pyfunction]
pub fn torture_classes() -> Vec<&'static str> {
    Class::ALL.iter().map(|c| c.as_str()).collect()
}

/// A torture problem with a planted solution: `(problem, r_planted (n, 3), planted_residual)`,
/// deterministic in `seed` (`ccp_solvers::torture::generate`).
#[pyfunction]
pub fn torture<'py>(
    py: Python<'py>,
    class: &str,
    seed: u64,
) -> PyResult<(Problem, Bound<'py, PyArray2<f64>>, f64)> {
    let c = Class::ALL
        .iter()
        .copied()
        .find(|c| c.as_str() == class)
        .ok_or_else(|| {
            value_error(format!(
                "unknown torture class '{class}' (choose one of: {})",
                torture_classes().join(", ")
            ))
        })?;
    let planted = guard("torture", || Ok(generate(c, seed)))?;
    let meta = Meta {
        source: Some(format!("torture {} seed {seed}", c.as_str())),
        ..Meta::default()
    };
    Ok((
        Problem {
            ccp: planted.ccp,
            meta,
        },
        to_array(py, &planted.r),
        planted.residual,
    ))
}
