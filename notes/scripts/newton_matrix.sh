#!/bin/bash
# Usage: (cd WORKDIR && KNEADER=/path/to/kneader bash /path/to/notes/scripts/newton_matrix.sh), then
#   python3 notes/scripts/newton_matrix.py WORKDIR/cmp_*   (the table of notes/newton.md)
# Issue 13's matrix of recorded kneading steps: N x nu x preparation, 5 steps of NSGS's
# trajectory each (as the N = 4000 row of notes/newton.md), Newton at 1e-10 against nsgs-f3 1e-4.
K=${KNEADER:-target/release/kneader}
for n in 250 1000 4000; do for nu in 0.42 0.63; do for kind in ballistic dla; do
  [ "$kind" = ballistic ] && [ "$nu" = 0.42 ] && continue
  c=${kind}_${n}_${nu}
  [ -f $c.done ] && continue
  s=$(date +%s)
  [ -d prep_$c ] || $K prepare --kind $kind --n $n --nu $nu --seed 1 --quiet --out prep_$c > log_$c.txt 2>&1 || { echo "$c prepare failed" >> fail.txt; continue; }
  p=$(date +%s)
  $K record --init prep_$c --skip 50 --steps 100 --every 20 --solver nsgs-f3 --tol 1e-4 --out rec_$c >> log_$c.txt 2>&1
  $K compare --problems rec_$c --solvers newton,nsgs-f3 --variants none --tols 1e-10,1e-4 --repeats 1 --out cmp_$c >> log_$c.txt 2>&1
  e=$(date +%s)
  echo "$c prepare $((p-s)) s, record+compare $((e-p)) s" >> times.txt
  touch $c.done
done; done; done
