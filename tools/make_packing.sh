#!/usr/bin/env bash
# Generates the dense random polydisperse packings of the throughput benchmark
# (benchmarks/README.md): one tile of TILE disks compressed by bdem's engine, replicated on a
# grid to each requested size. Generated files stay out of git: write them under build/ or /tmp.
#
# Usage: tools/make_packing.sh [--build DIR] [--tile N] [--seed S] [--shuffle SEED] OUTDIR [SIZE...]
#   --build DIR     build folder holding benchmarks/bdem_make_packing (default build/release)
#   --tile N        disks in the tile (default 5000); every SIZE must be a multiple of it
#   --seed S        seed of the tile (default 1)
#   --shuffle SEED  also write packing_SIZE_shuffled.csv, ids and file order permuted at random
#   SIZE...         default: 5000 50000 500000
# Writes OUTDIR/packing_SIZE.csv for each size (the tile itself for SIZE = TILE); a file that
# already exists is kept, so a second call does nothing.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build/release"
tile=5000
seed=1
shuffle=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --tile) tile="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --shuffle) shuffle="$2"; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    -*) echo "make_packing.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
[[ $# -ge 1 ]] || { echo "usage: tools/make_packing.sh [--build DIR] [--tile N] [--seed S] OUTDIR [SIZE...]" >&2; exit 2; }
out="$1"; shift
sizes=("$@")
[[ ${#sizes[@]} -gt 0 ]] || sizes=(5000 50000 500000)
gen="$build/benchmarks/bdem_make_packing"
if [[ ! -x "$gen" ]]; then
  cmake --build "$build" --target bdem_make_packing >/dev/null
fi
mkdir -p "$out"
tile_csv="$out/tile_${tile}_seed${seed}.csv"
[[ -s "$tile_csv" ]] || "$gen" tile "$tile_csv" --n "$tile" --seed "$seed"
for n in "${sizes[@]}"; do
  if (( n % tile != 0 )); then echo "make_packing.sh: size $n is not a multiple of the tile ($tile)" >&2; exit 2; fi
  k=$(( n / tile ))
  # The most nearly square grid nx x ny = k, nx >= ny.
  ny=1
  for (( d = 1; d * d <= k; d++ )); do (( k % d == 0 )) && ny=$d; done
  nx=$(( k / ny ))
  f="$out/packing_${n}.csv"
  [[ -s "$f" ]] || "$gen" replicate "$tile_csv" "$f" --nx "$nx" --ny "$ny"
  if [[ -n "$shuffle" ]]; then
    f="$out/packing_${n}_shuffled.csv"
    [[ -s "$f" ]] || "$gen" replicate "$tile_csv" "$f" --nx "$nx" --ny "$ny" --shuffle "$shuffle"
  fi
done
