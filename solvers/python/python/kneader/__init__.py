"""kneader: the cone complementarity problems (CCP) of 2D contact dynamics and their solvers,
from kneader's Rust solver crate ``ccp-solvers``.

One time step is the CCP ``u = W r + q``, ``K ∋ r ⊥ û ∈ K*`` per contact (normal, tangential,
rolling rows; Coulomb friction μ, rolling resistance μ_R, cohesion folded into q). Impulses and
velocities are ``(n, 3)`` float arrays, rows ``(n, t, r)``, absent rows zero.

    import kneader
    p = kneader.Problem.read("step_00000340.ccp")          # native or Siconos file
    res = kneader.solve(p, "nsgs", tol=1e-8, r0=kneader.warm_start(p, "step_00000340.ccp"))
    res.status, res.iterations, res.residuals["exact"], res.r

- ``Problem.read``, ``Problem.from_jacobian(H, M, v_free, b, mu, mu_r, cohesion)``,
  ``Problem.from_delassus(W, q, mu, mu_r, cohesion)`` (numpy / scipy.sparse), ``p.write_native``,
  ``p.write_siconos``, ``p.delassus()`` -> (W as scipy.sparse.csr_matrix, q), ``p.jacobian()``.
- ``Solver(name, tol=None, **settings)``: a registry solver (``solvers()`` lists names and
  variants; ``settings_of(name)`` its settings); ``Solver.solve(p, r0=None)`` -> ``SolveResult``.
- ``residuals(p, r)``: the shared error measure (what ``kneader solve`` prints), to judge any
  impulses, e.g. a solver written in Python.
- ``recorded_steps(folder)``, ``read_step(path)``, ``torture(class, seed)``: problem sets to loop
  over.

Errors raise ``ValueError`` (bad data, names, settings; the CLI's one-line messages) or
``OSError`` (files); the GIL is released during solves.
"""

import os as _os

import numpy as _np

from . import _native
from ._convert import _f64
from ._native import (  # noqa: F401  (re-exported)
    Problem,
    SolveResult,
    Solver,
    read_warm,
    residuals as _residuals,
    settings_of,
    solvers,
    torture_classes,
)

__all__ = [
    "Problem",
    "Solver",
    "SolveResult",
    "solve",
    "residuals",
    "solvers",
    "settings_of",
    "read_warm",
    "warm_start",
    "read_step",
    "recorded_steps",
    "torture",
    "torture_classes",
]


def residuals(problem, r):
    """The shared residuals of impulses r (n, 3) on problem (dict: exact, relaxed, siconos,
    exact_max, max_penetration_velocity, max_cone_violation)."""
    return _residuals(problem, _f64("r", r))


def solve(problem, solver="nsgs", tol=None, r0=None, **settings):
    """Solve problem with a registry solver (name or variant, settings as keywords) from r0
    (None: zero impulses, as ``kneader solve``). Returns a SolveResult."""
    s = solver if isinstance(solver, Solver) else Solver(solver, tol, **settings)
    return s.solve(problem, None if r0 is None else _f64("r0", r0))


def warm_start(problem, path):
    """The warm start recorded beside the native step file ``path`` (its ``meta warm_start``
    sidecar), or None when the file names none."""
    name = problem.meta.get("warm_start")
    if name is None:
        return None
    return read_warm(_os.path.join(_os.path.dirname(_os.fspath(path)), name), problem.contacts)


def read_step(path):
    """A recorded kneading step: ``(problem, warm_start or None)``."""
    p = Problem.read(_os.fspath(path))
    return p, warm_start(p, path)


def recorded_steps(folder):
    """The recorded steps of a folder (``kneader record`` output, ``*.ccp``), sorted by name,
    as a list of paths."""
    folder = _os.fspath(folder)
    names = sorted(f for f in _os.listdir(folder) if f.endswith(".ccp"))
    return [_os.path.join(folder, f) for f in names]


def torture(cls, seed):
    """A torture problem with a planted solution: ``(problem, r_planted, planted_residual)``.
    Classes: ``torture_classes()``."""
    return _native.torture(cls, int(seed))
