#!/usr/bin/env bash
# The Siconos-format set of notes/newton.md ("The Delassus form's exact shift"): the recorded
# kneading steps of newton_data.sh and of "Why steps fail" (DATA/rec_b250_42, rec_b1000_42,
# rec_b1000_e25, rec_d200_063) and ten steps of scenes/box_compaction.toml, exported as Siconos
# sparse-block files by `kneader compare --siconos`, then each solved cold by Newton at 1e-10.
# Usage: notes/scripts/siconos_set.sh DATA_DIR OUT_DIR [MAX_ITER]   (KNEADER=path of the binary)
# Prints one line per file (file,solve's CSV line) and the totals.
set -euo pipefail
data=$1; out=$2; mi=${3:-100}; k=${KNEADER:-target/release/kneader}
mkdir -p "$out"
[ -d "$out/box_compaction" ] || "$k" record --scene scenes/box_compaction.toml --every 400 --out "$out/box_compaction" >/dev/null
for s in rec_b250_42 rec_b1000_42 rec_b1000_e25 rec_d200_063 box_compaction; do
  src="$data/$s"; [ "$s" = box_compaction ] && src="$out/$s"
  [ -d "$out/cmp_$s" ] || "$k" compare --problems "$src" --siconos --solvers nsgs --variants none \
    --tols 1e-4 --siconos-max-iter 10 --quiet --out "$out/cmp_$s" >/dev/null
done
for f in "$out"/cmp_*/siconos/*.dat; do
  echo "$f,$("$k" solve --problem "$f" --solver newton --tol 1e-10 --max-iter "$mi" | tail -1)"
done | tee "$out/newton_mi$mi.csv" | awk -F, '{n++; if ($4 == "converged") c++; if ($8 + 0 <= 1e-10) s++; t += $9}
  END {printf "converged %d/%d, Siconos error <= 1e-10 %d/%d, total solve time %.1f s\n", c, n, s, n, t}'
