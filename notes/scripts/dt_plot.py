#!/usr/bin/env python3
"""Period-averaged S and D against the time step, with standard errors, as an SVG.

usage: dt_plot.py OUT.svg DT1=DIR1 DT2=DIR2 ... [--without-struts]

Each DIR is a `kneader experiment` folder; S and D (mean +- SE over its runs, samples after the
first period) come from `sample_stats.py` next to this script, so the numbers are those of the
tables in notes/kneading.md. No plotting library is needed (the SVG is written by hand).
"""
import math
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
args = sys.argv[1:]
without = "--without-struts" in args
args = [a for a in args if a != "--without-struts"]
if len(args) < 2:
    sys.exit(__doc__)
out, pairs = args[0], args[1:]
points = []
for p in pairs:
    dt, d = p.split("=", 1)
    runs = sorted(os.path.join(d, "runs", r, "series.csv") for r in os.listdir(os.path.join(d, "runs")))
    cmd = [sys.executable, os.path.join(HERE, "sample_stats.py")] + (["--without-struts"] if without else []) + runs
    last = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip().splitlines()[-1]
    m = re.search(r"S over \d+ runs: ([\d.e-]+) \+- ([\d.e-]+).*D over \d+ runs: ([\d.e-]+) \+- ([\d.e-]+)", last)
    if not m:
        sys.exit(f"{d}: unexpected sample_stats output: {last}")
    s, se, dd, de = map(float, m.groups())
    points.append((float(dt), s, se, dd, de))
    print(f"dt {dt}: S {s:.4f} +- {se:.4f}, D {dd:.4f} +- {de:.4f}")
points.sort()

W, H, L, R, T, B = 560, 360, 70, 20, 30, 50
lx = [math.log10(p[0]) for p in points]
x0, x1 = math.floor(min(lx) * 2) / 2 - 0.1, math.ceil(max(lx) * 2) / 2 + 0.1
ys = [v for p in points for v in (p[1] - p[2], p[1] + p[2], p[3] - p[4], p[3] + p[4])]
y0, y1 = min(ys) * 0.95, max(ys) * 1.05
X = lambda v: L + (math.log10(v) - x0) / (x1 - x0) * (W - L - R)
Y = lambda v: H - B - (v - y0) / (y1 - y0) * (H - T - B)
svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
       f'<rect width="{W}" height="{H}" fill="white"/>',
       f'<line x1="{L}" y1="{H-B}" x2="{W-R}" y2="{H-B}" stroke="black"/>',
       f'<line x1="{L}" y1="{T}" x2="{L}" y2="{H-B}" stroke="black"/>']
for p in points:
    x = X(p[0])
    svg.append(f'<line x1="{x:.1f}" y1="{H-B}" x2="{x:.1f}" y2="{H-B+5}" stroke="black"/>')
    svg.append(f'<text x="{x:.1f}" y="{H-B+18}" text-anchor="middle">{p[0]:g}</text>')
n = 5
for k in range(n + 1):
    v = y0 + (y1 - y0) * k / n
    svg.append(f'<line x1="{L-5}" y1="{Y(v):.1f}" x2="{L}" y2="{Y(v):.1f}" stroke="black"/>')
    svg.append(f'<text x="{L-8}" y="{Y(v)+4:.1f}" text-anchor="end">{v:.3f}</text>')
svg.append(f'<text x="{(L+W-R)/2}" y="{H-10}" text-anchor="middle">time step dt (1/|eps_dot|), log scale</text>')
svg.append(f'<text x="16" y="{(T+H-B)/2}" text-anchor="middle" transform="rotate(-90 16 {(T+H-B)/2})">period average, r/F_c</text>')
for idx, (name, colour, dx) in enumerate([("S", "#1f77b4", -3), ("D", "#d62728", 3)]):
    pts = [(X(p[0]) + dx, p[1 + 2 * idx], p[2 + 2 * idx]) for p in points]
    svg.append('<polyline fill="none" stroke="%s" points="%s"/>' % (colour, " ".join(f"{x:.1f},{Y(v):.1f}" for x, v, _ in pts)))
    for x, v, e in pts:
        svg.append(f'<line x1="{x:.1f}" y1="{Y(v-e):.1f}" x2="{x:.1f}" y2="{Y(v+e):.1f}" stroke="{colour}"/>')
        svg.append(f'<circle cx="{x:.1f}" cy="{Y(v):.1f}" r="3.5" fill="{colour}"/>')
    svg.append(f'<text x="{W-R-120}" y="{T+14+16*idx}" fill="{colour}">{name} (mean ± SE over runs)</text>')
title = "without strut samples" if without else "all samples"
svg.append(f'<text x="{L+6}" y="{T-10}">nu = 0.63, N = 200, 6 runs per dt, {title}</text>')
svg.append("</svg>")
open(out, "w").write("\n".join(svg) + "\n")
print(f"wrote {out}")
