#!/usr/bin/env python3
"""The paper preset's cost, measured and projected, from notes/paper/cpu.csv and the records.

    python3 notes/scripts/paper_cost.py [RECORDS]        # RECORDS defaults to notes/paper

Per group (nu, preparation): the runs whose CPU was measured whole (resumed = 0), their mean
CPU, and the projection of the 80 runs from the group means (a group without a measured run
takes the mean of its nu's other group). Wall on 2 cores is CPU / 2: the runs go two at a
time, one thread each. A run resumed from a checkpoint (resumed = 1) was timed only from its
checkpoint on, so it counts as done but not in the means.
"""
import csv
import os
import sys

records = sys.argv[1] if len(sys.argv) > 1 else "notes/paper"
path = os.path.join(records, "cpu.csv")
try:
    rows = list(csv.DictReader(open(path)))
except OSError as e:
    sys.exit(f"paper_cost: cannot read {path}: {e.strerror}")
done = sorted(
    d for d in os.listdir(os.path.join(records, "runs"))
    if os.path.isfile(os.path.join(records, "runs", d, "run.toml"))
)
groups = [(nu, prep) for nu in ("0.42", "0.63") for prep in ("ballistic", "dla")]
per_group = 20


def group_of(run_id):
    prep, nu, _ = run_id.split("-")
    return nu[2:], prep


cpu = {g: [] for g in groups}
for r in rows:
    if r.get("resumed", "0") == "0":
        cpu[group_of(r["id"])].append(float(r["cpu_s"]))
n_done = {g: sum(1 for d in done if group_of(d) == g) for g in groups}
mean = {g: sum(v) / len(v) for g, v in cpu.items() if v}
for g in groups:
    if g not in mean:
        other = [m for h, m in mean.items() if h[0] == g[0]]
        if not other:
            other = list(mean.values())
        if not other:
            sys.exit("paper_cost: no run with a measured CPU time in " + path)
        mean[g] = sum(other) / len(other)

print(f"{'group':<16} {'done':>5} {'timed':>6} {'mean CPU (s)':>13}")
total = left = 0.0
for g in groups:
    v = cpu[g]
    m = f"{mean[g]:.0f}" + ("" if v else " (other group's)")
    print(f"nu {g[0]} {g[1]:<9} {n_done[g]:>5} {len(v):>6} {m:>13}")
    total += per_group * mean[g]
    left += (per_group - n_done[g]) * mean[g]
print(f"all 80 runs: {total / 3600:.1f} CPU h, {total / 7200:.1f} h wall on 2 cores")
print(f"left ({80 - len(done)} runs): {left / 3600:.1f} CPU h, {left / 7200:.1f} h wall on 2 cores, "
      f"{left / 7200 / 3:.1f} sittings of 3 h")
