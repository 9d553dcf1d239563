#!/usr/bin/env python3
"""Where Newton attempts stall, from `examples/newton_trace` CSVs (notes/newton.md, "Flat
exact-shift phase").

Usage: python3 notes/scripts/trace_stalls.py flat K CSV...   consecutive exact-shift runs
       python3 notes/scripts/trace_stalls.py gap K CSV...    interior plateaus

`flat K`: an attempt would end at its K-th consecutive exact-shift iterate whose shared
residuals lie within a factor 1.01 (the solver's `flat_window` rule). `gap K`: an attempt would
end once K factorisations pass in which the best interior or exact-shift iterate has not halved.
For each rule: how many of the attempts that converged would have been cut (and where), and how
many of the attempts that failed would have been cut and the factorisations that saves.
"""
import collections
import csv
import sys

RATIO = 1.01


def load(files):
    att, final = collections.OrderedDict(), {}
    for f in files:
        for r in csv.DictReader(open(f)):
            key = (f, r["problem"], int(r["attempt"]))
            att.setdefault(key, []).append(
                (int(r["factorizations"]), r["phase"], float(r["residual"])))
            final[key[:2]] = r["status"]
    return att, final


def cut_flat(pts, k):
    run = []
    for fa, ph, res in pts:
        if ph == "exact-shift":
            run.append(res)
            w = run[-k:]
            if len(w) == k and max(w) <= RATIO * min(w):
                return fa
        elif ph == "interior":
            run = []
    return None


def cut_gap(pts, k):
    ref, since = None, None
    for fa, ph, res in pts:
        if ph not in ("interior", "exact-shift"):
            continue
        if ref is None or res < 0.5 * ref:
            ref, since = res, fa
        if fa - since >= k:
            return fa
    return None


def main():
    if len(sys.argv) < 4 or sys.argv[1] not in ("flat", "gap"):
        sys.exit("usage: trace_stalls.py flat|gap K CSV...")
    try:
        k = int(sys.argv[2])
    except ValueError:
        sys.exit(f"trace_stalls.py: K must be a whole number, not {sys.argv[2]!r}")
    rule = cut_flat if sys.argv[1] == "flat" else cut_gap
    try:
        att, final = load(sys.argv[3:])
    except (OSError, KeyError, ValueError) as e:
        sys.exit(f"trace_stalls.py: not a newton_trace CSV with an attempt column: {e}")
    last = {}
    for (f, p, a) in att:
        last[(f, p)] = max(a, last.get((f, p), -1))
    conv, lost, fail, stopped, saved = 0, [], 0, 0, 0
    for key, pts in att.items():
        at = rule(pts, k)
        if last[key[:2]] == key[2] and final[key[:2]] == "converged":
            conv += 1
            if at is not None:
                lost.append(f"{key[1]}#{key[2]}@{at}")
        else:
            fail += 1
            if at is not None:
                stopped += 1
                saved += pts[-1][0] - at
    print(f"{sys.argv[1]} K={k}: converging attempts {conv}, cut {len(lost)} {' '.join(lost[:6])}")
    print(f"  failing attempts {fail}, cut {stopped}, factorisations saved {saved}")


if __name__ == "__main__":
    main()
