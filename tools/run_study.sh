#!/usr/bin/env bash
# Runs the study's whole programme (scenes/study/, see tools/make_study_scenes.py) and draws
# every figure: each run into OUT/<scene>, the comparisons into OUT/figures_*.
#   tools/run_study.sh [OUT] [NP]     (default OUT = out/study, NP = 1 rank per run)
# The 22 runs are independent; on a workstation with C cores, NP = C runs each one on all cores.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/out/study}"
np="${2:-1}"
bdem="$root/build/release/drivers/bdem"
mkdir -p "$out"
for scene in "$root"/scenes/study/*.toml; do
  name="$(basename "${scene%.toml}")"
  if [ -f "$out/$name/summary.json" ]; then echo "done already: $name"; continue; fi
  echo "running $name"
  if [ "$np" = 1 ]; then "$bdem" run "$scene" --out "$out/$name" --overwrite -q
  else mpirun -n "$np" "$bdem" run "$scene" --out "$out/$name" --overwrite -q; fi
done
py=/usr/bin/python3
for e in 28 30 32 34; do $py "$root/tools/figures.py" "$out"/iso_e${e}_rt* --out "$out/figures_iso_e$e"; done
for rt in 0 10 20; do $py "$root/tools/figures.py" "$out"/biax_e28_rt${rt}_s* --out "$out/figures_biax_rt$rt"; done
$py "$root/tools/figures.py" "$out"/biax_e28_* --out "$out/figures_biax_all"
echo "figures in $out/figures_*"
