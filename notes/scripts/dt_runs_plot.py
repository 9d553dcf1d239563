#!/usr/bin/env python3
"""Per-run S and D of two rows of a dt study table, as an SVG strip plot.

usage: dt_runs_plot.py TABLE.csv LABEL_COARSE[=NAME] LABEL_FINE[=NAME] OUT.svg

TABLE.csv is a table written by `dt_change.py --save` (columns label, run, S, D); NAME, if given,
is what the plot calls the row (default: the label). Two panels,
S and D; in each, one column of points per label (a point per run: circles ballistic, squares
DLA, spread sideways by run number so that none hide another) with the row's mean +- SE as a
bar. The caption gives the change of the mean in % and in SE, and the ratio of the per-run
variances: the two things the dt study of issue 14 measures (`notes/kneading.md` §2). Only runs
present under both labels are drawn, as in `dt_change.py`. No plotting library is needed (the
SVG is written by hand, as in `dt_plot.py`).
"""
import csv
import math
import statistics as st
import sys

if len(sys.argv) != 5:
    sys.exit(__doc__)
table, a, b, out = sys.argv[1:]
(coarse, _, cname), (fine, _, fname) = a.partition("="), b.partition("=")
names = {coarse: cname or coarse, fine: fname or fine}
rows = {coarse: {}, fine: {}}
try:
    for r in csv.DictReader(open(table)):
        if r["label"] in rows:
            rows[r["label"]][r["run"]] = (float(r["S"]), float(r["D"]))
except (OSError, KeyError, ValueError) as e:
    sys.exit(f"{table}: not a dt_change.py table ({type(e).__name__}: {e})")
runs = sorted(set(rows[coarse]) & set(rows[fine]))
if len(runs) < 2:
    sys.exit(f"{table}: fewer than two runs under both {coarse} and {fine}")

W, H, L, T, B, GAP = 720, 400, 70, 50, 76, 40
PW = (W - L - GAP - 20) / 2
vals = [v for lab in rows for run in runs for v in rows[lab][run]]
y0, y1 = min(vals) * 0.9, max(vals) * 1.05
Y = lambda v: H - B - (v - y0) / (y1 - y0) * (H - T - B)
svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
       f'<rect width="{W}" height="{H}" fill="white"/>']
for k in range(6):
    v = y0 + (y1 - y0) * k / 5
    svg.append(f'<line x1="{L-5}" y1="{Y(v):.1f}" x2="{L}" y2="{Y(v):.1f}" stroke="black"/>')
    svg.append(f'<text x="{L-8}" y="{Y(v)+4:.1f}" text-anchor="end">{v:.3f}</text>')
svg.append(f'<text x="16" y="{(T+H-B)/2}" text-anchor="middle" transform="rotate(-90 16 {(T+H-B)/2})">period average, r/F_c</text>')
caption = []
for q, name in enumerate(("S", "D")):
    left = L + q * (PW + GAP)
    svg.append(f'<line x1="{left}" y1="{H-B}" x2="{left+PW:.1f}" y2="{H-B}" stroke="black"/>')
    svg.append(f'<line x1="{left}" y1="{T}" x2="{left}" y2="{H-B}" stroke="black"/>')
    svg.append(f'<text x="{left+PW/2:.1f}" y="{T-8}" text-anchor="middle" font-weight="bold">{name}</text>')
    stats = []
    for c, (lab, colour) in enumerate(((coarse, "#1f77b4"), (fine, "#d62728"))):
        xc = left + PW * (0.27 + 0.46 * c)
        svg.append(f'<text x="{xc:.1f}" y="{H-B+18}" text-anchor="middle">{names[lab]}</text>')
        v = [rows[lab][run][q] for run in runs]
        for i, (run, y) in enumerate(zip(runs, v)):
            x = xc - 40 + 80 * (i + 0.5) / len(runs)
            if run.startswith("dla"):
                svg.append(f'<rect x="{x-3.5:.1f}" y="{Y(y)-3.5:.1f}" width="7" height="7" fill="none" stroke="{colour}"/>')
            else:
                svg.append(f'<circle cx="{x:.1f}" cy="{Y(y):.1f}" r="3.5" fill="none" stroke="{colour}"/>')
        m, se = st.mean(v), st.stdev(v) / math.sqrt(len(v))
        stats.append((m, se, st.variance(v)))
        svg.append(f'<line x1="{xc-48:.1f}" y1="{Y(m):.1f}" x2="{xc+48:.1f}" y2="{Y(m):.1f}" stroke="{colour}" stroke-width="2"/>')
        svg.append(f'<line x1="{xc+52:.1f}" y1="{Y(m-se):.1f}" x2="{xc+52:.1f}" y2="{Y(m+se):.1f}" stroke="{colour}" stroke-width="2"/>')
    (mc, sc, vc), (mf, sf, vf) = stats
    ch, che = mf - mc, math.hypot(sc, sf)
    caption.append(f"{name}: change {100*ch/mc:+.1f} % ± {100*che/mc:.1f} % ({ch/che:+.2f} SE), variance ratio {vc/vf:.2f}")
svg.append(f'<text x="{L}" y="{H-40}">{len(runs)} runs in both rows (circles ballistic, squares DLA); bars: the mean, and ± SE beside it</text>')
for i, line in enumerate(caption):
    svg.append(f'<text x="{L}" y="{H-24+15*i}">{line}</text>')
svg.append("</svg>")
open(out, "w").write("\n".join(svg) + "\n")
print("\n".join(caption))
print(f"wrote {out}")
