#!/usr/bin/env python3
"""Newton's time on recorded steps under several probe settings, interleaved.

Usage: python3 notes/scripts/newton_interleaved.py [REPS=3] "ENV1" "ENV2" ... FILE.ccp ...

Each argument with '=' is a setting: space-separated environment assignments for the
`newton_probe` example (PROBE=path, default target/release/examples/newton_probe), e.g.
"X=1" (the defaults) or "PRESOLVE=1e-4 START_POLISH=8". Every file is solved once per setting
per repeat, the settings interleaved file by file (so a change of the machine's load falls on
all settings alike); prints per setting the converged count, the median over files of the
time ratio to the first setting (each file's median over repeats), the summed medians, and
the median ratio to the probe's nsgs-f3 at 1e-4 on the same file.
"""
import os, subprocess, sys, statistics as st
args = sys.argv[1:]
reps = 3
if args and args[0].startswith('REPS='):
    reps = int(args[0][5:]); args = args[1:]
cfgs = [c for c in args if '=' in c]
files = [f for f in args if '=' not in f]
T = {c: {f: [] for f in files} for c in cfgs}
OK = {c: {} for c in cfgs}
NS = {f: [] for f in files}
for rep in range(reps):
    for f in files:
        for c in cfgs:
            env = dict(os.environ, NO_DELASSUS='1', VERBOSE='1')
            for kv in c.split():
                k, v = kv.split('=', 1); env[k] = v
            out = subprocess.run([os.environ.get('PROBE', 'target/release/examples/newton_probe'), f], env=env, capture_output=True, text=True).stdout
            for line in out.splitlines():
                if ' newton@' in line:
                    tt = float([x for x in line.split() if x.startswith('t=')][0][2:-1])
                    T[c][f].append(tt); OK[c][f] = line.split()[3] == 'converged'
                elif ' nsgs-f3@1e-4' in line:
                    NS[f].append(float([x for x in line.split() if x.startswith('t=')][0][2:-1]))
base = cfgs[0]
print('| config | converged | median time ratio to first | sum of median times (s) | median ratio to nsgs-f3 1e-4 |')
print('|---|---|---|---|---|')
for c in cfgs:
    m = {f: st.median(T[c][f]) for f in files}
    mb = {f: st.median(T[base][f]) for f in files}
    r = [m[f] / mb[f] for f in files]
    rn = [m[f] / st.median(NS[f]) for f in files]
    print(f'| {c} | {sum(OK[c].values())}/{len(files)} | {st.median(r):.3f} | {sum(m.values()):.3f} | {st.median(rn):.1f} |')
