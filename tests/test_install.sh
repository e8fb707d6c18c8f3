#!/usr/bin/env bash
# Installation: `cmake --install` of the build into a fresh prefix gives a working bdem command
# with its scenes and tools, and a CMake package bdem::core that a user project finds, compiles
# and links against (tests/consumer, whose program checks two closed forms of the contact law).
#   tests/test_install.sh CMAKE BUILD_DIR WORK CXX_COMPILER
set -euo pipefail
cmake="$1" build="$2" work="$3" cxx="$4"
src="$(cd "$(dirname "$0")" && pwd)"
prefix="$work/prefix"
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$cmake" --install "$build" --prefix "$prefix" > "$work/install.log"
for f in bin/bdem lib/libbdem_core.a include/bdem/core/engine.hpp include/bdem/core/laws/cement_bond.hpp \
  lib/cmake/bdem/bdemConfig.cmake lib/cmake/bdem/bdemConfigVersion.cmake lib/cmake/bdem/bdemTargets.cmake \
  share/bdem/scenes/default.toml share/bdem/scenes/data/lattice_20x20.csv share/bdem/tools/figures.py \
  share/bdem/tools/bdem_data.py share/bdem/tools/analysis.py share/bdem/tools/plots/common.py \
  share/doc/bdem/README.md share/doc/bdem/LICENSE share/doc/bdem/CITATION.cff share/doc/bdem/docs/physics.md; do
  [ -e "$prefix/$f" ] || fail "$f was not installed"
done
for f in bin/bdem share/bdem/tools/figures.py share/bdem/tools/run_study.sh share/bdem/tools/make_study_scenes.py; do
  [ -x "$prefix/$f" ] || fail "$f is not executable"
done
# Nothing of the build or the source tree is named by the installed package.
if grep -rl -e "$build" -e "$(cd "$src/.." && pwd)" "$prefix/lib/cmake/bdem"; then fail "the package names the build or source tree"; fi

# The installed command checks the installed scenes (one of them reads a packing file beside it).
for scene in default bonded_block; do
  "$prefix/bin/bdem" check "$prefix/share/bdem/scenes/$scene.toml" > "$work/check_$scene.txt" ||
    fail "bdem check $scene.toml: exit $?"
  grep -q "critical dt" "$work/check_$scene.txt" || fail "bdem check $scene.toml printed no critical step"
done
echo "ok: bin/bdem checks the installed scenes"

# The installed scene writer runs from its install location and writes the shipped study scenes.
"$prefix/share/bdem/tools/make_study_scenes.py" "$work/study"
diff -r "$work/study" "$prefix/share/bdem/scenes/study" > /dev/null || fail "make_study_scenes.py wrote other scenes"
echo "ok: share/bdem/tools/make_study_scenes.py writes the installed study scenes"

# The installed figure and snapshot tools import their modules (bdem_data.py, analysis.py, plots/)
# from beside them: run from elsewhere on an empty output folder, they report what is missing.
mkdir -p "$work/empty_run"
(cd / && "$prefix/share/bdem/tools/figures.py" "$work/empty_run" --out "$work/empty_figures") > "$work/figures.log" 2>&1 ||
  { cat "$work/figures.log"; fail "the installed figures.py"; }
grep -q '^skip: specimen layers: no specimen.csv' "$work/figures.log" || fail "the installed figures.py: $(cat "$work/figures.log")"
rc=0
(cd / && "$prefix/share/bdem/tools/check_snapshots.py" "$work/empty_run") > "$work/check_snapshots.log" 2>&1 || rc=$?
[ "$rc" = 77 ] || { [ "$rc" = 1 ] && grep -q 'particles.xdmf: missing' "$work/check_snapshots.log"; } ||
  { cat "$work/check_snapshots.log"; fail "the installed check_snapshots.py: exit $rc"; }
echo "ok: share/bdem/tools/figures.py and check_snapshots.py run from their install location"

# A user project: find_package(bdem), bdem::core, found in the prefix alone.
"$cmake" -S "$src/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_BUILD_TYPE=Release > "$work/consumer_configure.log" || { cat "$work/consumer_configure.log"; fail "configure"; }
found="$(sed -n 's/^bdem_DIR:PATH=//p' "$work/consumer/CMakeCache.txt")"
[ "$found" = "$prefix/lib/cmake/bdem" ] || fail "the consumer found bdem at '$found', not in $prefix"
"$cmake" --build "$work/consumer" > "$work/consumer_build.log" || { cat "$work/consumer_build.log"; fail "build"; }
"$work/consumer/bdem_consumer"
echo "ok: a project built against bdem::core from $prefix"
