"""Checks of the installed `kneader` package against the CLI, run by the root crate's
tests/python_package.rs (which installs the package into a fresh venv, runs `kneader solve`
on the same problems and writes the cases file).

usage: python check_package.py CASES.tsv

CASES.tsv, tab-separated, one case a line:
  solve   PROBLEM  SOLVER  TOL  CLI_CSV_LINE  SOLUTION_CSV   (kneader solve's output and --solution)
  file    PATH     EXCEPTION  CLI_MESSAGE                    (kneader solve --problem PATH fails)
  solver  NAME     CLI_MESSAGE                               (--solver NAME is refused)
  tol     TOL      CLI_MESSAGE                               (--tol TOL is refused)

Prints one line per check, "ok ..." or "FAIL ...", then "checks: N ok, M failed"; exits 1 on
any failure. No pytest: plain asserts would stop at the first failure, this reports all.
"""

import os
import struct
import sys
import tempfile
import threading

import numpy as np

import kneader

HEADER = (
    "solver,tol,status,iterations,residual_exact,residual_relaxed,siconos_error,time_s,"
    "inner_iterations,contacts,rows,max_penetration_velocity,warm_start,detail"
).split(",")

passed, failed = 0, 0


def check(cond, what, detail=""):
    global passed, failed
    if cond:
        passed += 1
        print(f"ok {what}")
    else:
        failed += 1
        print(f"FAIL {what}: {detail}")


def bits(x):
    return struct.pack("<d", float(x))


def close(a, b):
    """Equal to round-off: the same function of bit-identical impulses, so within a few ulps."""
    return a == b or abs(a - b) <= 4 * np.finfo(float).eps * max(abs(a), abs(b))


def raises(f, exc, what, contains=None):
    try:
        f()
    except exc as e:
        msg = str(e)
        one_line = "\n" not in msg
        ok = one_line and (contains is None or contains in msg)
        check(ok, what, f"{type(e).__name__}: {msg!r}")
        return msg
    except Exception as e:  # noqa: BLE001  (the wrong exception type is the failure)
        check(False, what, f"raised {type(e).__name__} instead of {exc.__name__}: {e}")
        return None
    check(False, what, f"no {exc.__name__} raised")
    return None


def solve_case(problem, solver, tol, cli_line, solution):
    cli = dict(zip(HEADER, cli_line.split(",", len(HEADER) - 1)))
    tag = f"{os.path.basename(problem)} {solver} tol {tol}"
    p = kneader.Problem.read(problem)
    res = kneader.solve(p, solver, tol=float(tol))
    check(res.status == cli["status"], f"{tag}: status {res.status}", f"CLI {cli['status']}")
    check(res.solver == cli["solver"], f"{tag}: label {res.solver}", f"CLI {cli['solver']}")
    check(
        res.iterations == int(cli["iterations"]) and res.inner_iterations == int(cli["inner_iterations"]),
        f"{tag}: iterations {res.iterations}/{res.inner_iterations}",
        f"CLI {cli['iterations']}/{cli['inner_iterations']}",
    )
    for key, col in [
        ("exact", "residual_exact"),
        ("relaxed", "residual_relaxed"),
        ("siconos", "siconos_error"),
        ("max_penetration_velocity", "max_penetration_velocity"),
    ]:
        a, b = res.residuals[key], float(cli[col])
        check(close(a, b), f"{tag}: residual {key} {a:.17g}", f"CLI {b:.17g}")
    # Impulses and velocities, bit for bit, on every row the CLI wrote.
    r, u = np.asarray(res.r), np.asarray(res.u)
    lines = open(solution).read().split("\n")[1:]
    rows = [ln.split(",") for ln in lines if ln]
    same_r = all(bits(r[int(a), int(k)]) == bits(float(x)) for a, k, x, _ in rows)
    same_u = all(bits(u[int(a), int(k)]) == bits(float(y)) for a, k, _, y in rows)
    check(len(rows) == p.row_count, f"{tag}: {len(rows)} solution rows", f"problem has {p.row_count}")
    check(same_r, f"{tag}: impulses bit-identical to the CLI's", "some impulse differs")
    check(same_u, f"{tag}: velocities bit-identical to the CLI's", "some velocity differs")
    absent = np.asarray(p.row_mask) == 0
    check(not np.any(r[absent]), f"{tag}: absent rows zero", "non-zero absent row")
    # The residual function on its own gives the result's residuals.
    check(kneader.residuals(p, r) == res.residuals, f"{tag}: residuals(p, r) == result's", "")
    return p, res


def file_case(path, exc, cli_message):
    e = {"ValueError": ValueError, "OSError": OSError}[exc]
    msg = raises(lambda: kneader.Problem.read(path), e, f"Problem.read({os.path.basename(path)}) raises {exc}")
    check(msg is not None and msg in cli_message, f"  ... with the CLI's message: {msg}", f"CLI: {cli_message}")


def solver_case(name, cli_message):
    msg = raises(lambda: kneader.Solver(name), ValueError, f"Solver({name!r}) raises ValueError")
    check(msg is not None and msg in cli_message, f"  ... with the CLI's message: {msg}", f"CLI: {cli_message}")


def tol_case(tol, cli_message):
    msg = raises(lambda: kneader.Solver("nsgs", tol=float(tol)), ValueError, f"Solver(tol={tol}) raises ValueError")
    check(msg is not None and msg in cli_message, f"  ... with the CLI's message: {msg}", f"CLI: {cli_message}")


def python_only(step):
    """Checks without a CLI counterpart: bad arrays and settings, numpy/scipy round trips,
    warm starts, the GIL, files written from Python."""
    p, warm = kneader.read_step(step)
    n = p.contacts
    check(warm is not None and warm.shape == (n, 3), f"read_step: warm start {None if warm is None else warm.shape}")
    raises(lambda: kneader.solve(p, "nsgs", r0=np.zeros((n - 1, 3))), ValueError, "r0 of the wrong shape", "r: expected shape")
    bad = warm.copy()
    bad[3, 0] = np.nan
    raises(lambda: kneader.solve(p, "nsgs", r0=bad), ValueError, "NaN warm start", "warm-start impulse")
    raises(lambda: kneader.residuals(p, bad), ValueError, "NaN impulses in residuals", "not finite")
    raises(lambda: kneader.Solver("nsgs", form="dual"), ValueError, "foreign setting (form for nsgs)", "'form'")
    raises(lambda: kneader.Solver("clarabel", sweeps=3), ValueError, "unknown setting", "'sweeps'")
    raises(lambda: kneader.Solver("nsgs", relaxation=2.5), ValueError, "relaxation out of range", "relaxation")
    raises(lambda: kneader.Solver("nsgs", max_iter="many"), ValueError, "setting of the wrong type", "max_iter")
    raises(lambda: kneader.Solver("clarabel", form="diagonal"), ValueError, "unknown Clarabel form", "form")
    # Arrays in: the Delassus and Jacobian forms from scipy.sparse, with bad variants.
    W, q = p.delassus()
    mu, mur, c = p.mu, p.mu_r, p.cohesion
    raises(lambda: kneader.Problem.from_delassus(W[:-3, :-3], q, mu, mur, c), ValueError, "W of the wrong shape", "W")
    neg = mu.copy()
    neg[5] = -0.3
    raises(lambda: kneader.Problem.from_delassus(W, q, neg, mur, c), ValueError, "negative mu", "contact 5: mu = -0.3 is negative")
    qn = np.array(q)
    qn[7, 1] = np.nan
    raises(lambda: kneader.Problem.from_delassus(W, qn, mu, mur, c), ValueError, "NaN in q", "contact 7")
    raises(lambda: kneader.Problem.from_delassus(W, q, mu[:-1], mur, c), ValueError, "mu of the wrong length", "mu")
    raises(lambda: kneader.Problem.from_delassus(np.eye(4), np.ones((2, 2)), 0.3, 0.1, 0.0), ValueError,
           "rolling coefficient on a 2-row W", "rolling row")
    j = p.jacobian()
    pj = kneader.Problem.from_jacobian(j["H"], None, j["v_free"], j["b"], mu, mur, c, inv_mass=j["inv_mass"])
    check(np.array_equal(pj.q, p.q), "from_jacobian(p.jacobian()) has the same q")
    s = kneader.Solver("nsgs", tol=1e-6, max_iter=200)
    a, b = s.solve(p), s.solve(pj)
    check(bits(a.residuals["exact"]) == bits(b.residuals["exact"]) and np.array_equal(a.r, b.r),
          "from_jacobian(p.jacobian()) solves to the same bits")
    jbad = dict(j)
    raises(lambda: kneader.Problem.from_jacobian(jbad["H"], None, j["v_free"][:-1], j["b"], mu, mur, c, inv_mass=j["inv_mass"]),
           ValueError, "v_free of the wrong length", "v_free")
    masses = np.where(j["inv_mass"] > 0, 1.0 / np.where(j["inv_mass"] > 0, j["inv_mass"], 1.0), np.inf)
    pm = kneader.Problem.from_jacobian(j["H"], masses, j["v_free"], j["b"], mu, mur, c)
    check(np.allclose(pm.q, p.q, rtol=0, atol=1e-12 * np.abs(p.q).max()), "from_jacobian with masses M")
    pd = kneader.Problem.from_delassus(W, q, mu, mur, c)
    Wd, _ = pd.delassus()
    check((abs(Wd - W)).max() == 0, "from_delassus(p.delassus()) has the same W")
    # Warm start: the solution as start converges at once (at 1e-4, the tolerance the step was
    # recorded at: NSGS stalls near 1e-5 on it).
    res = kneader.solve(p, "nsgs", tol=1e-4, r0=warm)
    again = kneader.solve(p, "nsgs", tol=1e-4, r0=res.r)
    check(res.converged and again.converged and again.iterations <= 1,
          f"warm start from the solution: {again.iterations} sweep(s)", f"{res.status} {again.status} {again.iterations}")
    cold = kneader.solve(p, "nsgs-cold", tol=1e-4, r0=res.r)
    check(cold.iterations > again.iterations, f"nsgs-cold ignores r0 ({cold.iterations} sweeps)")
    # Files written from Python read back to the same problem.
    with tempfile.TemporaryDirectory() as d:
        pd.write_native(os.path.join(d, "p.ccp"))
        back = kneader.Problem.read(os.path.join(d, "p.ccp"))
        Wb, qb = back.delassus()
        check((abs(Wb - W)).max() == 0 and np.array_equal(qb, q), "write_native / read round trip")
        t, _, _ = kneader.torture("rolling", 5)
        dim = t.write_siconos(os.path.join(d, "t.dat"))
        ts = kneader.Problem.read(os.path.join(d, "t.dat"))
        check(dim == 3 and ts.form == "delassus" and ts.contacts == t.contacts, "write_siconos / read")
    # Torture problems: the planted solution's residual is the reported planted level.
    for cls in kneader.torture_classes():
        t, r, level = kneader.torture(cls, 11)
        check(kneader.residuals(t, r)["exact"] == level, f"torture {cls}: planted residual {level:.2e}")
    raises(lambda: kneader.torture("spaghetti", 1), ValueError, "unknown torture class", "spaghetti")
    # The GIL is released during a solve: this thread keeps counting while another solves.
    count, done = 0, threading.Event()
    solver = kneader.Solver("nsgs", tol=1e-14, max_iter=3000)
    th = threading.Thread(target=lambda: (solver.solve(p), done.set()))
    th.start()
    while not done.is_set():
        count += 1
    th.join()
    check(count > 10000, f"GIL released during a solve ({count} loop turns meanwhile)", f"only {count}")
    # Every registry name and variant builds and solves a small problem.
    t, _, _ = kneader.torture("mixed", 2)
    names = [v for _, _, vs in kneader.solvers() for v in vs] + [nm for nm, _, _ in kneader.solvers()]
    ok = all(kneader.solve(t, v, tol=1e-6).status in ("converged", "max_iter", "stalled", "numerical_failure", "infeasible") for v in names)
    check(ok, f"every registry name and variant solves ({len(names)})")


def main():
    cases = [ln.rstrip("\n").split("\t") for ln in open(sys.argv[1]) if ln.strip()]
    step = None
    for c in cases:
        if c[0] == "solve":
            solve_case(*c[1:])
            if c[1].endswith(".ccp"):
                step = c[1]
        elif c[0] == "file":
            file_case(*c[1:])
        elif c[0] == "solver":
            solver_case(*c[1:])
        elif c[0] == "tol":
            tol_case(*c[1:])
        else:
            check(False, f"case kind {c[0]}", "unknown")
    if step is not None:
        python_only(step)
    print(f"checks: {passed} ok, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
