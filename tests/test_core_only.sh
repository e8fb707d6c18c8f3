#!/usr/bin/env bash
# The core builds and passes its unit tests where MPI, HDF5, METIS, toml11, CLI11, fmt and
# nlohmann_json cannot be found: a configuration of the source tree with -DBDEM_CORE_ONLY=ON and
# CMAKE_DISABLE_FIND_PACKAGE_<name> for each of them (find_package of a disabled package finds
# nothing, and stops the configuration when the package is REQUIRED) builds bdem_core and
# bdem_core_tests, and ctest runs the core's tests there. Checks too that the cache holds no trace
# of those packages, that no compile or link line of the build names them, and, as a control,
# that the full configuration stops under the same switches.
#
# Usage: tests/test_core_only.sh CMAKE SOURCE_DIR WORK CXX_COMPILER BUILD_TYPE NATIVE
# WORK keeps the core-only build from one run to the next, so that only what changed is compiled
# again; its configuration is made afresh (a new cache) every time.
set -euo pipefail
cmake=$1 src=$2 work=$3 cxx=$4 type=$5 native=$6
ctest="$(dirname "$cmake")/ctest"
packages=(MPI HDF5 METIS toml11 CLI11 fmt nlohmann_json)
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

disable=()
for p in "${packages[@]}"; do disable+=("-DCMAKE_DISABLE_FIND_PACKAGE_$p=ON"); done
build="$work/build"
mkdir -p "$build"
rm -f "$build/CMakeCache.txt"
rm -rf "$work/full"

# Control: the whole of bdem cannot be configured without these packages.
if "$cmake" -S "$src" -B "$work/full" -G "Unix Makefiles" "${disable[@]}" -DCMAKE_CXX_COMPILER="$cxx" \
  > "$work/full.log" 2>&1; then
  fail "the full configuration succeeded with ${packages[*]} disabled ($work/full.log)"
fi
grep -q "MPI" "$work/full.log" || { cat "$work/full.log"; fail "the full configuration did not stop at MPI"; }
echo "ok: the full configuration stops without MPI"

"$cmake" -S "$src" -B "$build" -G "Unix Makefiles" -DBDEM_CORE_ONLY=ON "${disable[@]}" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_BUILD_TYPE="$type" -DBDEM_NATIVE="$native" > "$work/configure.log" 2>&1 ||
  { cat "$work/configure.log"; fail "core-only configuration"; }
# What find_package of any of them leaves in the cache: <name>_DIR, MPI_C_COMPILER, HDF5_..., ...
if grep -iE "^($(IFS='|'; echo "${packages[*]}"))_" "$build/CMakeCache.txt"; then
  fail "the core-only cache has entries of ${packages[*]}"
fi
echo "ok: configured with -DBDEM_CORE_ONLY=ON, none of ${packages[*]} looked up"

"$cmake" --build "$build" -j 2 > "$work/build.log" 2>&1 || { tail -50 "$work/build.log"; fail "core-only build"; }
# Their include folders and libraries (Debian: /usr/lib/x86_64-linux-gnu/openmpi, /usr/include/hdf5, ...).
pattern='openmpi|mpich|-lmpi|hdf5|metis|toml|CLI11|fmt|nlohmann'
lines=("$build"/core/CMakeFiles/bdem_core.dir/flags.make "$build"/tests/core/CMakeFiles/bdem_core_tests.dir/flags.make
  "$build"/tests/core/CMakeFiles/bdem_core_tests.dir/link.txt)
for f in "${lines[@]}"; do
  [ -s "$f" ] || fail "$f missing"
  if grep -E "$pattern" "$f"; then fail "$f names one of ${packages[*]}"; fi
done
echo "ok: bdem_core and bdem_core_tests built; their compile and link lines name none of ${packages[*]}"

"$ctest" --test-dir "$build" -j 2 --output-on-failure --no-tests=error > "$work/ctest.log" 2>&1 ||
  { cat "$work/ctest.log"; fail "the core's tests in the core-only build"; }
tail -3 "$work/ctest.log"
echo "core-only build: all checks passed"
