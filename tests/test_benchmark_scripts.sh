#!/usr/bin/env bash
# The benchmark scripts' shared preamble (benchmarks/lib.sh), without running a benchmark: every
# benchmarks/run_*.sh prints its header comment with --help and exits 0, and exits 2 naming itself
# on an unknown argument and on --work without its value.
# Usage: tests/test_benchmark_scripts.sh SOURCE_DIR
set -euo pipefail
src=$1
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
n=0
for s in "$src"/benchmarks/run_*.sh; do
  name=$(basename "$s")
  # shellcheck disable=SC2016  # the line as written in the script
  grep -q '^\. "$(dirname "$0")/lib.sh"$' "$s" || fail "$name does not source lib.sh"
  out=$(bash "$s" --help) || fail "$name --help: exit $?"
  [ "$out" = "$(sed -n "$(sed -nE 's/^bench_init [^ ]+ ([0-9]+,[0-9]+)$/\1/p' "$s")p" "$s")" ] || fail "$name --help: not its header"
  case "$out" in "# "*) ;; *) fail "$name --help printed: $out" ;; esac
  for args in "--no-such-option" "--work"; do
    rc=0
    err=$(bash "$s" $args 2>&1 >/dev/null) || rc=$?
    [ "$rc" = 2 ] || fail "$name $args: exit $rc, not 2"
    case "$err" in "$name: "*) ;; *) fail "$name $args: the message does not name the script: $err" ;; esac
  done
  n=$((n + 1))
done
[ "$n" -ge 10 ] || fail "only $n benchmark scripts found"
echo "benchmark scripts: $n scripts print their header with --help and refuse bad arguments"
