#!/usr/bin/env bash
# Two bdem builds give the same outputs, byte for byte: runs the test scenes, the shipped scenes
# that run in seconds and the default scene (about a minute each) with both executables and
# compares every CSV output and every snapshot and stage-end checkpoint (tools/compare_h5.py,
# bdem_version and wall-clock attributes aside).
#
# Usage: benchmarks/compare_builds.sh OLD_BDEM NEW_BDEM [WORK] [--quick]
#   --quick   the test scenes only (no default scene)
# Exit 0 when every output is the same; 1 with one line per file that differs.
set -euo pipefail
old=$1
new=$2
work=${3:-/tmp/bdem-compare}
quick=0
[ "${4:-}" = "--quick" ] || [ "${3:-}" = "--quick" ] && quick=1
[ "${3:-}" = "--quick" ] && work=/tmp/bdem-compare
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
export OMPI_MCA_ess_singleton_isolated=1 OMPI_MCA_btl=self OMPI_MCA_pml=ob1
rm -rf "$work"
mkdir -p "$work/old" "$work/new"

scenes=("$root"/tests/scenes/*.toml "$root/scenes/bonded_block.toml")
[ "$quick" = 1 ] || scenes+=("$root/scenes/default.toml")
bad=0
for scene in "${scenes[@]}"; do
  name=$(basename "${scene%.toml}")
  for which in old new; do
    exe=$old
    [ "$which" = new ] && exe=$new
    # Snapshots at every stage end, so that they are compared too.
    "$exe" run "$scene" --out "$work/$which/$name" -q --set output.snapshot_stage_end=true \
      > "$work/$which/$name.log" 2>&1 || echo "$name ($which): exit $? (see $work/$which/$name.log)" >&2
  done
  for f in "$work/old/$name"/*.csv; do
    g="$work/new/$name/$(basename "$f")"
    cmp -s "$f" "$g" || { echo "DIFFERS: $name/$(basename "$f")"; bad=1; }
  done
  for f in "$work/old/$name"/snapshots/*.h5 "$work/old/$name"/checkpoints/*.h5; do
    [ -e "$f" ] || continue
    g="$work/new/$name/${f#"$work/old/$name/"}"
    /usr/bin/python3 "$root/tools/compare_h5.py" "$f" "$g" --ignore-attr bdem_version --ignore-attr written \
      > /dev/null 2>&1 || { echo "DIFFERS: $name/${f#"$work/old/$name/"}"; bad=1; }
  done
  echo "compared $name"
done
exit $bad
