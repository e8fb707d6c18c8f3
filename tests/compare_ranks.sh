#!/usr/bin/env bash
# Rank-count determinism: runs SCENE on NP ranks and compares its outputs byte for byte with the
# one-rank reference run (made by the same script with NP = 1, as a ctest fixture).
#   tests/compare_ranks.sh BDEM MPIEXEC SCENE WORKDIR NP TAG [--set key=value ...]
set -euo pipefail
bdem="$1" mpiexec="$2" scene="$3" work="$4" np="$5" tag="$6"
shift 6
ref="$work/ref"
out="$work/$tag"
if [ "$np" = 1 ] && [ "$tag" = ref ]; then
  rm -rf "$ref"
  "$bdem" run "$scene" --out "$ref" -q
  exit 0
fi
[ -f "$ref/history.csv" ] || { echo "no reference run in $ref"; exit 1; }
rm -rf "$out"
"$mpiexec" -n "$np" "$bdem" run "$scene" --out "$out" -q "$@"
status=0
for f in history.csv breakage.csv particles.csv pairs.csv final.csv stages.csv specimen.csv; do
  [ -f "$ref/$f" ] || continue
  if cmp -s "$ref/$f" "$out/$f"; then
    echo "same: $f ($(wc -l < "$ref/$f") lines)"
  else
    echo "DIFFERENT: $f on $np ranks ($tag); first difference:"
    cmp "$ref/$f" "$out/$f" | head -1 || true
    diff <(head -c 100000 "$ref/$f") <(head -c 100000 "$out/$f") | head -4 || true
    status=1
  fi
done
exit $status
