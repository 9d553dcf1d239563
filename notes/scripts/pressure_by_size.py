#!/usr/bin/env python3
"""Period-averaged pressure S = <(sigma_x + sigma_y)/2> (F_c/r) in periods 1-3 at nu = 0.63, by
box size and kneading step, from the committed run records (notes/numerics.md, "At N = 1000").

N = 1000 uses the runs that have a dt/4 reference (the pairs); N = 250 all runs of its study.
Prints a markdown table: mean over runs per period, and the range of the SE over the periods.
Run from the repository root: python3 notes/scripts/pressure_by_size.py
"""
import csv
import gzip
import os
import statistics as st

NU = "0.63"
SETS = [
    ("250, 4e-4", "notes/numerics/paper250-dt/base/runs"),
    ("250, 1e-4", "notes/numerics/paper250-dt/dt4/runs"),
    ("1000, 4e-4", "notes/paper-dt4e-4/runs"),
    ("1000, 1e-4", "notes/numerics/paper-dt/runs"),
]
PAIRED = set(os.listdir("notes/numerics/paper-dt/runs"))


def period_pressures(run_dir, periods=3):
    with gzip.open(os.path.join(run_dir, "series.csv.gz"), "rt") as f:
        rows = list(csv.DictReader(f))
    out = []
    for p in range(1, periods + 1):
        q = [r for r in rows if p - 1 < float(r["t_over_T"]) <= p]
        out.append(st.mean((float(r["sigma_x"]) + float(r["sigma_y"])) / 2 for r in q))
    return out


def cell(values):
    means = [st.mean(v[p] for v in values) for p in range(3)]
    ses = [st.stdev(v[p] for v in values) / len(values) ** 0.5 for p in range(3)]
    return "%s (± %.3f–%.3f)" % (", ".join("%.3f" % m for m in means), min(ses), max(ses))


print("| N, dt | ballistic | DLA |")
print("|---|---|---|")
for label, root in SETS:
    cells = []
    for prep in ("ballistic", "dla"):
        ids = sorted(
            r
            for r in os.listdir(root)
            if r.startswith(f"{prep}-nu{NU}-") and (label.startswith("250") or r in PAIRED)
        )
        cells.append(cell([period_pressures(os.path.join(root, r)) for r in ids]) + f", R = {len(ids)}")
    print(f"| {label} | {cells[0]} | {cells[1]} |")
