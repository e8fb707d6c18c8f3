#!/usr/bin/env bash
# The order in which benchmarks/RESULTS.md's "Strengths against the numerics" runs were made:
# the first specimen's rates and damping, then the other specimens at the chosen rate, then the
# study's programme, then the rest. Every step is benchmarks/run_quasistatic.py, which skips
# finished runs and continues stopped ones, so this script can be started again at any time.
# Usage: benchmarks/run_quasistatic_plan.sh BDEM WORK [JOBS]
set -euo pipefail
bdem=$1
work=$2
jobs=${3:-2}
q() { /usr/bin/python3 "$(dirname "$0")/run_quasistatic.py" --bdem "$bdem" --work "$work" --jobs "$jobs" "$@"; }
q --seeds 1 --rt 0,20 --only I=1e-3,I=3e-4,I=1e-4,I=3e-5
q --seeds 1 --rt 0,20 --only alpha=0.3
q --seeds 1,2,4 --rt 0,20 --only I=3e-5
q --seeds 1,2,4 --programme 3e-5
q --seeds 1,2,4 --rt 0,20 --only I=1e-3,I=3e-4,I=1e-4
q --seeds 1 --rt 0,20 --only frame=absolute,I=1.5e-5,alpha=0.3@1e-4,alpha=0.1@1e-4
