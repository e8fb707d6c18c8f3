#!/usr/bin/env bash
# Strong scaling of bdem from 1 to 2 ranks (and more where the machine has the cores) on the
# dense packings of the throughput benchmark (benchmarks/README.md), unbonded and fully bonded.
#
# Usage: benchmarks/run_scaling.sh [--build DIR] [--work DIR] [--ranks "1 2"] [--sizes "50000 500000"]
#                                  [--steps-50000 N] [--steps-500000 N] [--repeat R]
# Prints one line per run and writes WORK/scaling.csv: size,mode,ranks,rep,steps,loop_seconds,
# particle_steps_per_second,ghost_exchange_seconds,rebuild_seconds (rank 0's timers).
# Each point is the best of --repeat runs (default 3): the machine is shared, best-of is the
# least disturbed measurement.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build/release"
work=/tmp/bdem-scaling
ranks="1 2"
sizes="50000 500000"
declare -A steps=([5000]=4000 [50000]=1000 [500000]=200)
repeat=3
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --ranks) ranks="$2"; shift 2 ;;
    --sizes) sizes="$2"; shift 2 ;;
    --steps-*) steps[${1#--steps-}]="$2"; shift 2 ;;
    --repeat) repeat="$2"; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "run_scaling.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_pml=ob1 OMPI_MCA_btl=self,vader
mkdir -p "$work/scenes" "$work/runs"
"$root/tools/make_packing.sh" --build "$build" "$work/packings" $sizes >/dev/null
echo "size,mode,ranks,rep,steps,loop_seconds,particle_steps_per_second,ghost_exchange_seconds,rebuild_seconds" \
  > "$work/scaling.csv"
field() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }
for n in $sizes; do
  # The box of the packing: its extent rounded out by the largest radius.
  read -r xmax ymax < <(/usr/bin/python3 - "$work/packings/packing_$n.csv" <<'PY'
import sys
xm = ym = 0.0
with open(sys.argv[1]) as f:
    rows = [l for l in f if l.strip() and not l.startswith("#")]
    for line in rows[1:]:
        i, x, y, r = line.split(",")[:4]
        xm = max(xm, float(x) + float(r)); ym = max(ym, float(y) + float(r))
print(repr(xm), repr(ym))
PY
)
  for mode in unbonded bonded; do
    scene="$work/scenes/${n}_$mode.toml"
    {
      echo "[packing]"
      echo "file = \"$work/packings/packing_$n.csv\""
      echo "[box]"
      echo "xmin = 0.0"
      echo "ymin = 0.0"
      echo "xmax = $xmax"
      echo "ymax = $ymax"
      if [ "$mode" = bonded ]; then printf '[bond]\nall_contacts = true\nRt = 20e3\n'; fi
      printf '[damping]\nlocal = 0.7\n[run]\nsteps = %s\n[output]\nevery = 1000000000\n' "${steps[$n]}"
    } > "$scene"
    for np in $ranks; do
      for rep in $(seq 1 "$repeat"); do
        out="$work/runs/${n}_${mode}_np${np}_r$rep"
        rm -rf "$out"
        mpirun -n "$np" "$build/drivers/bdem" run "$scene" --out "$out" -q
        s="$out/summary.json"
        line="$n,$mode,$np,$rep,${steps[$n]},$(field "$s" step_loop_seconds),$(field "$s" particle_steps_per_second),$(field "$s" ghost_exchange_seconds),$(field "$s" rebuild_seconds)"
        echo "$line" | tee -a "$work/scaling.csv"
      done
    done
  done
done
