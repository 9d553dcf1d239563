"""Call overhead of the Python package: one problem solved N times from Python
(`Solver.solve`, a SolveResult with numpy arrays and residuals each time) against the same
N solves in one Rust loop inside the extension (`Solver._time_solves`: same compiled code,
same process) and, if given, against the standalone Rust example `call_overhead`. Rounds are
interleaved; medians are printed.

PROBLEM is a problem file or torture:CLASS:SEED (torture:mixed:25 has 10 contacts).

usage: python call_overhead.py PROBLEM [--solver nsgs] [--tol 1e-8] [-n 10000] [--rounds 5]
           [--rust target/release/examples/call_overhead]
"""

import argparse
import statistics
import subprocess
import time

import kneader


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("problem")
    ap.add_argument("--solver", default="nsgs")
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("-n", type=int, default=10000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--rust", help="the call_overhead example binary, run once per round")
    a = ap.parse_args()
    if a.problem.startswith("torture:"):
        _, cls, seed = a.problem.split(":")
        p = kneader.torture(cls, int(seed))[0]
    else:
        p = kneader.Problem.read(a.problem)
    s = kneader.Solver(a.solver, tol=a.tol)
    py, inner, rust, rust_full = [], [], [], []
    for _ in range(a.rounds):
        t = time.perf_counter()
        for _ in range(a.n):
            res = s.solve(p)
        py.append((time.perf_counter() - t) / a.n)
        inner.append(s._time_solves(p, a.n) / a.n)
        if a.rust:
            out = subprocess.run([a.rust, a.problem, a.solver, str(a.tol), str(a.n), "1"],
                                 check=True, capture_output=True, text=True).stdout
            f = out.strip().split("\n")[1].split(",")
            rust.append(float(f[6]))
            rust_full.append(float(f[7]))
    m = statistics.median
    print(f"problem {a.problem}: {p.contacts} contacts, {a.solver} tol {a.tol:g}, "
          f"{res.iterations} iterations, status {res.status}; {a.n} solves x {a.rounds} rounds")
    print(f"  Python Solver.solve           {m(py) * 1e6:9.2f} us per call")
    print(f"  Rust loop in the extension    {m(inner) * 1e6:9.2f} us per solve")
    if a.rust:
        print(f"  Rust example, solve only      {m(rust) * 1e6:9.2f} us per solve")
        print(f"  Rust example, + residuals, u  {m(rust_full) * 1e6:9.2f} us per solve")
    print(f"  overhead per call             {(m(py) - m(inner)) * 1e6:9.2f} us "
          f"({m(py) / m(inner):.2f}x the solve alone)")


if __name__ == "__main__":
    main()
