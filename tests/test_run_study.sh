#!/usr/bin/env bash
# tools/run_study.sh on a miniature programme: six variants of tests/scenes/ucm_biaxial.toml in
# three preparations. Seed 11: a (as is), b (another R_t), c (another confining stress, with
# snapshots) share the generation and the consolidation; seed 12: d and e (another confining
# stress) share the bond stage as well; seed 13: f alone. Run from their beginnings
# (--from-start, one rank each, two at a time) and through the shared preparations (two ranks,
# one run at a time, mpirun a stand-in that logs its arguments), every output is byte-identical.
# Checks also that each preparation ran once, to the end of the last stage its group shares, that
# each started run holds its preparation's stage rows, that a second call runs nothing, and that
# a run stopped midway continues as it was begun: one started from its preparation (that
# preparation's folder gone), one begun from its beginning (the shared path then runs no
# preparation), and one removed, started again from its finished preparation.
# Usage: test_run_study.sh BDEM MPIEXEC WORKDIR
set -euo pipefail
shopt -s nullglob
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
bdem=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
mpiexec=$(command -v "$2") || fail "no MPI launcher $2"
work=$3
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
scene="$here/scenes/ucm_biaxial.toml"
study=(env BDEM="$bdem" "$root/tools/run_study.sh")
outputs="history.csv stages.csv specimen.csv breakage.csv final.csv particles.csv"

rm -rf "$work"
mkdir -p "$work/scenes" "$work/bin"
cd "$work"

# The variants, made from the test scene so that they follow it.
for line in '^seed = 11$' '^Rt = 5e3$' '^pressures = \[100e3\]$' '^confining = 100e3$' '^final_state = true$'; do
  grep -q "$line" "$scene" || fail "$scene has no line '$line'; update this test"
done
low=(-e 's/^pressures = \[100e3\]$/pressures = [50e3]/' -e 's/^confining = 100e3$/confining = 50e3/')
cp "$scene" scenes/a.toml
sed 's/^Rt = 5e3$/Rt = 8e3/' "$scene" >scenes/b.toml
sed "${low[@]}" -e 's/^final_state = true$/final_state = true\nsnapshot_strains = [0.02]/' "$scene" >scenes/c.toml
sed 's/^seed = 11$/seed = 12/' "$scene" >scenes/d.toml
sed "${low[@]}" -e 's/^seed = 11$/seed = 12/' "$scene" >scenes/e.toml
sed 's/^seed = 11$/seed = 13/' "$scene" >scenes/f.toml
printf '#!/bin/sh\necho "mpirun $*" >>"%s/mpirun.log"\nexec "%s" "$@"\n' "$work" "$mpiexec" >bin/mpirun
chmod +x bin/mpirun
shared=(env PATH="$work/bin:$PATH" "${study[@]}" --scenes scenes --no-figures)

same() { # same REF DIR NAME: every output of DIR/NAME byte-identical to REF/NAME's, and its snapshots
  local f
  for f in $outputs; do
    [ -e "$1/$3/$f" ] || [ -e "$2/$3/$f" ] || continue
    cmp -s "$1/$3/$f" "$2/$3/$f" || fail "$2/$3/$f differs from $1/$3/$f"
  done
  [ -d "$1/$3/snapshots" ] || [ -d "$2/$3/snapshots" ] || return 0
  [ "$(ls "$1/$3/snapshots")" = "$(ls "$2/$3/snapshots")" ] || fail "$2/$3/snapshots holds other files than $1/$3/snapshots"
  for f in "$1/$3"/snapshots/*.xdmf; do
    cmp -s "$f" "$2/$3/snapshots/${f##*/}" || fail "$2/$3/snapshots/${f##*/} differs from $f"
  done
  for f in "$1/$3"/snapshots/*.h5; do # the same bytes in every dataset; the attribute ranks differs
    /usr/bin/python3 "$root/tools/compare_h5.py" "$f" "$2/$3/snapshots/${f##*/}" --ignore-attr ranks >/dev/null ||
      fail "$2/$3/snapshots/${f##*/} differs from $f"
  done
}
start_of() { # start_of DIR: the [start] of DIR's scene.resolved.toml, "from after" (empty: none)
  /usr/bin/python3 -c 'import sys, tomllib
s = tomllib.load(open(sys.argv[1], "rb")).get("start")
print(s["from"], s["after"]) if s else print()' "$1/scene.resolved.toml"
}
lines() { wc -l <"$1"; }

# From their beginnings.
"${study[@]}" --scenes scenes --from-start --no-figures ref 1 2 >ref.txt
preps=(ref/prep_*)
[ "${#preps[@]}" = 0 ] || fail "--from-start ran a preparation: ${preps[*]}"
for s in a b c d e f; do
  [ -f "ref/$s/summary.json" ] || fail "--from-start: $s did not finish"
  [ -z "$(start_of "ref/$s")" ] || fail "--from-start: $s was started from $(start_of "ref/$s")"
done
[ "$(lines ref/times.txt)" = 6 ] || fail "--from-start: ref/times.txt: $(cat ref/times.txt)"
snaps=(ref/c/snapshots/snap_*.h5)
[ "${#snaps[@]}" -gt 0 ] || fail "c wrote no snapshot"
echo "from their beginnings: 6 runs"

# Through the shared preparations.
"${shared[@]}" sh 2 1 >sh.txt
preps=(sh/prep_*/)
[ "${#preps[@]}" = 2 ] || fail "expected 2 preparations, found: ${preps[*]}"
declare -A group=([a]=e30_s11 [b]=e30_s11 [c]=e30_s11 [d]=e30_s12 [e]=e30_s12)
declare -A after=([e30_s11]=consolidate [e30_s12]=bond)
for g in e30_s11 e30_s12; do
  [ -f "sh/prep_$g/summary.json" ] || fail "prep_$g did not finish"
  rows=$(tail -n +2 "sh/prep_$g/stages.csv" | cut -d, -f2 | paste -sd' ')
  want=$([ "$g" = e30_s11 ] && echo consolidate || echo "consolidate bond")
  [ "$rows" = "$want" ] || fail "prep_$g ran the stages '$rows', expected '$want'"
  [ "$(grep -c "^prep_$g " sh/times.txt)" = 1 ] || fail "prep_$g ran $(grep -c "^prep_$g " sh/times.txt) times"
done
for s in a b c d e f; do
  same ref sh "$s"
  if [ "$s" = f ]; then
    [ -z "$(start_of sh/f)" ] || fail "f, alone in its preparation, was started from $(start_of sh/f)"
    continue
  fi
  g=${group[$s]}
  [ "$(start_of "sh/$s")" = "$work/sh/prep_$g ${after[$g]}" ] ||
    fail "$s: [start] '$(start_of "sh/$s")', expected '$work/sh/prep_$g ${after[$g]}'"
  n=$(lines "sh/prep_$g/stages.csv")
  head -n "$n" "sh/$s/stages.csv" | cmp -s - "sh/prep_$g/stages.csv" || fail "$s's stages.csv does not begin with prep_$g's"
  [ "$(lines "sh/$s/stages.csv")" = 5 ] || fail "$s's stages.csv: $(cat "sh/$s/stages.csv")"
  cmp -s "sh/$s/specimen.csv" "sh/prep_$g/specimen.csv" || fail "$s's specimen.csv is not prep_$g's"
done
[ "$(lines sh/times.txt)" = 8 ] || fail "sh/times.txt: $(cat sh/times.txt)"
[ "$(grep -c '^mpirun -n 2 ' mpirun.log)" = 8 ] || fail "expected 8 runs on 2 ranks: $(cat mpirun.log)"
echo "shared: 2 preparations (to the end of consolidate, and of bond), 6 runs, every output as from the beginning"

# Called again: nothing runs.
cp sh/times.txt times_before.txt
for g in e30_s11 e30_s12; do cp "sh/prep_$g/summary.json" "prep_$g.json"; done
"${shared[@]}" sh 2 1 >again.txt
cmp -s sh/times.txt times_before.txt || fail "a second call ran: $(diff times_before.txt sh/times.txt)"
[ "$(grep -c '^done already: [a-f]$' again.txt)" = 6 ] || fail "a second call: $(cat again.txt)"
for g in e30_s11 e30_s12; do cmp -s "sh/prep_$g/summary.json" "prep_$g.json" || fail "prep_$g ran again"; done

# Stopped midway (the newest checkpoint and summary.json gone: continued from the end of the
# isotropic stage): b, started from its preparation, whose folder is gone, continues so.
stop() { # stop DIR: as if stopped before the end of its last stage
  local ck=("$1"/checkpoints/ckpt_*.h5)
  [ "${#ck[@]}" -ge 2 ] || fail "$1 has ${#ck[@]} checkpoint(s), expected 2"
  rm "$1/summary.json" "${ck[-1]}"
}
stop sh/b
rm -r sh/prep_e30_s11
"${shared[@]}" sh 2 1 >b.txt
grep -q '^continuing b$' b.txt || fail "b not continued: $(cat b.txt)"
[ ! -e sh/prep_e30_s11 ] || fail "the preparation of a, b, c ran again, with none of them to start"
[ "$(tail -n +9 sh/times.txt | cut -d' ' -f1)" = b ] || fail "more than b ran: $(cat sh/times.txt)"
same ref sh b
# a, begun from its beginning, continues so on the shared path, which runs no preparation.
cp -r ref ref_copy
stop ref/a
"${shared[@]}" ref 1 1 >a.txt
grep -q '^continuing a$' a.txt || fail "a not continued: $(cat a.txt)"
preps=(ref/prep_*/)
[ "${#preps[@]}" = 0 ] || fail "a preparation ran with no scene to start: ${preps[*]}"
[ -z "$(start_of ref/a)" ] || fail "a, begun from its beginning, continued from $(start_of ref/a)"
same ref_copy ref a
# e, gone, starts again from its finished preparation, which does not run again.
rm -r sh/e
"${shared[@]}" sh 2 1 >e.txt
grep -q "^running e (from prep_e30_s12, after 'bond')$" e.txt || fail "e not started from prep_e30_s12: $(cat e.txt)"
cmp -s sh/prep_e30_s12/summary.json prep_e30_s12.json || fail "prep_e30_s12 ran again"
[ "$(tail -n +10 sh/times.txt | cut -d' ' -f1)" = e ] || fail "more than e ran: $(cat sh/times.txt)"
same ref sh e
echo "continued as begun (from a preparation whose folder is gone, and from the beginning); restarted from a finished preparation"
echo PASS
