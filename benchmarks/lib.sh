# shellcheck shell=bash
# shellcheck disable=SC2034  # root, build and work are the variables of the scripts that source this
# The preamble of the benchmark scripts (sourced first, after `set -euo pipefail`):
#
#   . "$(dirname "$0")/lib.sh"
#   bench_init WORK HELP         sets root (the source tree), build (default ROOT/build/release)
#                                and work (default WORK); HELP is the sed line range of the
#                                script's header comment that --help prints, e.g. 2,12
#   bench_parse SPEC... -- "$@"  reads the command line: --build DIR (made absolute), --work DIR,
#                                -h/--help, and the script's own options, each SPEC one of
#                                  --name=VAR        takes a value into the variable VAR
#                                  --name=FUNC()     takes a value and calls FUNC VALUE OPTION
#                                  --name+VAR=VALUE  a flag that sets VAR to VALUE
#                                  --name+FUNC       a flag that calls FUNC
#                                where a name ending in * stands for a family (--steps-*); an
#                                unknown argument, or an option without its value, stops the
#                                script with exit code 2
#   bench_mpi_env                Open MPI settings for runs on a small machine: more ranks than
#                                cores, shared memory and self transports only, and as root
#   bench_need PROGRAM...        stops with exit code 2 unless every PROGRAM is built
#   bench_need_time              stops with exit code 2 without /usr/bin/time
#
# Every message names the script ($bench_name).

bench_init() {
  bench_name=$(basename "$0")
  root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  build="$root/build/release"
  work=$1
  bench_help=$2
}

bench_parse() {
  local _bench_specs=() _bench_spec _bench_name _bench_sep _bench_target _bench_found
  while [[ $# -gt 0 && $1 != -- ]]; do
    _bench_specs+=("$1")
    shift
  done
  shift
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --build) [[ $# -ge 2 ]] || bench_usage_error "$1 needs a value"; build="$(cd "$2" && pwd)"; shift 2; continue ;;
      --work) [[ $# -ge 2 ]] || bench_usage_error "$1 needs a value"; work="$2"; shift 2; continue ;;
      -h | --help) sed -n "${bench_help}p" "$0"; exit 0 ;;
    esac
    _bench_found=0
    for _bench_spec in "${_bench_specs[@]}"; do
      _bench_name=${_bench_spec%%[=+]*}
      _bench_sep=${_bench_spec:${#_bench_name}:1}
      _bench_target=${_bench_spec:${#_bench_name}+1}
      # shellcheck disable=SC2053  # the name may be a pattern
      [[ $1 == $_bench_name ]] || continue
      _bench_found=1
      if [[ $_bench_sep == = ]]; then
        [[ $# -ge 2 ]] || bench_usage_error "$1 needs a value"
        if [[ $_bench_target == *"()" ]]; then
          "${_bench_target%"()"}" "$2" "$1"
        else
          printf -v "$_bench_target" '%s' "$2"
        fi
        shift 2
      else
        if [[ $_bench_target == *=* ]]; then
          printf -v "${_bench_target%%=*}" '%s' "${_bench_target#*=}"
        else
          "$_bench_target"
        fi
        shift
      fi
      break
    done
    ((_bench_found)) || bench_usage_error "unknown argument $1"
  done
}

bench_usage_error() {
  echo "$bench_name: $1" >&2
  exit 2
}

bench_mpi_env() {
  export OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_pml=ob1 OMPI_MCA_btl=self,vader
  if [ "$(id -u)" = 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
}

bench_need() {
  local exe
  for exe in "$@"; do
    [[ -x "$exe" ]] || { echo "$bench_name: $exe not built (cmake --build $build)" >&2; exit 2; }
  done
}

bench_need_time() {
  [[ -x /usr/bin/time ]] || { echo "$bench_name: needs /usr/bin/time (apt-get install time)" >&2; exit 2; }
}
