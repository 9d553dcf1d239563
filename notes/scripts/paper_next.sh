#!/usr/bin/env bash
# The paper preset's ensemble, one sitting's share: computes the next COUNT runs missing from
# notes/paper/ (JOBS at a time, one thread each), and merges each finished run's record into
# notes/paper/ as soon as it is written, so that what a sitting finished is committable at once
# and an interrupted run continues from its checkpoint when the script is started again.
#
#     notes/scripts/paper_next.sh SCRATCH [COUNT] [--jobs J] [--dry-run]
#
# Order: runs with a checkpoint in SCRATCH first (they continue), then by repetition k over the
# four groups (nu 0.42 ballistic 0-19, DLA 20-39; nu 0.63 ballistic 40-59, DLA 60-79), so that
# every group grows alike and a partial report exists from the fourth run on. Each run's CPU
# and wall time (from /usr/bin/time) are appended to notes/paper/cpu.csv (resumed=1: timed from
# its checkpoint on, so the interrupted part is left out). The merge takes a
# lock, so two runs ending together do not write notes/paper/ at once. Once every group has a
# run, each merge also rewrites the partial report (summary.md, figures, curves).
#
# KNEADER names the binary (default: target/release/kneader); KNEADER_BUILD labels its rows in
# cpu.csv (default: the last commit that changed src/, solvers/ or Cargo.*, which is the build
# when KNEADER was built from this tree), so that costs of different builds are told apart.
# Run from the repository root; commit notes/paper afterwards (notes/paper-preset.md).
set -euo pipefail

usage="usage: notes/scripts/paper_next.sh SCRATCH [COUNT] [--jobs J] [--dry-run]"
scratch="" count=2 jobs=$(nproc) dry=0
while [ $# -gt 0 ]; do
  case "$1" in
    --jobs) jobs="${2:?$usage}"; shift 2 ;;
    --dry-run) dry=1; shift ;;
    -h|--help) echo "$usage"; exit 0 ;;
    -*) echo "paper_next: unknown option $1; $usage" >&2; exit 2 ;;
    *) if [ -z "$scratch" ]; then scratch="$1"; else count="$1"; fi; shift ;;
  esac
done
[ -n "$scratch" ] || { echo "$usage" >&2; exit 2; }
[[ "$count" =~ ^[0-9]+$ ]] || { echo "paper_next: COUNT must be a whole number, got '$count'" >&2; exit 2; }
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "paper_next: --jobs must be a positive whole number, got '$jobs'" >&2; exit 2; }
kneader="${KNEADER:-target/release/kneader}"
[ -x "$kneader" ] || { echo "paper_next: $kneader is not an executable (build with cargo build --release, or set KNEADER)" >&2; exit 2; }
[ -d notes/paper ] || { echo "paper_next: run from the repository root (no notes/paper here)" >&2; exit 2; }
build="${KNEADER_BUILD:-$(git log -1 --format=%h -- src solvers Cargo.toml Cargo.lock 2>/dev/null || true)}"
build="${build:-unknown}"
if [ -n "${KNEADER:-}" ] && [ -z "${KNEADER_BUILD:-}" ]; then
  # A binary named by KNEADER need not be built from this tree (or with its default flags).
  echo "paper_next: KNEADER is set but KNEADER_BUILD is not: cpu.csv rows are labelled '$build', the tree's last code commit; set KNEADER_BUILD if $kneader was built otherwise" >&2
fi
records=notes/paper

id_of() { # run index -> run id
  local i=$1 nu prep k
  if [ "$i" -lt 40 ]; then nu=0.42; else nu=0.63; fi
  if [ $(((i / 20) % 2)) -eq 0 ]; then prep=ballistic; else prep=dla; fi
  k=$((i % 20))
  printf '%s-nu%s-r%03d' "$prep" "$nu" "$k"
}

plan=()
for d in "$scratch"/run-*/checkpoints/*.cbor; do
  [ -e "$d" ] || continue
  i=${d#"$scratch"/run-}; i=${i%%/*}
  [ -f "$records/runs/$(id_of "$i")/run.toml" ] || plan+=("$i")
done
for k in $(seq 0 19); do
  for g in 0 20 40 60; do
    i=$((g + k))
    [ -f "$records/runs/$(id_of "$i")/run.toml" ] && continue
    [[ " ${plan[*]-} " == *" $i "* ]] && continue
    plan+=("$i")
  done
done
plan=("${plan[@]:0:$count}")
echo "paper_next: $(ls "$records/runs" 2>/dev/null | wc -l) of 80 runs in $records; next: ${plan[*]:-none}"
[ "$dry" = 1 ] && exit 0
[ ${#plan[@]} -gt 0 ] || exit 0

mkdir -p "$scratch"
[ -f "$records/cpu.csv" ] || echo "id,index,cpu_s,wall_s,finished,resumed,build" > "$records/cpu.csv"

one() {
  local i=$1 id out resumed=0
  id=$(id_of "$i"); out="$scratch/run-$i"
  # A run that continues from a checkpoint is timed from there on only: its cpu_s and wall_s
  # leave out the earlier, interrupted part, so projections of cost use the resumed=0 rows.
  compgen -G "$out/checkpoints/*.cbor" > /dev/null && resumed=1
  if ! /usr/bin/time -f '%U %S %e' -o "$scratch/time-$i" \
      "$kneader" experiment --preset paper --runs "$i" --threads 1 --out "$out" > "$scratch/log-$i" 2>&1; then
    echo "paper_next: run $i ($id) failed or was stopped; see $scratch/log-$i (started again, it continues from its checkpoint)" >&2
    return 1
  fi
  (
    flock 9
    "$kneader" aggregate "$records" "$out" --out "$records" --records --partial 2>&1 | sed 's/^/  /'
    read -r u s e < <(tail -n 1 "$scratch/time-$i")
    echo "$id,$i,$(awk -v u="$u" -v s="$s" 'BEGIN { print u + s }'),$e,$(date -u +%FT%TZ),$resumed,$build" >> "$records/cpu.csv"
  ) 9> "$scratch/.merge.lock"
  echo "paper_next: run $i ($id) merged into $records"
}

pids=()
for i in "${plan[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  one "$i" &
  pids+=($!)
done
rc=0
for p in "${pids[@]}"; do wait "$p" || rc=1; done
exit $rc
