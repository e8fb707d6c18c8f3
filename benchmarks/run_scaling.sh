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
#
# --capacity: also measure what the cores give at that moment. Before each run on N > 1 ranks
# (ranks bound to cores 0..N-1), N independent 1-rank runs of the same scene run at once, each
# pinned to one of those cores (taskset). A decomposed run goes at the pace of its slowest rank,
# so its efficiency is read against N x the slowest core's rate, and against the sum of the
# cores' rates (what the machine could do with N independent runs). On a virtual machine whose
# cores differ in speed, or whose speed wanders, this separates the code from the machine.
# Writes WORK/capacity.csv: size,mode,ranks,rep,core rates (p-steps/s, ";"-separated),
# rate_ranks,efficiency_vs_slowest,efficiency_vs_sum,ghost_exchange_seconds.
set -euo pipefail
# shellcheck source=lib.sh
. "$(dirname "$0")/lib.sh"
bench_init /tmp/bdem-scaling 2,20
ranks="1 2"
sizes="50000 500000"
declare -A steps=([5000]=4000 [50000]=1000 [500000]=200)
repeat=3
capacity=0
set_steps() { steps[${2#--steps-}]="$1"; }
bench_parse --ranks=ranks --sizes=sizes '--steps-*=set_steps()' --repeat=repeat --capacity+capacity=1 -- "$@"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_pml=ob1 OMPI_MCA_btl=self,vader
mkdir -p "$work/scenes" "$work/runs"
"$root/tools/make_packing.sh" --build "$build" "$work/packings" $sizes >/dev/null
echo "size,mode,ranks,rep,steps,loop_seconds,particle_steps_per_second,ghost_exchange_seconds,rebuild_seconds" \
  > "$work/scaling.csv"
field() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }
[ "$capacity" = 1 ] && echo "size,mode,ranks,rep,core_rates,rate_ranks,efficiency_vs_slowest,efficiency_vs_sum,ghost_exchange_seconds" \
  > "$work/capacity.csv"
# The cores' rates at this moment: NP pinned 1-rank runs of SCENE at once (--capacity).
core_rates() {
  local scene="$1" np="$2" tag="$3" c pids=()
  for c in $(seq 0 $((np - 1))); do
    rm -rf "$work/runs/${tag}_core$c"
    taskset -c "$c" "$build/drivers/bdem" run "$scene" --out "$work/runs/${tag}_core$c" -q & pids+=($!)
  done
  wait "${pids[@]}"
  for c in $(seq 0 $((np - 1))); do field "$work/runs/${tag}_core$c/summary.json" particle_steps_per_second; done
}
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
        if [ "$capacity" = 1 ] && [ "$np" -gt 1 ]; then
          mapfile -t rates < <(core_rates "$scene" "$np" "${n}_${mode}_np${np}_r$rep")
          mpirun -n "$np" --bind-to core "$build/drivers/bdem" run "$scene" --out "$out" -q
        else
          mpirun -n "$np" "$build/drivers/bdem" run "$scene" --out "$out" -q
        fi
        s="$out/summary.json"
        line="$n,$mode,$np,$rep,${steps[$n]},$(field "$s" step_loop_seconds),$(field "$s" particle_steps_per_second),$(field "$s" ghost_exchange_seconds),$(field "$s" rebuild_seconds)"
        echo "$line" | tee -a "$work/scaling.csv"
        if [ "$capacity" = 1 ] && [ "$np" -gt 1 ]; then
          /usr/bin/python3 - "$n" "$mode" "$np" "$rep" "$(field "$s" particle_steps_per_second)" \
            "$(field "$s" ghost_exchange_seconds)" "${rates[@]}" <<'PY' | tee -a "$work/capacity.csv"
import sys
n, mode, np, rep, rate, ghost = sys.argv[1:7]
cores = [float(c) for c in sys.argv[7:]]
r = float(rate)
print(f"{n},{mode},{np},{rep},{';'.join('%.4g' % c for c in cores)},{r:.4g},"
      f"{r / (int(np) * min(cores)):.3f},{r / sum(cores):.3f},{ghost}")
PY
        fi
      done
    done
  done
done
