#!/usr/bin/env python3
"""Determinism across run lengths: a run of P periods and a run of the same configuration,
seed and index over fewer periods must write the same series rows, bit for bit, over the
shorter run's periods (the kneading protocol does not look ahead at the period count).

    python3 notes/scripts/same_prefix.py LONG_RUNS SHORT_RUNS

Each argument is a folder of run records (`runs/` of an experiment, e.g. notes/paper/runs and
notes/numerics/paper-dt/runs). For every run id in both it compares the compaction series and
the kneading series row by row as text (the CSV holds each float's shortest round-trip form, so
equal text is equal bits) over the shorter one's rows, and prints one line per run: identical,
or the first row and column that differ. Exit status 1 if any pair differs. Run from the
repository root (notes/paper-preset.md).
"""
import gzip
import os
import sys


def rows(run_dir, name):
    path = os.path.join(run_dir, name + ".gz")
    if os.path.exists(path):
        with gzip.open(path, "rt") as f:
            return f.read().splitlines()
    with open(os.path.join(run_dir, name)) as f:
        return f.read().splitlines()


def first_difference(a, b):
    """None when the shorter list is a prefix of the longer, else (row, column name)."""
    head = a[0].split(",")
    if a[0] != b[0]:
        return (0, "header")
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            for name, u, v in zip(head, x.split(","), y.split(",")):
                if u != v:
                    return (i, name)
            return (i, "length")
    return None


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__.strip().split("\n\n")[1].strip())
    long_dir, short_dir = argv[1], argv[2]
    ids = sorted(
        i
        for i in set(os.listdir(long_dir)) & set(os.listdir(short_dir))
        if os.path.isfile(os.path.join(long_dir, i, "run.toml"))
        and os.path.isfile(os.path.join(short_dir, i, "run.toml"))
    )
    if not ids:
        sys.exit(f"same_prefix: no finished run id in both {long_dir} and {short_dir}")
    bad = 0
    for i in ids:
        verdicts = []
        for name in ("compaction.csv", "series.csv"):
            a = rows(os.path.join(long_dir, i), name)
            b = rows(os.path.join(short_dir, i), name)
            n = min(len(a), len(b)) - 1
            d = first_difference(a, b)
            if d is None:
                verdicts.append(f"{name}: {n} rows identical")
            else:
                bad += 1
                verdicts.append(f"{name}: differs at row {d[0]} ({d[1]}) of {n}")
        print(f"{i}: " + "; ".join(verdicts))
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main(sys.argv)
