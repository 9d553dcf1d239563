#!/usr/bin/python3
"""Siconos's own error of given impulses, at full precision.

usage: /usr/bin/python3 siconos_error.py PROBLEM.dat R1.csv [R2.csv ...]

Each CSV has the header contact,row,r[,...] and one line per unknown (d*nc lines, as
siconos_solve.py --solution and `kneader solve --solution` on a Siconos file write them).
Prints one line per CSV: the value of the library's fc2d_compute_error (dimension 2) or
rolling_fc2d_compute_error (dimension 3) with norm = ||q||, called through ctypes exactly as
siconos_solve.py does (it recomputes u = W r + q itself), formatted %.17e.
Needs Debian's interpreter (/usr/bin/python3) with python3-siconos.
"""
import ctypes
import sys

import numpy as np
import siconos.numerics as sn


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    path = sys.argv[1]
    with open(path) as f:
        d = int(f.read(16).split()[0])
    lib = ctypes.CDLL("libsiconos_numerics.so.7")
    P, D = ctypes.c_void_p, ctypes.c_double
    if d == 2:
        prob = sn.frictionContact_new_from_filename(path)
        cerr = lib.fc2d_compute_error  # (problem, z, w, tol, norm, *error)
        cerr.argtypes = [P, P, P, D, D, ctypes.POINTER(D)]
        so = None
    elif d == 3:
        prob = sn.rollingFrictionContact_new_from_filename(path)
        cerr = lib.rolling_fc2d_compute_error  # (problem, r, u, tol, options, norm, *error)
        cerr.argtypes = [P, P, P, D, P, D, ctypes.POINTER(D)]
        so = sn.SolverOptions(sn.SICONOS_ROLLING_FRICTION_2D_NSGS)
    else:
        sys.exit("dimension %d not handled" % d)
    n = d * prob.numberOfContacts
    q = np.array(prob.q, dtype=float).ravel()[:n]
    normq = float(np.linalg.norm(q))
    for csv in sys.argv[2:]:
        r = np.zeros(n)
        seen = 0
        with open(csv) as f:
            next(f)
            for line in f:
                c, k, val = line.split(",")[:3]
                r[int(c) * d + int(k)] = float(val)
                seen += 1
        if seen != n:
            sys.exit("%s: %d unknowns, problem has %d" % (csv, seen, n))
        err, w = D(0.0), np.zeros(n)
        if d == 2:
            cerr(int(prob.this), r.ctypes.data, w.ctypes.data, 1e300, normq, ctypes.byref(err))
        else:
            cerr(int(prob.this), r.ctypes.data, w.ctypes.data, 1e300, int(so.this), normq, ctypes.byref(err))
        print("%.17e" % err.value)


if __name__ == "__main__":
    main()
