#!/usr/bin/env python3
"""Largest and summed normal impulse of the wall contacts of a solved step.

usage: wall_impulse.py STEP.ccp SOLUTION.csv

Wall contacts are the contacts with a normal-only law (`law K N ...`: the walls are frictionless);
SOLUTION.csv is what `kneader solve --solution` writes (contact,row,r,u; row 0 = normal).
Divide by dt (the `meta dt` line) for forces. Used by notes/scripts/strut_agreement.sh.
"""
import sys,csv
ccp,sol=sys.argv[1],sys.argv[2]
walls=set()
for line in open(ccp):
    p=line.split()
    if p and p[0]=='law' and p[2]=='N': walls.add(int(p[1]))
rn={}
for r in csv.DictReader(open(sol)):
    if r['row']=='0': rn[int(r['contact'])]=float(r['r'])
w=[rn[c] for c in walls if c in rn]
# Yielding walls: the law line's 5th value is the cap of the shifted normal impulse.
caps={int(p[1]):float(p[6]) for p in (l.split() for l in open(ccp)) if p and p[0]=='law' and len(p)==7}
at=sum(1 for c in walls if c in caps and c in rn and rn[c]>=caps[c]*(1-1e-6))
print(f"wall contacts {len(w)} max r_n {max(w):.6e} sum r_n {sum(w):.6e}"+(f" at the cap {at}" if caps else ""))
