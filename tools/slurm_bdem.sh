#!/usr/bin/env bash
# A Slurm batch job that runs a bdem scene to its end over as many jobs as it takes.
#
#   sbatch tools/slurm_bdem.sh SCENE [OUT] [bdem run options...]
#   sbatch --array=0-21 tools/slurm_bdem.sh --scenes scenes/study [OUT_ROOT] [bdem run options...]
#
# The first form runs SCENE into OUT (default out/<scene name>). The second is a job array: task
# K runs the K-th scene of a list (a folder's *.toml in name order, or a file naming one scene a
# line) into OUT_ROOT/<scene name> (default out/): one command submits the whole study, one task
# per scene, each requeued on its own.
#
# Every job calls `srun bdem run SCENE --out OUT --resume-or-start`: the first starts the run, a
# later one continues it from its newest checkpoint, and one submitted after the run finished
# does nothing (exit 0). Slurm sends SIGTERM 300 s before the time limit (--signal below); bdem
# then writes a checkpoint at its next step and exits with code 75, and this script requeues the
# job, which continues the run from that checkpoint. Exit codes as bdem's: 0 done, 2 bad input,
# 3 a numerical check, 4 a stage that did not reach equilibrium (none of these is requeued),
# 75 stopped with a checkpoint (requeued).
#
# Set the resources for the run below, or override them on the sbatch command line. A run
# checkpoints every hour of wall time as well (scene key checkpoint.seconds), so that a job
# killed without warning (a node failure) loses at most an hour.
#
# Environment:
#   BDEM             the bdem binary (default: build/release/drivers/bdem of this repository or of
#                    the folder the job was submitted from, else bdem on the PATH)
#   BDEM_LAUNCH      the command that starts the ranks (default: srun); "" runs bdem directly
#   BDEM_REQUEUE     0: do not requeue after exit code 75 (default 1)
#   BDEM_REQUEUE_CMD the command that requeues the job (default: scontrol requeue)
#
#SBATCH --job-name=bdem
#SBATCH --ntasks=4
#SBATCH --time=24:00:00
#SBATCH --signal=B:TERM@300
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=bdem-%x-%j.out
#
# --signal=B:TERM@300 signals this script only; it passes the signal on to srun, which passes it
# on to every rank. (--signal=TERM@300, without B:, would signal the ranks directly, and this
# script would only see their exit codes: that works as well.) --requeue lets `scontrol requeue`
# put the job back in the queue; --open-mode=append keeps the output of every segment in one file.
set -uo pipefail

# Under sbatch this script runs from a copy in Slurm's spool folder: bdem is looked for next to
# the script, then in the folder the job was submitted from, then on the PATH.
bdem="${BDEM:-}"
if [ -z "$bdem" ]; then
  for c in "$(dirname "${BASH_SOURCE[0]}")/../build/release/drivers/bdem" \
    "${SLURM_SUBMIT_DIR:-.}/build/release/drivers/bdem" "$(command -v bdem || true)"; do
    if [ -n "$c" ] && [ -x "$c" ]; then
      bdem=$c
      break
    fi
  done
fi
[ -n "$bdem" ] || {
  echo "slurm_bdem.sh: no bdem binary found (set BDEM)" >&2
  exit 2
}
launch="${BDEM_LAUNCH-srun}"
requeue="${BDEM_REQUEUE:-1}"
requeue_cmd="${BDEM_REQUEUE_CMD:-scontrol requeue}"

usage() {
  sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
[ $# -ge 1 ] || usage

if [ "$1" = "--scenes" ]; then
  # Job array: the task's scene of the list.
  [ $# -ge 2 ] || usage
  list=$2
  shift 2
  root=out
  if [ $# -ge 1 ] && [ "${1#-}" = "$1" ]; then
    root=$1
    shift
  fi
  scenes=()
  if [ -d "$list" ]; then
    for f in "$list"/*.toml; do [ -e "$f" ] && scenes+=("$f"); done
  elif [ -f "$list" ]; then
    while read -r line; do [ -n "$line" ] && [ "${line#\#}" = "$line" ] && scenes+=("$line"); done <"$list"
  fi
  [ ${#scenes[@]} -gt 0 ] || {
    echo "slurm_bdem.sh: --scenes $list: no scene (a folder of *.toml, or a file naming one scene a line)" >&2
    exit 2
  }
  task="${SLURM_ARRAY_TASK_ID:-0}"
  if [ "$task" -ge "${#scenes[@]}" ]; then
    echo "slurm_bdem.sh: array task $task, but $list holds ${#scenes[@]} scene(s) (--array=0-$((${#scenes[@]} - 1)))" >&2
    exit 2
  fi
  scene="${scenes[$task]}"
  name="$(basename "${scene%.toml}")"
  out="$root/$name"
else
  scene=$1
  shift
  name="$(basename "${scene%.toml}")"
  out="out/$name"
  if [ $# -ge 1 ] && [ "${1#-}" = "$1" ]; then
    out=$1
    shift
  fi
fi

echo "slurm_bdem.sh: $(date '+%F %T') job ${SLURM_JOB_ID:-none}${SLURM_ARRAY_TASK_ID:+ task $SLURM_ARRAY_TASK_ID}: $scene into $out"

# bdem runs in the background so that this shell can pass on the SIGTERM it receives.
cmd=("$bdem" run "$scene" --out "$out" --resume-or-start "$@")
# shellcheck disable=SC2086  # the launcher is a command with its options
if [ -n "$launch" ]; then $launch "${cmd[@]}" & else "${cmd[@]}" & fi
pid=$!
trap 'kill -TERM "$pid" 2>/dev/null' TERM INT
# `wait` returns early when a trapped signal arrives: wait again until bdem has exited.
while :; do
  wait "$pid"
  code=$?
  kill -0 "$pid" 2>/dev/null || break
done
trap - TERM INT

case "$code" in
  0) echo "slurm_bdem.sh: $scene: done" ;;
  75)
    if [ "$requeue" = 1 ] && [ -n "${SLURM_JOB_ID:-}" ]; then
      echo "slurm_bdem.sh: $scene: stopped with a checkpoint; requeueing job $SLURM_JOB_ID"
      # shellcheck disable=SC2086
      $requeue_cmd "$SLURM_JOB_ID"
    else
      echo "slurm_bdem.sh: $scene: stopped with a checkpoint; submit the job again to continue"
    fi
    ;;
  *) echo "slurm_bdem.sh: $scene: bdem exited with code $code (not requeued)" >&2 ;;
esac
exit "$code"
