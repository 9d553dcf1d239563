#!/usr/bin/env python3
"""The change of the period averages S and D between two experiments that differ in dt only.

Usage: python3 notes/scripts/dt_change.py COARSE FINE [MORE_FINE...]
       python3 notes/scripts/dt_change.py --save TABLE.csv LABEL DIR...

Each of COARSE, FINE is an experiment directory, or `TABLE.csv:LABEL`: the rows of that label
in a table written by `--save` (per-run S and D of finished runs, so that a study computed over
several machines or sessions keeps its finished runs in the repository: `notes/data/`).
`--save` appends the finished runs of the DIRs under LABEL, replacing rows of the same label and
run id.

Runs are matched by id (`ballistic-nu0.63-r004`, ...) over COARSE_DIR/runs and the FINE dirs
(several fine dirs hold parts of one experiment, e.g. computed with `--runs`); only runs present
in both are used, so the two means are over the same seeds and preparations. Per run, S and D are
the means over the samples with t/T >= 1, without the samples that contain a strut step (the
rule of `summary.md`; see sample_stats.py, whose definitions this uses). Prints, for S and D: the
coarse and fine means with their standard errors over runs, the change fine - coarse with its
standard error (independent runs: the SEs added in quadrature), the change in % of the coarse
mean, the change in units of its SE, and the verdict of issue 14's criterion (|change| < 2 SE
and < 5 %). Also the paired change (mean and SE of the per-run differences), for reference: the
same seed at two dt gives the same preparation only up to the compaction, so the pairing removes
part of the preparation's variance. Where COARSE holds more runs than are matched, also the mean
of all its runs, and where the matched ones stand in it: while the fine row is incomplete the
matched coarse runs can be an unrepresentative draw (the dt study's first four were four of the
five lowest), which this line shows. Last, each row's per-run spread over all its runs and the
ratio of the two variances with its one-sided p (Fisher's F): whether one dt scatters more.
"""
import csv
import math
import os
import statistics as st
import sys


def run_means(series):
    s, d = [], []
    for r in csv.DictReader(open(series)):
        t = float(r["t_over_T"])
        if t < 1.0 or int(r.get("strut_steps", "0") or 0) > 0:
            continue
        sx, sy = float(r["sigma_x"]), float(r["sigma_y"])
        s.append(0.5 * (sx + sy))
        d.append((1.0 if t % 1.0 < 0.5 else -1.0) * 0.5 * (sx - sy))
    return st.mean(s), st.mean(d)


def finished(dirs):
    out = {}
    for base in dirs:
        if ".csv:" in base:
            table, label = base.rsplit(":", 1)
            for r in csv.DictReader(open(table)):
                if r["label"] == label:
                    out[r["run"]] = (float(r["S"]), float(r["D"]))
            continue
        root = os.path.join(base, "runs")
        for rid in sorted(os.listdir(root)):
            if os.path.isfile(os.path.join(root, rid, "run.toml")):
                out[rid] = run_means(os.path.join(root, rid, "series.csv"))
    return out


def se(v):
    return st.stdev(v) / len(v) ** 0.5


def f_upper_tail(f, d1, d2, n=20000):
    """P(F > f) for Fisher's F with (d1, d2) degrees of freedom: its density integrated over
    t = 1/x in (0, 1/f] by the midpoint rule (no scipy here)."""

    def pdf(x):
        return math.exp(
            0.5 * d1 * math.log(d1 * x) + 0.5 * d2 * math.log(d2) - 0.5 * (d1 + d2) * math.log(d1 * x + d2)
            - math.log(x) - (math.lgamma(d1 / 2) + math.lgamma(d2 / 2) - math.lgamma((d1 + d2) / 2))
        )

    h = (1.0 / f) / n
    return sum(pdf(1.0 / ((i + 0.5) * h)) / ((i + 0.5) * h) ** 2 * h for i in range(n))


if len(sys.argv) < 3 or sys.argv[1] in ("-h", "--help") or (sys.argv[1] == "--save" and len(sys.argv) < 5):
    print(__doc__.split("\n\n")[1], file=sys.stderr)
    sys.exit(0 if len(sys.argv) > 1 and sys.argv[1] in ("-h", "--help") else 2)
for a in sys.argv[4:] if sys.argv[1] == "--save" else sys.argv[1:]:
    if not a.endswith(".csv") and not (".csv:" in a or os.path.isdir(os.path.join(a, "runs"))):
        sys.exit(f"dt_change.py: {a}: neither an experiment directory (no runs/) nor TABLE.csv:LABEL")

if sys.argv[1] == "--save":
    table, label = sys.argv[2], sys.argv[3]
    new = finished(sys.argv[4:])
    rows = list(csv.DictReader(open(table))) if os.path.isfile(table) else []
    rows = [r for r in rows if not (r["label"] == label and r["run"] in new)]
    rows += [{"label": label, "run": k, "S": repr(v[0]), "D": repr(v[1])} for k, v in sorted(new.items())]
    with open(table, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["label", "run", "S", "D"])
        w.writeheader()
        w.writerows(rows)
    print(f"{len(new)} runs of {label} -> {table} ({len(rows)} rows)")
    sys.exit(0)

coarse = finished([sys.argv[1]])
fine = finished(sys.argv[2:])
ids = sorted(set(coarse) & set(fine))
n_b = sum(i.startswith("ballistic") for i in ids)
print(f"{len(ids)} runs in both ({n_b} ballistic, {len(ids) - n_b} dla)")
if len(ids) < 2:
    sys.exit(f"dt_change.py: {len(ids)} run(s) in both; a change with its standard error needs at least 2")
for k, name in enumerate(["S", "D"]):
    a = [coarse[i][k] for i in ids]
    b = [fine[i][k] for i in ids]
    ma, mb = st.mean(a), st.mean(b)
    ch, sch = mb - ma, (se(a) ** 2 + se(b) ** 2) ** 0.5
    diffs = [y - x for x, y in zip(a, b)]
    ok = abs(ch) < 2 * sch and abs(ch) < 0.05 * abs(ma)
    print(
        f"{name}: coarse {ma:.5f} +- {se(a):.5f}, fine {mb:.5f} +- {se(b):.5f}; "
        f"change {ch:+.5f} +- {sch:.5f} = {100 * ch / ma:+.1f} % +- {100 * sch / ma:.1f} % "
        f"({ch / sch:+.2f} SE) -> {'within' if ok else 'NOT within'} 2 SE and 5 %; "
        f"paired {st.mean(diffs):+.5f} +- {se(diffs):.5f}"
    )
    if len(coarse) > len(ids):
        allc = [v[k] for v in coarse.values()]
        rank = sorted(allc)
        places = sorted(rank.index(coarse[i][k]) + 1 for i in ids)
        print(
            f"   coarse, all its {len(allc)} runs: {st.mean(allc):.5f} +- {se(allc):.5f}; "
            f"the matched runs rank {places} of {len(allc)} (1: lowest); "
            f"fine against all coarse: {100 * (mb / st.mean(allc) - 1):+.1f} %"
        )
    # The per-run scatter of each row (all its runs), and whether the two differ: the larger
    # variance over the smaller, one-sided p of Fisher's F.
    allc = [v[k] for v in coarse.values()]
    allf = [v[k] for v in fine.values()]
    if len(allc) >= 2 and len(allf) >= 2:
        vc, vf = st.variance(allc), st.variance(allf)
        big, small = ((vc, len(allc)), (vf, len(allf))) if vc >= vf else ((vf, len(allf)), (vc, len(allc)))
        ratio = big[0] / small[0]
        print(
            f"   per-run spread (SD / mean): coarse {100 * vc ** 0.5 / st.mean(allc):.1f} % over "
            f"{len(allc)} runs, fine {100 * vf ** 0.5 / st.mean(allf):.1f} % over {len(allf)}; "
            f"variance ratio {ratio:.2f}, F({big[1] - 1}, {small[1] - 1}) one-sided p = "
            f"{f_upper_tail(ratio, big[1] - 1, small[1] - 1):.3f}"
        )
