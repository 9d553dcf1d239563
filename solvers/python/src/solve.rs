//! `Solver`: one registry solver with its workspace (kept across solves, as in the engine),
//! and `SolveResult`: impulses, velocities, status and the shared residuals of one solve.

use std::sync::Mutex;

use ccp_solvers::{SOLVERS, SolverSpec, residuals};
use numpy::{PyArray2, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::to_array;
use crate::problem::{Problem, residual_dict};
use crate::settings::{settings_dict, spec_with};
use crate::{guard, value_error};

/// A solver: `Solver("nsgs", tol=1e-8, relaxation=1.3)`; a registry name or variant plus
/// settings as keywords (see `kneader.settings_of`). `tol=None` keeps the solver's default.
#[pyclass(module = "kneader._native", frozen)]
pub struct Solver {
    spec: SolverSpec,
    /// The solver with its workspace; the lock is held during a solve (with the GIL
    /// released), so one `Solver` shared by threads solves one problem at a time.
    inner: Mutex<Box<dyn ccp_solvers::Solver + Send>>,
}

/// The outcome of one solve. `r`, `u`: (n, 3) shifted impulses and velocities `u = W r + q`
/// (absent rows zero); `status` as `kneader solve` prints it (`converged`, `max_iter`,
/// `stalled`, `numerical_failure`, `infeasible`); `residuals` the shared measure of `r`
/// computed outside the solver.
#[pyclass(module = "kneader._native", frozen, get_all)]
pub struct SolveResult {
    pub r: Py<PyArray2<f64>>,
    pub u: Py<PyArray2<f64>>,
    pub status: &'static str,
    pub converged: bool,
    pub iterations: usize,
    pub inner_iterations: usize,
    pub time_s: f64,
    pub solver_residual: f64,
    pub detail: String,
    pub fallback: bool,
    pub failed_contact: Option<usize>,
    pub residuals: Py<PyDict>,
    pub solver: String,
    pub tol: f64,
}

#[pymethods]
impl SolveResult {
    fn __repr__(&self) -> String {
        format!(
            "SolveResult({} {}, {} iterations, {:.3e} s)",
            self.solver, self.status, self.iterations, self.time_s
        )
    }
}

#[pymethods]
impl Solver {
    #[new]
    #[pyo3(signature = (name="nsgs", tol=None, **settings))]
    fn new(name: &str, tol: Option<f64>, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut spec = spec_with(name, settings)?;
        if let Some(t) = tol {
            spec = spec.with_tol(t);
        }
        let solver = guard("Solver", || spec.build().map_err(value_error))?;
        Ok(Solver {
            spec,
            inner: Mutex::new(solver),
        })
    }

    /// The variant label (as in CSV files: `nsgs-w1.3`, `clarabel-dual`).
    #[getter]
    fn label(&self) -> String {
        self.spec.label()
    }

    /// The registry name (`nsgs`, `clarabel`, `clarabel-relaxed`, `newton`).
    #[getter]
    fn name(&self) -> &'static str {
        self.spec.name()
    }

    #[getter]
    fn tol(&self) -> f64 {
        self.spec.tol()
    }

    /// All settings with their values.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        settings_dict(py, &self.spec)
    }

    /// Solve `problem` from `r0` (n, 3) (used when the solver warm starts; None: zero, as
    /// `kneader solve`). The GIL is released during the solve.
    #[pyo3(signature = (problem, r0=None))]
    fn solve(
        &self,
        py: Python<'_>,
        problem: &Problem,
        r0: Option<PyReadonlyArrayDyn<'_, f64>>,
    ) -> PyResult<SolveResult> {
        let mut r = match r0 {
            Some(x) => problem.impulses(&x)?,
            None => vec![[0.0; 3]; problem.ccp.len()],
        };
        let label = self.spec.label();
        let (info, res, u, r) = py.detach(|| {
            guard(&format!("{label} solve"), || {
                let mut s = self.inner.lock().unwrap_or_else(|e| e.into_inner());
                let info = s
                    .solve(&problem.ccp, &mut r)
                    .map_err(|e| value_error(format!("{label} cannot solve this problem: {e}")))?;
                let res = residuals(&problem.ccp, &r);
                let u = problem.ccp.velocities(&r);
                Ok((info, res, u, r))
            })
        })?;
        Ok(SolveResult {
            r: to_array(py, &r).unbind(),
            u: to_array(py, &u).unbind(),
            status: info.status.as_str(),
            converged: info.status.is_converged(),
            iterations: info.iterations,
            inner_iterations: info.inner_iterations,
            time_s: info.time_s,
            solver_residual: info.solver_residual,
            detail: info.detail,
            fallback: info.fallback,
            failed_contact: info.failed_contact,
            residuals: residual_dict(py, &res)?.unbind(),
            solver: label,
            tol: self.spec.tol(),
        })
    }

    /// Solve `problem` `repeats` times from zero impulses without building results (the call
    /// overhead's baseline: one Python call, `repeats` solves in Rust); returns the seconds.
    fn _time_solves(&self, py: Python<'_>, problem: &Problem, repeats: usize) -> PyResult<f64> {
        py.detach(|| {
            guard("_time_solves", || {
                let mut s = self.inner.lock().unwrap_or_else(|e| e.into_inner());
                let mut r = vec![[0.0; 3]; problem.ccp.len()];
                let t0 = std::time::Instant::now();
                for _ in 0..repeats {
                    r.fill([0.0; 3]);
                    s.solve(&problem.ccp, &mut r)
                        .map_err(|e| value_error(format!("cannot solve this problem: {e}")))?;
                }
                Ok(t0.elapsed().as_secs_f64())
            })
        })
    }

    fn __repr__(&self) -> String {
        format!("Solver('{}', tol={:e})", self.spec.label(), self.spec.tol())
    }
}

/// The registry: a list of `(name, about, variants)`.
#[pyfunction]
pub fn solvers() -> Vec<(&'static str, &'static str, Vec<&'static str>)> {
    SOLVERS
        .iter()
        .map(|e| (e.name(), e.about, e.variants.to_vec()))
        .collect()
}
