#!/usr/bin/env bash
# bdem beside LAMMPS on the same 2D problem (benchmarks/README.md, results in RESULTS.md).
#
# Usage: benchmarks/run_lammps.sh [--build DIR] [--work DIR] [--sizes "..."] [--ranks "..."]
#                                 [--steps S] [--repeat R] [--quick]
#   defaults: build/release, /tmp/bdem-lammps, sizes "5000 50000 500000", ranks "1 2",
#   steps per size 20000 / 2000 / 400, repeat 3
# Needs Debian's `lammps` package (the `lmp` program); without it the benchmark prints a line
# saying so and exits 0.
#
# The problem, identical in both codes: the dense random polydisperse packing of
# tools/make_packing.sh (6-9 mm disks, area fraction about 0.8, at rest but compressed, so that
# every disk has contacts), in a box of four frictionless walls; linear spring-dashpot contacts
# with k_n = 2.1e8 N/m, k_t = 6e7 N/m, Coulomb friction 0.2, a normal dashpot of 0.1 of critical
# damping for the mean pair (LAMMPS's gamma_n is per unit effective mass, so it matches bdem's
# damping exactly only for the mean pair), no gravity, unit thickness, density 2650 kg/m^3, the
# same time step (bdem's default, 0.2 of its critical step) and the same neighbour skin. LAMMPS:
# pair_style gran/hooke/history, dimension 2, fix enforce2d, fix nve/sphere disc, fix wall/gran
# hooke on four planes, masses set by density/disc. bdem: `bdem run` with [packing] and [box].
# The two codes run alternately, R times each; the best run of each is reported as particle-steps
# per second per core (LAMMPS's "Loop time", bdem's step_loop_seconds: both without set-up).
# bdem also runs the same problem fully bonded (every touching pair bonded, R_t = 20 kN so that
# none breaks; the study's bond stiffnesses, whose largest, k_nc = 2.1e8 N/m, is the k_n above, so
# dt and skin are the same), set beside LAMMPS's unbonded speed. The 2-rank rows also give each
# code's parallel efficiency, rate per core on 2 ranks over that on 1.
set -euo pipefail
# shellcheck source=lib.sh
. "$(dirname "$0")/lib.sh"
bench_init /tmp/bdem-lammps 2,22
sizes="5000 50000 500000"
ranks="1 2"
steps=""
repeat=3
quick_preset() { steps=200 repeat=1; }
bench_parse --sizes=sizes --ranks=ranks --steps=steps --repeat=repeat --quick+quick_preset -- "$@"
lmp=$(command -v lmp || command -v lmp_mpi || true)
if [[ -z "$lmp" ]]; then
  echo "run_lammps.sh: skipped: LAMMPS is not installed (Debian: apt-get install lammps)"
  exit 0
fi
bdem="$build/drivers/bdem"
bench_mpi_env
mkdir -p "$work/packings" "$work/runs"
# shellcheck disable=SC2086
"$root/tools/make_packing.sh" --build "$build" "$work/packings" $sizes >/dev/null

steps_for() {
  if [[ -n "$steps" ]]; then echo "$steps"; return; fi
  if (($1 <= 5000)); then echo 20000; elif (($1 <= 50000)); then echo 2000; else echo 400; fi
}

echo "code,size,ranks,rep,steps,loop_seconds,particle_steps_per_second_per_core" >"$work/raw.csv"
for n in $sizes; do
  packing="$work/packings/packing_$n.csv"
  read -r _ _ x0 y0 x1 y1 < <(head -1 "$packing")
  s=$(steps_for "$n")
  # bdem's scene; its dt and skin are then given to LAMMPS.
  scene="$work/bdem_$n.toml"
  cat >"$scene" <<EOT
# bdem beside LAMMPS: $n disks (benchmarks/run_lammps.sh)
[packing]
file = "$packing"
[material]
kn = 2.1e8
ks = 6e7
mu = 0.2
[damping]
normal = 0.1
[box]
xmin = $x0
ymin = $y0
xmax = $x1
ymax = $y1
[run]
steps = $s
[output]
every = 1000000000
[checkpoint]
stage_end = false
seconds = 0
EOT
  bonded="$work/bdem_${n}_bonded.toml"
  sed 's/^\[run\]$/[bond]\nall_contacts = true\nRt = 20e3\n[run]/' "$scene" >"$bonded"
  check=$("$bdem" check "$scene")
  dt=$(echo "$check" | awk '$1 == "dt" {print $2; exit}')
  skin=$(echo "$check" | awk '$1 == "skin" {print $2; exit}')
  [[ -n "$dt" && -n "$skin" ]] || { echo "run_lammps.sh: cannot read dt and skin from bdem check" >&2; exit 1; }
  check=$("$bdem" check "$bonded")
  [[ "$(echo "$check" | awk '$1 == "dt" {print $2; exit}')" == "$dt" &&
    "$(echo "$check" | awk '$1 == "skin" {print $2; exit}')" == "$skin" ]] ||
    { echo "run_lammps.sh: the bonded scene has another dt or skin than the unbonded one" >&2; exit 1; }
  # LAMMPS data file and input deck.
  data="$work/lammps_$n.data"
  /usr/bin/python3 - "$packing" "$data" <<'EOPY'
import sys
src, dst = sys.argv[1], sys.argv[2]
lines = open(src).read().split("\n")
x0, y0, x1, y1 = map(float, lines[0].split()[2:6])
rows = [l.split(",") for l in lines[2:] if l.strip()]
with open(dst, "w") as f:
    f.write("bdem packing (benchmarks/run_lammps.sh)\n\n")
    f.write(f"{len(rows)} atoms\n1 atom types\n\n")
    f.write(f"{x0!r} {x1!r} xlo xhi\n{y0!r} {y1!r} ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n")
    for r in rows:
        f.write(f"{r[0]} 1 {2 * float(r[3])!r} 2650 {r[1]} {r[2]} 0\n")
EOPY
  # Damping: bdem's 0.1 of critical for the mean pair (d = 7.5 mm) as LAMMPS's gamma_n.
  gamma=$(/usr/bin/python3 -c "import math; m = 2650 * math.pi * 0.00375**2; print(2 * 0.1 * math.sqrt(2.1e8 / (m / 2)))")
  deck="$work/lammps_$n.in"
  cat >"$deck" <<EOT
# LAMMPS beside bdem: $n disks (benchmarks/run_lammps.sh)
units si
dimension 2
boundary f f p
atom_style sphere
comm_modify vel yes
read_data $data
set group all density/disc 2650
neighbor $skin bin
neigh_modify delay 0 every 1 check yes
pair_style gran/hooke/history 2.1e8 6e7 $gamma $gamma 0.2 1
pair_coeff * *
fix walls_x all wall/gran hooke 2.1e8 0 0 0 0 0 xplane $x0 $x1
fix walls_y all wall/gran hooke 2.1e8 0 0 0 0 0 yplane $y0 $y1
fix integrate all nve/sphere disc
fix plane all enforce2d
timestep $dt
thermo $s
run $s
EOT
  for np in $ranks; do
    for ((rep = 1; rep <= repeat; rep++)); do
      d="$work/runs/${n}_np${np}_r$rep"
      rm -rf "$d"
      mkdir -p "$d"
      # bdem, unbonded and fully bonded
      for code in bdem bdem_bonded; do
        sc=$scene
        [[ $code == bdem_bonded ]] && sc=$bonded
        if [[ $np == 1 ]]; then "$bdem" run "$sc" --out "$d/$code" -q; else mpirun -n "$np" "$bdem" run "$sc" --out "$d/$code" -q; fi
        loop=$(grep -o '"step_loop_seconds": [0-9.e+-]*' "$d/$code/summary.json" | awk '{print $2}')
        echo "$code,$n,$np,$rep,$s,$loop,$(awk -v n="$n" -v s="$s" -v t="$loop" -v p="$np" 'BEGIN {printf "%.6g", n * s / t / p}')" |
          tee -a "$work/raw.csv"
      done
      # LAMMPS
      (cd "$d" && mpirun -n "$np" "$lmp" -in "$deck" -log log.lammps -screen none)
      loop=$(awk '/^Loop time of/ {print $4}' "$d/log.lammps")
      echo "lammps,$n,$np,$rep,$s,$loop,$(awk -v n="$n" -v s="$s" -v t="$loop" -v p="$np" 'BEGIN {printf "%.6g", n * s / t / p}')" |
        tee -a "$work/raw.csv"
    done
  done
done
/usr/bin/python3 - "$work/raw.csv" <<'EOPY' | tee "$work/results.md"
import csv, sys
best = {}
for r in csv.DictReader(open(sys.argv[1])):
    k = (int(r["size"]), int(r["ranks"]), r["code"])
    best[k] = max(best.get(k, 0.0), float(r["particle_steps_per_second_per_core"]))
nan = float("nan")
def ratio(a, b):
    return a / b if a and b else nan
def eff(n, np, code):  # rate per core on np ranks over the rate on 1 rank
    return ratio(best.get((n, np, code), 0), best.get((n, 1, code), 0))
print("| disks | ranks | bdem unbonded (particle-steps/s/core) | bdem bonded | LAMMPS | bdem / LAMMPS | bdem bonded / LAMMPS | efficiency bdem / bonded / LAMMPS |")
print("|---|---|---|---|---|---|---|---|")
for n, np in sorted({(k[0], k[1]) for k in best}):
    b, bb, l = (best.get((n, np, c), 0) for c in ("bdem", "bdem_bonded", "lammps"))
    e = "" if np == 1 else " / ".join(f"{100 * eff(n, np, c):.0f} %" for c in ("bdem", "bdem_bonded", "lammps"))
    print(f"| {n:,} | {np} | {b:.3g} | {bb:.3g} | {l:.3g} | {ratio(b, l):.2f} | {ratio(bb, l):.2f} | {e} |")
EOPY
