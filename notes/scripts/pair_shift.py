#!/usr/bin/env python3
"""Paired per-period shifts of S = <(sigma_x + sigma_y)/2> and D = <sigma_x - sigma_y> (F_c/r)
between committed run records, run by run: for the pairs `kneader numerics` does not take
(a reference of 2 periods, or a base that kneads at another step than it compacts).

    python3 notes/scripts/pair_shift.py BASE_RUNS REF_RUNS [REF_RUNS ...]

Each argument is a folder of run records (`runs/` of an experiment, e.g. notes/paper-dt4e-4/runs);
a run id found in the base and in every reference is a pair. Prints a markdown table: per run
and period, S of the base and the relative change of S (and D, in units of S) in each
reference. Run from the repository root (notes/numerics.md, "At N = 1000").
"""
import csv
import gzip
import os
import statistics as st
import sys


def periods(run_dir):
    path = os.path.join(run_dir, "series.csv.gz")
    opener = gzip.open if os.path.exists(path) else open
    with opener(path if os.path.exists(path) else path[:-3], "rt") as f:
        rows = list(csv.DictReader(f))
    out = []
    p, full = 1, None
    while True:
        q = [r for r in rows if p - 1 < float(r["t_over_T"]) <= p]
        full = full or len(q)
        if not q or len(q) < full:  # a period counts when all its sample blocks are in
            return out
        sx = st.mean(float(r["sigma_x"]) for r in q)
        sy = st.mean(float(r["sigma_y"]) for r in q)
        out.append(((sx + sy) / 2, sx - sy))
        p += 1


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__.strip().split("\n\n")[1].strip())
    base, refs = argv[1], argv[2:]
    ids = sorted(set(os.listdir(base)).intersection(*(set(os.listdir(r)) for r in refs)))
    if not ids:
        sys.exit(f"pair_shift: no run id in {base} and in every reference")
    head = " | ".join(f"{r}: ΔS, ΔD / S" for r in refs)
    print(f"| run | period | base S | {head} |")
    print("|---|---|---|" + "---|" * len(refs))
    for i in ids:
        b = periods(os.path.join(base, i))
        rs = [periods(os.path.join(r, i)) for r in refs]
        for p in range(min(len(b), *(len(x) for x in rs))):
            s0, d0 = b[p]
            cells = [
                "%+.1f %%, %+.1f %%" % (100 * (x[p][0] - s0) / s0, 100 * (x[p][1] - d0) / s0)
                for x in rs
            ]
            print(f"| {i} | {p + 1} | {s0:.4f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv)
