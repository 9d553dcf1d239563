#!/usr/bin/env bash
# A/B cost of VTK output on a kneading run: the same one-period `kneader knead` of a prepared
# sample without (A) and with --vtk-every 10 (B), interleaved A B A B ..., wall and CPU
# (user + sys) times in OUT_DIR/times.csv (see notes/paraview.md).
# Usage: notes/scripts/vtk_cost.sh INIT_DIR OUT_DIR [PAIRS]   (KNEADER=path of the binary)
set -euo pipefail
init=$1; out=$2; pairs=${3:-3}
k=${KNEADER:-target/release/kneader}
mkdir -p "$out"
echo "pair,variant,wall_s,cpu_s,steps,frames" > "$out/times.csv"
for p in $(seq 1 "$pairs"); do
  for v in A B; do
    extra=()
    [ "$v" = B ] && extra=(--vtk-every 10)
    d="$out/run-$p-$v"
    /usr/bin/time -f "%e %U %S" -o "$out/time.txt" \
      "$k" knead --init "$init" --periods 1 --quiet --out "$d" "${extra[@]}" 2>/dev/null
    read -r wall user sys < "$out/time.txt"
    steps=$(sed -n 's/.*- \([0-9]*\) steps in .*/\1/p' "$d/summary.md")
    frames=0; [ -d "$d/vtk" ] && frames=$(( $(ls "$d/vtk" | grep -c '\.vtp$') / 3 ))
    echo "$p,$v,$wall,$(echo "$user + $sys" | bc),$steps,$frames" >> "$out/times.csv"
    [ "$v" = B ] && du -sh "$d/vtk" | cut -f1 > "$out/vtk_size.txt"
    rm -rf "$d"
  done
done
cat "$out/times.csv"
