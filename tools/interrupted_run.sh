#!/usr/bin/env bash
# Runs a scene twice, once uninterrupted and once stopped by SIGTERM twice and continued with
# --resume (first on NP2 ranks, then on NP3), and compares the outputs byte for byte.
#   tools/interrupted_run.sh SCENE OUT [AFTER1 AFTER2] [NP1 NP2 NP3]
# The stops come AFTER1 and AFTER1 + AFTER2 steps after the start of the scene's last stage
# (defaults 40000 and 60000). NP1 is the rank count of both first runs (default 1).
set -euo pipefail
scene=$1
out=$2
after1=${3:-40000}
after2=${4:-60000}
np1=${5:-1}
np2=${6:-2}
np3=${7:-1}
root="$(cd "$(dirname "$0")/.." && pwd)"
bdem="$root/build/release/drivers/bdem"
export OMPI_MCA_rmaps_base_oversubscribe=1
[ "$(id -u)" = 0 ] && export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$out"
launch() {  # launch NP ARGS...: bdem in the background (mpirun only for more than one rank)
  local np=$1
  shift
  if [ "$np" = 1 ]; then "$bdem" run "$scene" -q "$@" & else mpirun -n "$np" "$bdem" run "$scene" -q "$@" & fi
}
last_step() { tail -1 "$1/history.csv" 2>/dev/null | cut -d, -f1; }
stages_done() { [ -f "$1/stages.csv" ] && echo $(($(wc -l <"$1/stages.csv") - 1)) || echo 0; }
n_stages=$(grep -c '^\[\[stages\]\]' "$scene")

t0=$(date +%s)
launch "$np1" --out "$out/uninterrupted" --overwrite
ref=$!
launch "$np1" --out "$out/interrupted" --overwrite
pid=$!
# Wait for the last stage to start, then stop after the given numbers of steps.
while [ "$(stages_done "$out/interrupted")" -lt $((n_stages - 1)) ]; do sleep 2; done
start=$(last_step "$out/interrupted")
for stop in $((start + after1)) $((start + after1 + after2)); do
  while [ "$(last_step "$out/interrupted")" -lt "$stop" ]; do sleep 1; done
  kill -TERM "$pid"
  wait "$pid" || true
  echo "stopped at step $(ls "$out/interrupted/checkpoints" | tail -1) ($(($(date +%s) - t0)) s)"
  np=$np2
  [ "$stop" -gt $((start + after1)) ] && np=$np3
  launch "$np" --out "$out/interrupted" --resume
  pid=$!
  echo "continued on $np rank(s)"
  [ "$stop" -gt $((start + after1)) ] && break
done
wait "$pid"
wait "$ref"
echo "both runs done in $(($(date +%s) - t0)) s"
status=0
for f in history.csv breakage.csv stages.csv final.csv specimen.csv; do
  if cmp -s "$out/uninterrupted/$f" "$out/interrupted/$f"; then echo "identical: $f"; else echo "DIFFERENT: $f"; status=1; fi
done
exit $status
