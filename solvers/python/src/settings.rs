//! Solver settings as Python keyword arguments.
//!
//! A solver is named as on the CLI (`nsgs`, `clarabel-relaxed-dual`, `newton-hybrid`: the
//! registry parses the name and its modifiers), then each keyword argument sets one field of
//! that solver's settings type, and the registry's `validate` checks the result. A keyword the
//! solver does not have (unknown, or another solver's) is a `ValueError` naming it and listing
//! the solver's settings; a value of the wrong type is a `ValueError` naming the setting; an
//! out-of-range value is the registry's own message (`solver setting tol = -1 is invalid:
//! must be finite and > 0`).
//!
//! The field tables below are the one place that lists the settings; `settings_of(name)`
//! returns them with their values, so a study can print what it ran.

use ccp_solvers::SolverSpec;
use ccp_solvers::admm::AdmmSettings;
use ccp_solvers::apgd::ApgdSettings;
use ccp_solvers::clarabel::{ClarabelSettings, Form, LinearSolver};
use ccp_solvers::newton::NewtonSettings;
use ccp_solvers::nsgs::{NsgsSettings, Order};
use ccp_solvers::registry::RANDOM_ORDER_SEED;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::value_error;

/// A settings field's type: read from a Python value, written into a dict.
trait Setting: Sized {
    /// What the value should have been (for the error message).
    const WANT: &'static str;
    fn take(v: &Bound<'_, PyAny>) -> Option<Self>;
    fn put(&self, d: &Bound<'_, PyDict>, key: &str) -> PyResult<()>;
}

impl Setting for f64 {
    const WANT: &'static str = "a number";
    fn take(v: &Bound<'_, PyAny>) -> Option<Self> {
        // Not bool (a Python bool is an int): `tol=True` is a mistake.
        if v.is_instance_of::<pyo3::types::PyBool>() {
            return None;
        }
        v.extract().ok()
    }
    fn put(&self, d: &Bound<'_, PyDict>, key: &str) -> PyResult<()> {
        d.set_item(key, *self)
    }
}

macro_rules! int_setting {
    ($t:ty) => {
        impl Setting for $t {
            const WANT: &'static str = "a non-negative integer";
            fn take(v: &Bound<'_, PyAny>) -> Option<Self> {
                if v.is_instance_of::<pyo3::types::PyBool>() {
                    return None;
                }
                v.extract().ok()
            }
            fn put(&self, d: &Bound<'_, PyDict>, key: &str) -> PyResult<()> {
                d.set_item(key, *self)
            }
        }
    };
}
int_setting!(usize);
int_setting!(u32);

impl Setting for bool {
    const WANT: &'static str = "True or False";
    fn take(v: &Bound<'_, PyAny>) -> Option<Self> {
        v.extract().ok()
    }
    fn put(&self, d: &Bound<'_, PyDict>, key: &str) -> PyResult<()> {
        d.set_item(key, *self)
    }
}

impl Setting for Option<f64> {
    const WANT: &'static str = "a number or None";
    fn take(v: &Bound<'_, PyAny>) -> Option<Self> {
        if v.is_none() {
            Some(None)
        } else {
            f64::take(v).map(Some)
        }
    }
    fn put(&self, d: &Bound<'_, PyDict>, key: &str) -> PyResult<()> {
        d.set_item(key, *self)
    }
}

impl Setting for Form {
    const WANT: &'static str = "one of 'auto', 'primal', 'dual'";
    fn take(v: &Bound<'_, PyAny>) -> Option<Self> {
        v.extract::<String>().ok()?.parse().ok()
    }
    fn put(&self, d: &Bound<'_, PyDict>, key: &str) -> PyResult<()> {
        d.set_item(key, self.as_str())
    }
}

impl Setting for LinearSolver {
    const WANT: &'static str = "one of 'qdldl', 'faer'";
    fn take(v: &Bound<'_, PyAny>) -> Option<Self> {
        v.extract::<String>().ok()?.parse().ok()
    }
    fn put(&self, d: &Bound<'_, PyDict>, key: &str) -> PyResult<()> {
        d.set_item(key, self.as_str())
    }
}

impl Setting for Order {
    const WANT: &'static str = "one of 'sequential', 'symmetric', 'random', 'random:SEED'";
    fn take(v: &Bound<'_, PyAny>) -> Option<Self> {
        let s: String = v.extract().ok()?;
        match s.as_str() {
            "sequential" => Some(Order::Sequential),
            "symmetric" => Some(Order::Symmetric),
            "random" => Some(Order::Random {
                seed: RANDOM_ORDER_SEED,
            }),
            _ => s
                .strip_prefix("random:")?
                .parse()
                .ok()
                .map(|seed| Order::Random { seed }),
        }
    }
    fn put(&self, d: &Bound<'_, PyDict>, key: &str) -> PyResult<()> {
        match self {
            Order::Sequential => d.set_item(key, "sequential"),
            Order::Symmetric => d.set_item(key, "symmetric"),
            Order::Random { seed } => d.set_item(key, format!("random:{seed}")),
        }
    }
}

/// Set `key` of `s` from `v` (`None`: the settings type has no such field); put all fields
/// into a dict; the field names. One table per settings type.
macro_rules! table {
    ($set:ident, $get:ident, $keys:ident, $t:ty { $($f:ident),* $(,)? }) => {
        const $keys: &[&str] = &[$(stringify!($f)),*];
        fn $set(s: &mut $t, key: &str, v: &Bound<'_, PyAny>) -> Option<PyResult<()>> {
            match key {
                $(stringify!($f) => Some(take(v, key).map(|x| s.$f = x)),)*
                _ => None,
            }
        }
        fn $get(s: &$t, d: &Bound<'_, PyDict>) -> PyResult<()> {
            $(s.$f.put(d, stringify!($f))?;)*
            Ok(())
        }
    };
}

fn take<T: Setting>(v: &Bound<'_, PyAny>, key: &str) -> PyResult<T> {
    T::take(v).ok_or_else(|| {
        let shown = v
            .repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "?".into());
        value_error(format!(
            "solver setting {key} = {shown} is invalid: must be {}",
            T::WANT
        ))
    })
}

table!(
    set_nsgs,
    get_nsgs,
    NSGS_KEYS,
    NsgsSettings {
        tol,
        max_iter,
        relaxation,
        order,
        warm_start,
        focus
    }
);
// `exact` is not a keyword: it is the difference between `clarabel` and `clarabel-relaxed`,
// chosen by the name.
table!(
    set_clarabel,
    get_clarabel,
    CLARABEL_KEYS,
    ClarabelSettings {
        tol,
        ipm_tol,
        max_iter,
        max_outer,
        warm_start,
        relaxation,
        form,
        linear_solver,
        verbose
    }
);
table!(
    set_newton,
    get_newton,
    NEWTON_KEYS,
    NewtonSettings {
        tol,
        max_iter,
        proximal,
        exact_from,
        slip_tol,
        gmres_iterations,
        warm_start,
        face_form,
        polish_after,
        polish_iterations,
        fallback,
        fallback_above,
        ac_weight,
        pivots,
        presolve_tol,
        presolve_sweeps,
        presolve_to_tol,
        start_polish,
        flat_window
    }
);

table!(
    set_apgd,
    get_apgd,
    APGD_KEYS,
    ApgdSettings {
        tol,
        max_iter,
        warm_start,
        restart,
        diagonal,
        rows,
        coarse,
        coarse_prox,
        coarse_restart
    }
);
table!(
    set_admm,
    get_admm,
    ADMM_KEYS,
    AdmmSettings {
        tol,
        max_iter,
        warm_start,
        rho,
        adaptive
    }
);

/// The spec of solver `name` (a registry name or variant) with the keyword `settings` applied
/// and validated.
pub fn spec_with(name: &str, settings: Option<&Bound<'_, PyDict>>) -> PyResult<SolverSpec> {
    let mut spec: SolverSpec = name.parse().map_err(value_error)?;
    if let Some(kw) = settings {
        for (k, v) in kw.iter() {
            let key: String = k.extract()?;
            let (done, keys) = match &mut spec {
                SolverSpec::Nsgs(s) => (set_nsgs(s, &key, &v), NSGS_KEYS),
                SolverSpec::Clarabel(s) => (set_clarabel(s, &key, &v), CLARABEL_KEYS),
                SolverSpec::Newton(s) => (set_newton(s, &key, &v), NEWTON_KEYS),
                SolverSpec::Apgd(s) => (set_apgd(s, &key, &v), APGD_KEYS),
                SolverSpec::Admm(s) => (set_admm(s, &key, &v), ADMM_KEYS),
            };
            match done {
                Some(r) => r?,
                None => {
                    return Err(value_error(format!(
                        "solver {}: unknown setting '{key}' (its settings: {})",
                        spec.name(),
                        keys.join(", ")
                    )));
                }
            }
        }
    }
    spec.validate().map_err(value_error)?;
    Ok(spec)
}

/// The settings of `spec` as a dict (field name: value).
pub fn settings_dict<'py>(py: Python<'py>, spec: &SolverSpec) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match spec {
        SolverSpec::Nsgs(s) => get_nsgs(s, &d)?,
        SolverSpec::Clarabel(s) => get_clarabel(s, &d)?,
        SolverSpec::Newton(s) => get_newton(s, &d)?,
        SolverSpec::Apgd(s) => get_apgd(s, &d)?,
        SolverSpec::Admm(s) => get_admm(s, &d)?,
    }
    Ok(d)
}

/// The settings solver `name` would run with, given the keyword `settings` (a dict).
#[pyfunction]
#[pyo3(signature = (name, **settings))]
pub fn settings_of<'py>(
    py: Python<'py>,
    name: &str,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec_with(name, settings)?;
    settings_dict(py, &spec)
}
