#!/usr/bin/env bash
# Runs the study's whole programme (scenes/study/, see tools/make_study_scenes.py) and draws
# every figure: each run into OUT/<scene>, the comparisons into OUT/figures_*.
#   tools/run_study.sh [OUT] [NP] [JOBS]   (default OUT = out/study, NP = 1 rank per run, JOBS = 1)
# The 22 runs are independent: JOBS of them run at once, each on NP ranks (use NP x JOBS = cores).
# The wall time of each call is appended to OUT/times.txt (a continued run adds a line).
# In the source tree it runs build/release/drivers/bdem and OUT defaults to out/study there;
# installed (PREFIX/share/bdem/tools/run_study.sh) it runs PREFIX/bin/bdem and OUT defaults to
# out/study in the current folder. The environment variable BDEM names another bdem executable.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
if [ -f "$root/CMakeLists.txt" ]; then  # the source tree
  out="${1:-$root/out/study}"
  bdem="${BDEM:-$root/build/release/drivers/bdem}"
else  # installed: root is PREFIX/share/bdem
  out="${1:-$PWD/out/study}"
  bdem="${BDEM:-$(cd "$root/../.." && pwd)/bin/bdem}"
fi
np="${2:-1}"
jobs="${3:-1}"
[ -x "$bdem" ] || { echo "run_study.sh: no bdem executable at $bdem (build it, or set BDEM)" >&2; exit 2; }
mkdir -p "$out"
# Checkpoints every 10 minutes of wall time: a run stopped midway (SIGTERM, a crash, the end of a
# batch job) continues from its newest checkpoint when this script is called again.
# (bdem run --resume-or-start: continued from the newest checkpoint, or started; a finished run
# is skipped here, so that times.txt records only the runs that ran.)
run_one() {
  local scene="$1" name
  name="$(basename "${scene%.toml}")"
  if [ -f "$out/$name/summary.json" ]; then echo "done already: $name"; return; fi
  if ls "$out/$name"/checkpoints/ckpt_*.h5 >/dev/null 2>&1; then echo "continuing $name"; else echo "running $name"; fi
  local args=(run "$scene" --out "$out/$name" -q --set checkpoint.seconds=600 --resume-or-start)
  if [ "$np" = 1 ]; then /usr/bin/time -f "$name %e s" -a -o "$out/times.txt" "$bdem" "${args[@]}"
  else /usr/bin/time -f "$name %e s" -a -o "$out/times.txt" mpirun -n "$np" "$bdem" "${args[@]}"; fi
}
# SIGTERM to this script stops every run at a checkpoint (each bdem of this session writes one
# and exits 75); calling the script again continues them.
trap 'pkill -TERM -s 0 -x bdem; wait; exit 75' TERM INT
status=0
for scene in "$root"/scenes/study/*.toml; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || status=$?; done
  run_one "$scene" &
done
while [ "$(jobs -rp | wc -l)" -gt 0 ]; do wait -n || status=$?; done
if [ "$status" != 0 ]; then echo "a run failed (exit $status): figures not drawn" >&2; exit "$status"; fi
py=/usr/bin/python3
for e in 28 30 32 34; do $py "$root/tools/figures.py" "$out"/iso_e${e}_rt* --out "$out/figures_iso_e$e"; done
$py "$root/tools/figures.py" "$out"/iso_e* --out "$out/figures_iso_all"
for rt in 0 10 20; do $py "$root/tools/figures.py" "$out"/biax_e28_rt${rt}_s* --out "$out/figures_biax_rt$rt"; done
$py "$root/tools/figures.py" "$out"/biax_e28_* --out "$out/figures_biax_all"
echo "figures in $out/figures_*"
