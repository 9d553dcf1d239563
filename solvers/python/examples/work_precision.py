"""A method study in a page: work-precision of two solvers on recorded kneading steps.

Each step is solved by each solver at a ladder of tolerances, every solve from the step's
recorded warm start (its `.warm.csv`, what the engine starts from); the x axis is the shared
exact-law residual the returned impulses reach (kneader.residuals, computed outside the
solver, so both solvers are judged alike), the y axis the solve time. One line per solver and
step; open markers where the solver did not report `converged`.

usage: python work_precision.py [STEP.ccp | FOLDER ...] [--solvers nsgs-f3,newton]
           [--tols 1e-2,1e-4,1e-6,1e-8,1e-10] [--out work_precision.png]
default: the two recorded steps in solvers/tests/data/kneading*/
"""

import argparse
import os
import statistics

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import kneader  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "..", "tests", "data")


def steps(args):
    if not args:
        args = [os.path.join(DATA, d) for d in ("kneading", "kneading_dt4e-5")]
    out = []
    for a in args:
        out += kneader.recorded_steps(a) if os.path.isdir(a) else [a]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("steps", nargs="*")
    ap.add_argument("--solvers", default="nsgs-f3,newton")
    ap.add_argument("--tols", default="1e-2,1e-4,1e-6,1e-8,1e-10")
    ap.add_argument("--repeats", type=int, default=3, help="median time of this many solves")
    ap.add_argument("--out", default="work_precision.png")
    a = ap.parse_args()
    tols = [float(t) for t in a.tols.split(",")]
    names = a.solvers.split(",")
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    colors = dict(zip(names, ["tab:blue", "tab:red", "tab:green", "tab:purple"]))
    print("step,solver,tol,status,iterations,residual_exact,time_s")
    for k, path in enumerate(steps(a.steps)):
        p, warm = kneader.read_step(path)
        for name in names:
            xs, ys, conv = [], [], []
            for tol in tols:
                s = kneader.Solver(name, tol=tol)
                runs = [s.solve(p, warm) for _ in range(a.repeats)]
                res = runs[-1]
                t = statistics.median(r.time_s for r in runs)
                xs.append(res.residuals["exact"])
                ys.append(t)
                conv.append(res.converged)
                print(f"{os.path.basename(path)},{res.solver},{tol:g},{res.status},{res.iterations},"
                      f"{res.residuals['exact']:.3e},{t:.3e}")
            ls = "-" if k == 0 else "--"
            ax.plot(xs, ys, ls, color=colors[name], label=f"{name}, {os.path.basename(path)} ({p.contacts} contacts)")
            for x, y, c in zip(xs, ys, conv):
                ax.plot([x], [y], "o", color=colors[name], mfc=colors[name] if c else "white")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.invert_xaxis()
    ax.set_xlabel("exact-law residual reached (kneader.residuals)")
    ax.set_ylabel("solve time [s] (median of %d)" % a.repeats)
    ax.set_title("Work-precision on recorded kneading steps (open: not converged)", fontsize=10)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
