#!/usr/bin/env bash
# Newton's settings tried one at a time on a set of recorded steps (notes/journal/newton.md, "Why
# steps fail, and the settings tried"). For each setting: converged steps (of all), the summed solver time
# and the summed factorisations, Newton at 1e-10 from the recorded warm start (Jacobian form).
# Usage: notes/scripts/newton_knobs.sh STEP.ccp...   (PROBE=path of the newton_probe example)
set -euo pipefail
probe=${PROBE:-target/release/examples/newton_probe}
for cfg in "DEFAULT=1" "EXACT_FROM=1e-300" "EXACT_FROM=1e-9" "SLIP_TOL=1e-3" "GMRES=30" \
  "POLISH_AFTER=3e-5" "POLISH_AFTER=1e-4" "POLISH_AFTER=1e-3" "MI=200"; do
  env "$cfg" NO_DELASSUS=1 VERBOSE=1 "$probe" "$@" 2>/dev/null | grep ' newton@' | awk -v c="$cfg" '
    { n++; if ($4 == "converged") ok++
      for (i = 1; i <= NF; i++) {
        if ($i ~ /^t=/) { split($i, b, "="); t += b[2] + 0 }
        if ($i ~ /^factorizations=/) { split($i, q, "="); fs += q[2] }
      } }
    END { printf "| %s | %d/%d | %.2f | %d |\n", c, ok, n, t, fs }'
done
