#!/usr/bin/env bash
# `tools/dev run` keeps an earlier run: when out/<scene> already holds one it stops before
# building, exits 2, names the ways on (--overwrite, --out, --resume), and leaves the folder as it
# was. Runs a copy of tools/dev in WORK, whose out/ is then WORK/out.
#   tests/test_dev_run.sh WORK
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
work="$1"
rm -rf "$work"
mkdir -p "$work/tools" "$work/out/default" "$work/out/mine"
cp "$src/tools/dev" "$work/tools/dev"
fail() { echo "FAIL: $*" >&2; exit 1; }

printf 'step,time\n0,0\n' > "$work/out/default/history.csv"
echo '{}' > "$work/out/mine/summary.json"
before="$(cd "$work/out" && find . -type f -exec cksum {} + | sort)"

expect_refusal() {  # SCENE-ARGS...: tools/dev run must refuse
  local status=0
  "$work/tools/dev" run "$@" > "$work/stdout" 2> "$work/stderr" || status=$?
  [ "$status" = 2 ] || { cat "$work/stderr"; fail "tools/dev run $*: exit $status, not 2"; }
  grep -q "already holds a run" "$work/stderr" || fail "tools/dev run $*: no reason given"
  grep -q -- "--overwrite" "$work/stderr" || fail "tools/dev run $*: does not name --overwrite"
  grep -q -- "--out DIR" "$work/stderr" || fail "tools/dev run $*: does not name --out"
  ! grep -q "Building\|Configuring" "$work/stdout" "$work/stderr" || fail "tools/dev run $*: built"
  echo "ok: tools/dev run $* refused: $(head -1 "$work/stderr")"
}
expect_refusal                                    # the default scene, out/default
expect_refusal scenes/mine.toml --set run.steps=1  # another scene, options passed on
grep -q -- "--overwrite --set run.steps=1" "$work/stderr" || fail "the suggested command drops the options"

after="$(cd "$work/out" && find . -type f -exec cksum {} + | sort)"
[ "$before" = "$after" ] || fail "an earlier run was changed"
echo "ok: the earlier runs are untouched"
