#!/usr/bin/env python3
"""The kneading rows a run's checkpoint holds, as the run's series.csv: for a run too dear to
finish (a tol / 100 reference at dt 1e-4 costs about 16x its base per step), what it computed
up to its last checkpoint is a measurement of those periods, bit for bit the rows the finished
run would write (checkpoints store every float exactly, src/experiment/checkpoint.rs).

    python3 notes/scripts/checkpoint_rows.py DIR/checkpoints/<run id>.cbor OUT_RUNS [--upto P]

Writes OUT_RUNS/<run id>/series.csv.gz with the rows of t/T <= P (default: all rows), and
OUT_RUNS/<run id>/from_checkpoint.toml saying what the rows are (steps done, unconverged steps,
solve time, the configuration). Needs the `cbor2` module (pip install cbor2). Compare with
pair_shift.py, which counts only complete periods. Run from the repository root
(notes/numerics.md, "At N = 1000").
"""
import argparse
import gzip
import io
import os
import sys

try:
    import cbor2
except ImportError:
    sys.exit("checkpoint_rows: needs the cbor2 module (pip install cbor2)")

def fmt(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return v
    if isinstance(v, dict) and len(v) == 1:  # a unit enum variant with data, e.g. the status
        return next(iter(v)).lower()
    return str(v)


def main(argv):
    ap = argparse.ArgumentParser(usage=__doc__.strip().split("\n\n")[1].strip())
    ap.add_argument("checkpoint")
    ap.add_argument("out_runs")
    ap.add_argument("--upto", type=float, default=None, help="keep rows of t/T <= this")
    a = ap.parse_args(argv[1:])
    ck, out, upto = a.checkpoint, a.out_runs, a.upto
    with open(ck, "rb") as f:
        d = cbor2.load(f)
    rows = d["knead"]["out"]["rows"]
    if not rows:
        sys.exit(f"checkpoint_rows: {ck} holds no kneading row yet")
    if upto is not None:
        rows = [r for r in rows if r["t_over_T"] <= upto + 1e-12]
    run = os.path.join(out, d["id"])
    os.makedirs(run, exist_ok=True)
    cols = list(rows[0].keys())
    # mtime=0: the same checkpoint gives the same bytes (gzip stores the time otherwise)
    with gzip.GzipFile(os.path.join(run, "series.csv.gz"), "wb", mtime=0) as z, io.TextIOWrapper(
        z, encoding="utf-8"
    ) as f:
        f.write(",".join(cols) + "\n")
        for r in rows:
            f.write(",".join(fmt(r[c]) for c in cols) + "\n")
    c = d["knead"]["out"]["counts"]
    kept_steps = sum(int(r["steps"]) for r in rows)
    kept_nonconv = sum(int(r["nonconverged"]) for r in rows)
    with open(os.path.join(run, "from_checkpoint.toml"), "w") as f:
        f.write(f'# rows of t/T <= {rows[-1]["t_over_T"]} taken from {os.path.basename(ck)}\n')
        f.write(f'id = "{d["id"]}"\nrows = {len(rows)}\nlast_t_over_T = {rows[-1]["t_over_T"]}\n')
        f.write(f"steps = {kept_steps}\nnonconverged = {kept_nonconv}\n")
        f.write("# the checkpoint's whole progress (it may hold more rows than kept)\n")
        f.write(f'checkpoint_steps = {c["steps"]}\ncheckpoint_nonconverged = {c["nonconverged"]}\n')
        f.write(f'checkpoint_iterations = {c["iterations"]}\ncheckpoint_solve_s = {c["solve_s"]}\n')
        f.write(f'checkpoint_wall_s = {d["knead"]["out"]["wall_s"]}\n')
        f.write('config = """\n' + d["config"] + '"""\n')
    print(f"{run}: {len(rows)} rows up to t/T = {rows[-1]['t_over_T']}: {kept_steps} steps, {kept_nonconv} not converged")


if __name__ == "__main__":
    main(sys.argv)
