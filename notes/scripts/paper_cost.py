#!/usr/bin/env python3
"""The paper preset's cost, measured and projected, from notes/paper/cpu.csv and the records.

    python3 notes/scripts/paper_cost.py [RECORDS]        # RECORDS defaults to notes/paper

Per group (nu, preparation) and build (cpu.csv's `build` column; rows without one are the
builds before 5fc08d6): the runs whose CPU was measured whole (resumed = 0) and their mean CPU.
A run resumed from a checkpoint (resumed = 1) was timed only from its checkpoint on, so it
counts as done but not in the means.

Builds fall in two classes: "old", before the cheaper NSGS stopping test of 5fc08d6
(ExactMaxCheck; the same bits, 12 % less CPU on an A/B kneading period), and "new", every build
from it on. The projection of the runs left is at the new builds: a group with a new run timed
whole takes the new mean; a group without one takes its old mean times the speed ratio, the
mean over the groups that have both of (new mean / old mean), or the old mean while no group has
both; a group with no timed run at all takes the mean of its nu's other group. Wall on 2 cores
is CPU / 2: the runs go two at a time, one thread each.
"""
import csv
import os
import sys

OLD = "pre-5fc08d6"
records = sys.argv[1] if len(sys.argv) > 1 else "notes/paper"
path = os.path.join(records, "cpu.csv")
try:
    rows = list(csv.DictReader(open(path)))
except OSError as e:
    sys.exit(f"paper_cost: cannot read {path}: {e.strerror}")
if not rows:
    sys.exit(f"paper_cost: no rows in {path}")
done = sorted(
    d for d in os.listdir(os.path.join(records, "runs"))
    if os.path.isfile(os.path.join(records, "runs", d, "run.toml"))
)
groups = [(nu, prep) for nu in ("0.42", "0.63") for prep in ("ballistic", "dla")]
per_group = 20


def group_of(run_id):
    prep, nu, _ = run_id.split("-")
    return nu[2:], prep


def build_of(r):
    return r.get("build") or OLD


cpu = {}  # (group, is_new) -> CPU seconds of the runs timed whole
for r in rows:
    if r.get("resumed", "0") == "0":
        key = (group_of(r["id"]), build_of(r) != OLD)
        cpu.setdefault(key, []).append(float(r["cpu_s"]))
mean = {k: sum(v) / len(v) for k, v in cpu.items()}
both = [g for g in groups if (g, True) in mean and (g, False) in mean]
ratio = sum(mean[(g, True)] / mean[(g, False)] for g in both) / len(both) if both else None

proj = {}
for g in groups:
    if (g, True) in mean:
        proj[g] = (mean[(g, True)], "measured")
    elif (g, False) in mean:
        proj[g] = (mean[(g, False)] * (ratio or 1.0), "old" + (" x ratio" if ratio else ", no ratio yet"))
for g in groups:
    if g not in proj:
        other = [m for h, (m, _) in proj.items() if h[0] == g[0]] or [m for m, _ in proj.values()]
        if not other:
            sys.exit("paper_cost: no run with a measured CPU time in " + path)
        proj[g] = (sum(other) / len(other), "other group's")

n_done = {g: sum(1 for d in done if group_of(d) == g) for g in groups}
print(f"old builds: before 5fc08d6; new: 5fc08d6 on" + (f"; speed ratio new/old {ratio:.3f} over {len(both)} groups" if ratio else "; no group timed in both yet"))
print(f"{'group':<16} {'done':>5} {'timed old':>10} {'mean old (s)':>13} {'timed new':>10} {'mean new (s)':>13} {'projected (s)':>14}")
total = left = 0.0
for g in groups:
    old, new = cpu.get((g, False), []), cpu.get((g, True), [])
    fmt = lambda v, k: f"{mean[(g, k)]:.0f}" if v else "-"
    m, how = proj[g]
    print(f"nu {g[0]} {g[1]:<9} {n_done[g]:>5} {len(old):>10} {fmt(old, False):>13} {len(new):>10} {fmt(new, True):>13} {m:>8.0f} ({how})")
    total += per_group * m
    left += (per_group - n_done[g]) * m
print(f"all 80 runs at the new builds: {total / 3600:.1f} CPU h, {total / 7200:.1f} h wall on 2 cores")
print(f"left ({80 - len(done)} runs): {left / 3600:.1f} CPU h, {left / 7200:.1f} h wall on 2 cores, "
      f"{left / 7200 / 3:.1f} sittings of 3 h")
