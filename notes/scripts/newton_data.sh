#!/usr/bin/env bash
# The recorded kneading steps of notes/newton.md: ballistic samples of N = 250 and 1000 at
# nu = 0.42 (seed 1), kneaded with nsgs-f3 at 1e-4, every 100th step from 200 to 600 written
# with its warm start. Usage: notes/scripts/newton_data.sh DATA_DIR   (KNEADER=path of the binary)
set -euo pipefail
d=$1; k=${KNEADER:-target/release/kneader}
mkdir -p "$d"
for n in 250 1000; do
  [ -d "$d/prep_b${n}_42" ] || "$k" prepare --kind ballistic --n "$n" --nu 0.42 --seed 1 --quiet --out "$d/prep_b${n}_42"
  "$k" record --init "$d/prep_b${n}_42" --skip 100 --steps 500 --every 100 --out "$d/rec_b${n}_42"
done
