#!/usr/bin/env bash
# Two-disk collision: error in the restitution coefficient and in the contact duration against the
# time-step factor, with the run time (benchmarks/README.md, results in RESULTS.md).
#
# Usage: benchmarks/run_collision.sh [--build DIR] [--work DIR] [--quick]
#   --build DIR  build folder (default build/release); needs benchmarks/bdem_collision
#   --work DIR   scenes, collision.csv and results.md go here (default /tmp/bdem-collision)
#   --quick      2 touch phases and a short timing (a smoke test, not a measurement)
#
# bdem_collision runs a head-on collision of two 4 mm disks (k_n = 2.1e8 N/m, 0.1 m/s each) for
# dt_factor 0.01 ... 0.9 and normal damping ratios 0, 0.1, 0.3 (clip_normal false and true), each
# at 8 phases of the first touch within a step, and compares the restitution coefficient and the
# contact duration with the closed forms of the linear spring-dashpot (see benchmarks/collision.cpp).
# WORK/results.md holds the table, the machine and the commit.
set -euo pipefail
# shellcheck source=lib.sh
. "$(dirname "$0")/lib.sh"
bench_init /tmp/bdem-collision 2,15
args=()
quick_preset() { args+=(--phases 2 --min-seconds 0.001); }
bench_parse --quick+quick_preset -- "$@"
exe="$build/benchmarks/bdem_collision"
bench_need "$exe"
mkdir -p "$work"
commit="$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"
if ! git -C "$root" diff --quiet HEAD 2>/dev/null; then commit="$commit (with local changes)"; fi
load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
start=$(date +%s%N)
table="$("$exe" --work "$work" "${args[@]}")"
elapsed_ms=$((($(date +%s%N) - start) / 1000000))
{
  echo "Commit $commit, $(date -u '+%Y-%m-%d %H:%M UTC')."
  echo "Machine: $(. /etc/os-release && echo "$PRETTY_NAME"), Linux $(uname -r), $(nproc) cores," \
    "$(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo);" \
    "load average before the run $load_before; the whole benchmark took $((elapsed_ms / 1000)).$(printf '%03d' $((elapsed_ms % 1000))) s."
  echo
  echo "$table"
} >"$work/results.md"
cat "$work/results.md"
echo
echo "run_collision.sh: every run in $work/collision.csv, this table in $work/results.md" >&2
