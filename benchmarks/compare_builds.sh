#!/usr/bin/env bash
# Two bdem builds give the same outputs, byte for byte: runs the test scenes, the shipped scenes
# that run in seconds and the default scene (about a minute each) with both executables and
# compares every CSV output and every snapshot and stage-end checkpoint (tools/compare_h5.py,
# bdem_version and wall-clock attributes aside).
#
# Usage: benchmarks/compare_builds.sh OLD_BDEM NEW_BDEM [WORK] [--quick] [--no-checkpoints]
#   --quick           the test scenes only (no default scene)
#   --no-checkpoints  compare the outputs but not the checkpoints (for builds whose checkpoint
#                     layout differs; their exact restart is tested by the suite)
# A test scene the old build refuses for a key it does not know (a feature the new build adds) is
# listed as "new only" and not compared.
# Exit 0 when every output is the same; 1 with one line per file that differs.
set -euo pipefail
old=$1
new=$2
shift 2
work=/tmp/bdem-compare
quick=0
checkpoints=1
for a in "$@"; do
  case "$a" in
  --quick) quick=1 ;;
  --no-checkpoints) checkpoints=0 ;;
  *) work=$a ;;
  esac
done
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
  ok_old=1
  for which in old new; do
    exe=$old
    [ "$which" = new ] && exe=$new
    # Snapshots at every stage end, so that they are compared too.
    "$exe" run "$scene" --out "$work/$which/$name" -q --set output.snapshot_stage_end=true \
      > "$work/$which/$name.log" 2>&1 || {
      echo "$name ($which): exit $? (see $work/$which/$name.log)" >&2
      [ "$which" = old ] && ok_old=0
    }
  done
  # A scene the old build refuses as a scene (exit 2: keys it does not know) is a feature of the
  # new one, with nothing to compare it with.
  if [ "$ok_old" = 0 ] && grep -q "unknown key" "$work/old/$name.log"; then
    echo "new only: $name (the old build refuses it: $(head -1 "$work/old/$name.log"))"
    continue
  fi
  for f in "$work/old/$name"/*.csv; do
    g="$work/new/$name/$(basename "$f")"
    cmp -s "$f" "$g" || { echo "DIFFERS: $name/$(basename "$f")"; bad=1; }
  done
  h5=("$work/old/$name"/snapshots/*.h5)
  [ "$checkpoints" = 1 ] && h5+=("$work/old/$name"/checkpoints/*.h5)
  for f in "${h5[@]}"; do
    [ -e "$f" ] || continue
    g="$work/new/$name/${f#"$work/old/$name/"}"
    /usr/bin/python3 "$root/tools/compare_h5.py" "$f" "$g" --ignore-attr bdem_version --ignore-attr written \
      > /dev/null 2>&1 || { echo "DIFFERS: $name/${f#"$work/old/$name/"}"; bad=1; }
  done
  echo "compared $name"
done
exit $bad
