#!/usr/bin/env bash
# The order in which benchmarks/RESULTS.md's "Strengths against the numerics" runs are made: the
# first specimen's rates and damping, the other specimens at the chosen rate, their faster rates,
# half the chosen rate, the damping on every specimen, the rest, and the study's programme at the
# chosen rate.
#
# Usage: benchmarks/run_quasistatic_plan.sh [options]
#   --build DIR    build folder (default build/release); runs its drivers/bdem
#   --bdem BIN     the bdem to run instead (a copy, so that a rebuild does not change it mid-way)
#   --work DIR     where the runs go (default /tmp/bdem-quasistatic)
#   --jobs N       runs at a time (default 2)
#
# Every step is benchmarks/run_quasistatic.py, which skips finished runs and continues stopped
# ones from their checkpoints, so this script can be started again at any time; its tables
# (run_quasistatic.py --table, --programme 3e-5 --table) read what has finished.
set -euo pipefail
# shellcheck source=lib.sh
. "$(dirname "$0")/lib.sh"
bench_init /tmp/bdem-quasistatic 2,14
bdem=""
jobs=2
bench_parse --bdem=bdem --jobs=jobs -- "$@"
[ -n "$bdem" ] || bdem="$build/drivers/bdem"
[ -x "$bdem" ] || bench_usage_error "$bdem is not an executable (build first, or give --bdem)"
q() { /usr/bin/python3 "$root/benchmarks/run_quasistatic.py" --bdem "$bdem" --work "$work" --jobs "$jobs" "$@"; }
q --seeds 1 --rt 0,20 --only I=1e-3,I=3e-4,I=1e-4,I=3e-5
q --seeds 1 --rt 0,20 --only alpha=0.3
# The third specimen's preparation first: seeds 3 and 4 jam in generation at the study scenes'
# preparation friction (docs/results.md), so the ensemble is seeds 1, 2 and 5.
q --seeds 5,2 --rt 0,20 --only I=3e-5
q --seeds 1,2,5 --rt 0,20 --only I=1e-4,I=3e-4,I=1e-3
q --seeds 1 --rt 0,20 --only I=1.5e-5
q --seeds 1,2,5 --rt 0,20 --only alpha=0.3
q --seeds 1 --rt 0,20 --only frame=absolute,alpha=0.3@1e-4,alpha=0.1@1e-4
q --seeds 1,2,5 --programme 3e-5
