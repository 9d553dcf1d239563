#!/usr/bin/env python3
"""Sample statistics of single kneading runs, after the first period.

Usage: python3 notes/scripts/sample_stats.py DIR/runs/*/series.csv

For each run's series.csv (one row per block of K steps), over the rows with t/T >= 1, print:
S = mean of (sigma_x + sigma_y)/2 and its median, D = mean of s (sigma_x - sigma_y)/2 with
s = +1 while x is compressed (phase < 1/2) and -1 while it is stretched, and its median, the
largest (sigma_x + sigma_y)/2, and how many samples contain a non-converged step. All stresses
are in units F_c/r. These are the unsmoothed samples, so S and D differ slightly from the
smoothed period averages of `kneader experiment --preset limit`. Used for the single-run table
in notes/kneading.md §2 ("Matched accuracy"). With several files, a last line gives the mean and
standard error over the runs of the per-run S and D (unsmoothed samples, so this agrees with the
limit report's period averages only approximately; it serves for variants whose runs are not all
finished).

With --without-struts (first argument), samples containing a strut step (column strut_steps > 0,
`notes/decisions/0003-strut-steps.md`) are left out, the rule `summary.md` applies to its claim
statistics.
"""
import csv
import statistics as st
import sys

args = sys.argv[1:]
without_struts = bool(args) and args[0] == "--without-struts"
if without_struts:
    args = args[1:]
per_run = []
for path in args:
    s, d, bad, struts = [], [], 0, 0
    for r in csv.DictReader(open(path)):
        t = float(r["t_over_T"])
        if t < 1.0:
            continue
        if without_struts and int(r.get("strut_steps", "0") or 0) > 0:
            struts += 1
            continue
        sx, sy = float(r["sigma_x"]), float(r["sigma_y"])
        s.append(0.5 * (sx + sy))
        d.append((1.0 if t % 1.0 < 0.5 else -1.0) * 0.5 * (sx - sy))
        bad += int(r["nonconverged"]) > 0
    print(
        f"{path}: S={st.mean(s):.5f} median S={st.median(s):.5f} "
        f"D={st.mean(d):.5f} median D={st.median(d):.5f} largest S={max(s):.3f} "
        f"samples with a non-converged step={bad}/{len(s)}"
        + (f" strut samples left out={struts}" if without_struts else "")
    )
    per_run.append((st.mean(s), st.mean(d)))
if len(per_run) > 1:
    n = len(per_run)
    for k, name in enumerate(["S", "D"]):
        v = [r[k] for r in per_run]
        print(f"{name} over {n} runs: {st.mean(v):.5f} +- {st.stdev(v) / n**0.5:.5f} (SE)", end="; ")
    print()
