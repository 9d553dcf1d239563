#!/usr/bin/env python3
"""Per run of an experiment: the largest disc-disc overlap (units of r), the largest wall force
(units of F_c), the strut steps and the non-converged steps, from DIR/runs/*/series.csv, and the
run's guard-fallback steps from run.toml; the largest wall dent (units of r, yielding walls,
notes/decisions/0004-yielding-walls.md) where series.csv has the column. The table of notes/kneading.md §3 (monodisperse discs).

Usage: python3 notes/scripts/run_extremes.py DIR
"""
import csv
import glob
import os
import sys

print("| run | max disc-disc overlap / r | max wall force / F_c | strut steps | non-converged steps | fallback steps | max wall dent / r |")
print("|---|---|---|---|---|---|---|")
worst = 0.0
for f in sorted(glob.glob(os.path.join(sys.argv[1], "runs", "*", "series.csv"))):
    rows = list(csv.DictReader(open(f)))
    ov = max(float(r["disc_overlap"]) for r in rows)
    worst = max(worst, ov)
    fb = 0
    for line in open(os.path.join(os.path.dirname(f), "run.toml")):
        if line.startswith("guard_fallback_steps"):
            fb = int(line.split("=")[1])
    print(
        f"| {os.path.basename(os.path.dirname(f))} | {ov:.2e} | "
        f"{max(float(r['wall_force_max']) for r in rows):.1f} | "
        f"{sum(int(r['strut_steps']) for r in rows)} | "
        f"{sum(int(r['nonconverged']) for r in rows)} | {fb} | "
        + (f"{max(float(r['wall_dent_max']) for r in rows):.3g} |" if "wall_dent_max" in rows[0] else "- |")
    )
print(f"\nlargest overlap over all runs: {worst:.2e} r")
