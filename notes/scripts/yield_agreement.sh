#!/bin/sh
# Wall impulses of recorded strut steps with yielding walls, solved by several solvers and
# tolerances (notes/decisions/0004-yielding-walls.md, "Strut steps with yielding walls").
#
# usage: yield_agreement.sh OUT [KNEADER]
#
# 1. the paper's monodisperse discs, quick preset, ballistic run 4 (a floor-row strut with NSGS),
#    walls yielding at 30 F_c;
# 2. steps 1238..1244 of its kneading recorded (NSGS, from the compacted state);
# 3. steps 1238 and 1244 solved cold by nsgs-f3 (1e-4, 1e-6, 1e-7, 1e-8), clarabel (1e-8) and
#    newton (1e-8, 1e-10).
set -eu
OUT=$1
K=${2:-kneader}
HERE=$(cd "$(dirname "$0")" && pwd)
"$K" experiment --preset quick --nu 0.42 --periods 3 --radius-spread 0 --repetitions 10 --runs 4 --wall-yield 30 \
    --threads 1 --quiet --out "$OUT/M" || true
"$K" record --init "$OUT/M/runs/ballistic-nu0.42-r004/compacted" --skip 1236 --steps 8 --every 2 \
    --wall-yield 30 --out "$OUT/rec"
for s in 1238 1244; do
    f="$OUT/rec/step_0000$s.ccp"
    for cfg in "nsgs-f3 1e-4" "nsgs-f3 1e-6" "nsgs-f3 1e-7" "nsgs-f3 1e-8" "clarabel 1e-8" "newton 1e-8" "newton 1e-10"; do
        set -- $cfg
        st=$("$K" solve --problem "$f" --solver "$1" --tol "$2" --max-iter 100000 --solution "$OUT/sol.csv" | tail -1 | cut -d, -f3,5)
        echo "step $s $1 $2: $st $(python3 "$HERE/wall_impulse.py" "$f" "$OUT/sol.csv")"
    done
done
