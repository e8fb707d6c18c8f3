#!/usr/bin/env bash
# The progress line of `bdem run` (rank 0, rewritten in place with \r): shown on a terminal, not
# in a file, not under mpirun (whose ranks see a pseudo-terminal of width 0 even when mpirun's
# output goes to a file), and under mpirun with --progress.
#   tests/test_progress.sh BDEM MPIEXEC WORKDIR
set -euo pipefail
bdem="$1"; mpiexec="$2"; work="$3"
scene="$(cd "$(dirname "$0")" && pwd)/scenes/bonded2000.toml"
rm -rf "$work" && mkdir -p "$work" && cd "$work"
# Long enough (several seconds, also with the eight-lane loops) for the line, which is rewritten
# at most once a second.
args=(run "$scene" --overwrite --set run.steps=36000 --set output.every=36000)
lines() { tr '\r' '\n' <"$1" | grep -c ': step [0-9]*, ' || true; }
fail() { echo "FAIL: $*"; exit 1; }

"$bdem" "${args[@]}" -o file >file.log 2>&1
[ "$(lines file.log)" = 0 ] || fail "progress lines in a file: $(lines file.log)"

"$mpiexec" -n 1 "$bdem" "${args[@]}" -o mpi >mpi.log 2>&1
[ "$(lines mpi.log)" = 0 ] || fail "progress lines under mpirun into a file: $(lines mpi.log)"

"$mpiexec" -n 1 "$bdem" "${args[@]}" -o forced --progress >forced.log 2>&1
[ "$(lines forced.log)" -gt 0 ] || fail "no progress line under mpirun with --progress"

if command -v script >/dev/null; then
  # A terminal of width 120 (script's pseudo-terminal, sized with stty).
  script -qc "stty cols 120; '$bdem' ${args[*]} -o tty" tty.log >/dev/null
  [ "$(lines tty.log)" -gt 0 ] || fail "no progress line on a terminal"
fi
# A specimen generation has its line too, from its first thousand steps.
"$mpiexec" -n 1 "$bdem" run "$(dirname "$scene")/ucm_biaxial.toml" -o gen --progress >gen.log 2>&1
tr '\r' '\n' <gen.log | grep -q '^bdem: specimen: layer 1 of 3, generation step 1000, ' ||
  fail "no progress line in the specimen generation: $(tr '\r' '\n' <gen.log | head -3)"
# The line never changes what is computed.
cmp -s file/history.csv forced/history.csv || fail "history.csv differs with the progress line"
echo "ok: file $(lines file.log), mpirun $(lines mpi.log), mpirun --progress $(lines forced.log), terminal $(lines tty.log 2>/dev/null || echo -)"
