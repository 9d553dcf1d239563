#!/usr/bin/env python3
"""Per-period peak and mean of the ensemble-mean stresses of a kneading experiment.

Usage: python3 notes/scripts/period_peaks.py DIR    (DIR from `kneader experiment ... --out DIR`)

Reads DIR/curves/time_<prep>_nu<nu>.csv (ensemble means over runs, smoothed) and prints, for each
period p (t/T in [p, p+1)), the largest sigma_x and sigma_y and the mean sigma_x, in F_c/r.
Used for the drift numbers in notes/kneading.md.
"""
import csv
import glob
import os
import sys

for path in sorted(glob.glob(os.path.join(sys.argv[1], "curves", "time_*.csv"))):
    rows = list(csv.DictReader(open(path)))
    parts = []
    first = int(min(float(r["t_over_T"]) for r in rows) // 1)
    last = int(max(float(r["t_over_T"]) for r in rows) // 1)
    for p in range(first, last + 1):
        sel = [r for r in rows if p <= float(r["t_over_T"]) < p + 1]
        if not sel:
            continue
        sx = [float(r["sigma_x_mean"]) for r in sel]
        sy = [float(r["sigma_y_mean"]) for r in sel]
        parts.append(f"p{p}: max sx {max(sx):.3f} sy {max(sy):.3f} mean sx {sum(sx) / len(sx):.4f}")
    print(os.path.basename(path), " | ".join(parts))
