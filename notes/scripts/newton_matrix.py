#!/usr/bin/env python3
"""Issue 13's matrix of recorded kneading steps: one row per cell (preparation, N, nu).

Usage: python3 notes/scripts/newton_matrix.py CMP_DIR...

Each CMP_DIR is the output of `kneader compare --problems REC --solvers newton,nsgs-f3
--variants none --tols 1e-10,1e-4` (its results.csv). Prints a Markdown row per directory:
Newton at 1e-10 converged / problems, its largest residual_exact, its factorisations (min-max),
its time per problem (median), nsgs-f3 at 1e-4 (median), and the median over problems of the
per-problem ratio of the two times.
"""
import csv
import os
import statistics as st
import sys

print("| cell | contacts | newton 1e-10 converged | max residual | factorisations | newton 1e-10 median s | nsgs-f3 1e-4 median s | median ratio |")
print("|---|---|---|---|---|---|---|---|")
for d in sys.argv[1:]:
    rows = list(csv.DictReader(open(os.path.join(d, "results.csv"))))
    nw = {r["problem"]: r for r in rows if r["solver"] == "newton" and float(r["tol"]) == 1e-10}
    ns = {r["problem"]: r for r in rows if r["solver"] == "nsgs-f3" and float(r["tol"]) == 1e-4}
    conv = sum(r["status"] == "converged" for r in nw.values())
    fac = [int(r["inner_iterations"]) for r in nw.values()]
    ratio = [float(nw[p]["time_s"]) / float(ns[p]["time_s"]) for p in nw if p in ns]
    cont = [int(r["contacts"]) for r in nw.values()]
    name = os.path.basename(os.path.normpath(d)).removeprefix("cmp_")
    print(
        f"| {name} | {min(cont)}–{max(cont)} | {conv}/{len(nw)} | "
        f"{max(float(r['residual_exact']) for r in nw.values()):.1e} | {min(fac)}–{max(fac)} | "
        f"{st.median(float(r['time_s']) for r in nw.values()):.3f} | "
        f"{st.median(float(r['time_s']) for r in ns.values()):.4f} | {st.median(ratio):.0f}× |"
    )
