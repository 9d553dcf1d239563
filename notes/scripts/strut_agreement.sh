#!/bin/sh
# Wall force on recorded kneading strut steps, solved by several solvers and tolerances
# (notes/decisions/0003-strut-steps.md, "Strut steps of a kneading run, re-solved").
#
# usage: strut_agreement.sh OUT [KNEADER]
#
# 1. the paper's monodisperse discs, quick preset, ballistic run 0, kneaded with newton;
# 2. the steps around its floor-row strut recorded (same solver, from the compacted state);
# 3. three of them solved cold by newton (1e-7, 1e-8, 1e-9), clarabel (1e-8), nsgs-f3 (1e-4, 1e-6).
set -eu
OUT=$1
K=${2:-kneader}
HERE=$(cd "$(dirname "$0")" && pwd)
"$K" experiment --preset quick --nu 0.42 --repetitions 3 --periods 3 --radius-spread 0 --wall-yield 0 --solver newton --runs 0 --threads 1 --quiet --out "$OUT/M" || true
"$K" record --init "$OUT/M/runs/ballistic-nu0.42-r000/compacted" --skip 1670 --steps 20 --every 1 \
    --solver newton --out "$OUT/rec"
for s in 1680 1687 1689; do
    f="$OUT/rec/step_0000$s.ccp"
    for cfg in "newton 1e-7" "newton 1e-8" "newton 1e-9" "clarabel 1e-8" "nsgs-f3 1e-4" "nsgs-f3 1e-6"; do
        set -- $cfg
        st=$("$K" solve --problem "$f" --solver "$1" --tol "$2" --max-iter 100000 --solution "$OUT/sol.csv" | tail -1 | cut -d, -f3,5)
        echo "step $s $1 $2: $st $(python3 "$HERE/wall_impulse.py" "$f" "$OUT/sol.csv")"
    done
done
