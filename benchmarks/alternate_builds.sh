#!/usr/bin/env bash
# Throughput of two bdem builds on one scene, run alternately (old, new, old, new, ...) so that a
# host whose speed drifts slows both alike: summary.json's particle_steps_per_second of each run,
# and the share of CPU time the host stole during it (from /proc/stat).
#
# Usage: benchmarks/alternate_builds.sh OLD_BDEM NEW_BDEM SCENE [ROUNDS] [STEPS] [--set KEY=VALUE ...]
#   ROUNDS  pairs of runs (default 5); STEPS steps a run (default 2000); --set passed to both
# Runs go to /tmp/bdem-alternate/{old,new}; one rank each.
set -euo pipefail
old=$1 new=$2 scene=$3
rounds=${4:-5}
steps=${5:-2000}
shift $(($# < 5 ? $# : 5))
export OMPI_MCA_ess_singleton_isolated=1 OMPI_MCA_btl=self OMPI_MCA_pml=ob1
cpu() { awk '/^cpu /{s = 0; for (i = 2; i <= NF; i++) s += $i; print $9, s}' /proc/stat; }
echo "round build particle_steps_per_second steal_percent"
for i in $(seq 1 "$rounds"); do
  for v in old new; do
    b=$old
    [ $v = new ] && b=$new
    out=/tmp/bdem-alternate/$v
    rm -rf "$out"
    read -r s0 t0 < <(cpu)
    "$b" run "$scene" -q --out "$out" --set run.steps="$steps" "$@" > /dev/null
    read -r s1 t1 < <(cpu)
    rate=$(/usr/bin/python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['particle_steps_per_second'])" \
      "$out/summary.json")
    echo "$i $v $rate $(awk -v s=$((s1 - s0)) -v t=$((t1 - t0)) 'BEGIN { printf "%.1f", (t > 0) ? 100 * s / t : 0 }')"
  done
done
