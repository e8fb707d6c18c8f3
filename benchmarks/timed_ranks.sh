# shellcheck shell=bash
# Sourced by the benchmark scripts.
#
# timed_ranks NP PREFIX OUT ERR CMD...: runs CMD on NP ranks (1: directly, more through mpirun),
# stdout to OUT and stderr to ERR, each rank under /usr/bin/time writing "wall_seconds
# peak_rss_kib" into PREFIX.RANK.
timed_ranks() {
  local np=$1 prefix=$2 out=$3 err=$4
  shift 4
  if (( np == 1 )); then
    /usr/bin/time -f "%e %M" -o "$prefix.0" "$@" >"$out" 2>"$err"
  else
    mpirun -np "$np" sh -c 'exec /usr/bin/time -f "%e %M" -o "$0.${OMPI_COMM_WORLD_RANK:-${PMI_RANK:-0}}" "$@"' \
      "$prefix" "$@" >"$out" 2>"$err"
  fi
}
