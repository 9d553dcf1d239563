"""The Siconos comparison of `kneader compare --siconos`, done from Python with
`siconos.numerics` beside `kneader`: each problem is written in Siconos's format by kneader
(p.write_siconos), read by Siconos, solved by Siconos's NSGS (F2D_NSGS, or RFC2D_NSGS with
rolling rows) from r = u = 0, and Siconos's impulses are judged by kneader.residuals on the
original problem (Siconos's error formula: residuals["siconos"]). kneader's cold NSGS (same
start, sequential order, w = 1) is then re-run at tolerances tol * 2^k, k = 6 ... -20, and the
loosest that reaches Siconos's error gives the time ratio. Times are medians of --repeat runs.

usage: /path/to/venv/bin/python siconos_compare.py [STEP.ccp | FOLDER ...] [--tol 1e-4]
           [--max-iter 10000] [--repeat 3]
The venv must see Debian's python3-siconos: make it with
  /usr/bin/python3 -m venv --system-site-packages VENV && VENV/bin/pip install solvers/python
"""

import argparse
import os
import statistics
import tempfile
import time

import numpy as np
import siconos.numerics as sn

import kneader

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "..", "tests", "data")


def siconos_solve(path, dim, tol, max_iter, repeat):
    """Siconos NSGS on the file: (impulses (n, 3), iterations, info, median time)."""
    if dim == 2:
        prob = sn.frictionContact_new_from_filename(path)
        sid, driver = sn.SICONOS_FRICTION_2D_NSGS, sn.fc2d_driver
    else:
        prob = sn.rollingFrictionContact_new_from_filename(path)
        sid, driver = sn.SICONOS_ROLLING_FRICTION_2D_NSGS, sn.rolling_fc2d_driver
    nc = prob.numberOfContacts
    times = []
    for _ in range(repeat):
        so = sn.SolverOptions(sid)
        so.dparam[sn.SICONOS_DPARAM_TOL] = tol
        so.iparam[sn.SICONOS_IPARAM_MAX_ITER] = max_iter
        r, u = np.zeros(dim * nc), np.zeros(dim * nc)
        t0 = time.perf_counter()
        info = driver(prob, r, u, so)
        times.append(time.perf_counter() - t0)
    r3 = np.zeros((nc, 3))
    r3[:, :dim] = r.reshape(nc, dim)  # padding rows are exactly zero (notes/problem-files.md)
    return r3, so.iparam[sn.SICONOS_IPARAM_ITER_DONE], info, statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("problems", nargs="*")
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--max-iter", type=int, default=10000)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    paths = a.problems or [os.path.join(DATA, d) for d in ("kneading", "kneading_dt4e-5")]
    files = []
    for x in paths:
        files += kneader.recorded_steps(x) if os.path.isdir(x) else [x]
    print("problem,contacts,dimension,tol,siconos_iterations,siconos_info,siconos_error,siconos_time_s,"
          "kneader_tol,kneader_iterations,kneader_siconos_error,kneader_time_s,speedup")
    with tempfile.TemporaryDirectory() as tmp:
        for path in files:
            p = kneader.Problem.read(path)
            dat = os.path.join(tmp, os.path.basename(path) + ".dat")
            dim = p.write_siconos(dat)
            r, it, info, t_s = siconos_solve(dat, dim, a.tol, a.max_iter, a.repeat)
            e_s = kneader.residuals(p, r)["siconos"]
            best = None
            for k in range(6, -21, -1):
                tol_k = a.tol * 2.0**k
                s = kneader.Solver("nsgs-cold", tol=tol_k, max_iter=a.max_iter)
                runs = [s.solve(p) for _ in range(a.repeat)]
                if runs[-1].residuals["siconos"] <= e_s:
                    best = (tol_k, runs[-1], statistics.median(x.time_s for x in runs))
                    break
            if best is None:
                print(f"{os.path.basename(path)},{p.contacts},{dim},{a.tol:g},{it},{info},{e_s:.3e},{t_s:.3e},,,,,")
                continue
            tol_k, res, t_k = best
            print(f"{os.path.basename(path)},{p.contacts},{dim},{a.tol:g},{it},{info},{e_s:.3e},{t_s:.3e},"
                  f"{tol_k:.3g},{res.iterations},{res.residuals['siconos']:.3e},{t_k:.3e},{t_s / t_k:.2f}")


if __name__ == "__main__":
    main()
