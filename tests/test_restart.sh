#!/usr/bin/env bash
# Checkpoints and restart through the command line, on the miniature study programme
# (tests/scenes/ucm_biaxial.toml: specimen, consolidation, bonding, isotropic, biaxial with bond
# breakage). A continued run must give byte-identical outputs to the uninterrupted one.
#
# Usage: test_restart.sh BDEM MPIEXEC WORKDIR MODE
#   ranks      reference on 1 rank with a checkpoint every 500 steps (and one without checkpoints,
#              which must give the same outputs); then continue from a checkpoint in the biaxial
#              stage with bonds breaking, for 1->1, 2->2, 1->2, 2->3 and 4->1 ranks; a bonded chain
#              1->4 ranks; disks on frictional walls (tests/scenes/rough_walls.toml) 1->3 ranks
#   signals    SIGTERM: a checkpoint and exit code 75, then --resume; kill -9 at random moments
#              (checkpoints every 100 steps, so that some kills land in a write), resumed until done
#   refusals   a truncated file, a flipped byte, another schema version, another scene, and a
#              changed output setting without --force: each refused with its message
#   snapshots  HDF5 snapshots and XDMF on 1 and 2 ranks: tools/check_snapshots.py passes, the two
#              runs' snapshots hold the same bytes, and a continued run rewrites the index
#   start      [start]: the programme continued from a run of its preparation alone (1 and 2 ranks
#              each way) gives the uninterrupted run's outputs; other preparations refused
#   batch      --resume-or-start: a run stopped by SIGTERM is continued, a finished one left alone,
#              one stopped before its first checkpoint started over, another scene's refused; and
#              tools/slurm_bdem.sh with stand-ins for srun and scontrol: stopped, requeued, resumed
set -euo pipefail
bdem=$1
mpiexec=$2
work=$3
mode=$4
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
scene="$here/scenes/ucm_biaxial.toml"
py=/usr/bin/python3
outputs="history.csv breakage.csv particles.csv stages.csv final.csv specimen.csv"

rm -rf "$work"
mkdir -p "$work"
cd "$work"

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
run1() { "$bdem" run "$scene" -q "$@"; }
runp() {
  local np=$1
  shift
  "$mpiexec" -n "$np" "$bdem" run "$scene" -q "$@"
}
same() {  # same REF DIR: every output byte-identical
  for f in $outputs; do
    cmp -s "$1/$f" "$2/$f" || fail "$2/$f differs from $1/$f"
  done
}
ck() { printf '%s/checkpoints/ckpt_%010d.h5' "$1" "$2"; }

case "$mode" in
ranks)
  every=(--set checkpoint.every=500 --set checkpoint.keep=1000)
  run1 --out plain
  run1 --out ref "${every[@]}"
  same plain ref # writing checkpoints changes nothing
  # A checkpoint in the biaxial stage with bonds breaking before and after it.
  biax_start=$(awk -F, '$2 == "isotropic" {print $14}' ref/stages.csv)
  steps=$(tail -n +2 ref/breakage.csv | cut -d, -f1 | sort -n)
  [ -n "$steps" ] || fail "no bond broke in the reference run"
  median=$(echo "$steps" | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}')
  at=$((median / 500 * 500))
  [ "$at" -gt "$biax_start" ] || fail "no checkpoint between the biaxial start ($biax_start) and the median breakage ($median)"
  before=$(echo "$steps" | awk -v s="$at" '$1 <= s' | wc -l)
  after=$(echo "$steps" | awk -v s="$at" '$1 > s' | wc -l)
  [ "$before" -gt 0 ] && [ "$after" -gt 0 ] || fail "breakage not in progress at step $at ($before before, $after after)"
  echo "continuing from step $at: $before bonds broken before it, $after after"
  runp 2 --out ref2 "${every[@]}"
  same ref ref2
  runp 4 --out ref4 "${every[@]}"
  same ref ref4
  for case in "1 1 ref" "2 2 ref2" "1 2 ref" "2 3 ref2" "4 1 ref4"; do
    read -r from to src <<<"$case"
    dir="c${from}to${to}"
    cp -r "$src" "$dir"
    if [ "$to" = 1 ]; then run1 --restart "$(ck "$dir" "$at")" "${every[@]}"; else runp "$to" --restart "$(ck "$dir" "$at")" "${every[@]}"; fi
    same ref "$dir"
    echo "restart $from -> $to ranks: outputs identical"
  done
  # The short form: the newest checkpoint of the folder (the end of the last stage).
  cp -r ref resumed
  run1 --out resumed --resume "${every[@]}"
  same ref resumed
  # A small specimen on 4 ranks, re-partitioned at the first rebuild of the continued run, with
  # pair traces; and a continuation from the end of its last stage, whose only output is the
  # last trace row (its forces come from the checkpoint).
  chain="$work/chain.toml"
  sed 's/^steps = 12000/# steps in the stage below/' "$here/scenes/bonded_chain.toml" >"$chain"
  printf '\n[[stages]]\nkind = "run"\nsteps = 12345\n' >>"$chain"
  c_every=(--set checkpoint.every=1000 --set checkpoint.keep=1000)
  "$bdem" run "$chain" -q --out chain "${c_every[@]}"
  cp -r chain chain4
  "$mpiexec" -n 4 "$bdem" run "$chain" -q --restart "$(ck chain4 8000)" "${c_every[@]}"
  for f in history.csv breakage.csv particles.csv pairs.csv final.csv; do
    cmp -s "chain/$f" "chain4/$f" || fail "chain 1 -> 4 ranks: $f differs"
  done
  cp -r chain chain_end
  "$bdem" run "$chain" -q --out chain_end --resume "${c_every[@]}"
  for f in history.csv breakage.csv particles.csv pairs.csv final.csv; do
    cmp -s "chain/$f" "chain_end/$f" || fail "chain resumed at its end: $f differs"
  done
  echo "bonded chain: 1 -> 4 ranks (re-partitioned) and a resume at the end: outputs identical"
  # Frictional walls: the disks' wall contacts (their slots and shear displacements) continue
  # through a checkpoint taken while they roll and rest on the rough floor, 1 -> 3 ranks.
  rough="$here/scenes/rough_walls.toml"
  r_every=(--set checkpoint.every=5000 --set checkpoint.keep=1000)
  "$bdem" run "$rough" -q --out rough "${r_every[@]}"
  held=$("$py" -c "import h5py, sys; f = h5py.File(sys.argv[1], 'r'); print(int((f['particles/wall_a'][:] > 0).sum() + (f['particles/wall_b'][:] > 0).sum()))" "$(ck rough 15000)")
  [ "$held" -gt 5 ] || fail "the rough_walls checkpoint at step 15000 holds $held wall contacts, expected more than 5"
  cp -r rough rough3
  "$mpiexec" -n 3 "$bdem" run "$rough" -q --restart "$(ck rough3 15000)" "${r_every[@]}"
  for f in history.csv particles.csv; do
    cmp -s "rough/$f" "rough3/$f" || fail "rough walls 1 -> 3 ranks: $f differs"
  done
  echo "rough walls: $held wall contacts through a checkpoint, 1 -> 3 ranks: outputs identical"
  # Rolling resistance: the rolling springs' rotations through a checkpoint taken in the stage
  # that has it (tests/scenes/rolling_heap.toml), 1 -> 2 ranks, and from the next stage, which
  # has none, 2 -> 1.
  heap="$here/scenes/rolling_heap.toml"
  "$bdem" run "$heap" -q --out heap "${r_every[@]}"
  rolled=$("$py" -c "import h5py, sys; f = h5py.File(sys.argv[1], 'r'); print(int((f['contacts/state'][:, 1] != 0).sum()))" "$(ck heap 15000)")
  [ "$rolled" -gt 5 ] || fail "the rolling_heap checkpoint at step 15000 holds $rolled rolling rotations, expected more than 5"
  cp -r heap heap2
  "$mpiexec" -n 2 "$bdem" run "$heap" -q --restart "$(ck heap2 15000)" "${r_every[@]}"
  "$mpiexec" -n 2 "$bdem" run "$heap" -q --out heap2b "${r_every[@]}"
  "$bdem" run "$heap" -q --restart "$(ck heap2b 25000)" "${r_every[@]}"
  for f in history.csv particles.csv final.csv stages.csv; do
    cmp -s "heap/$f" "heap2/$f" || fail "rolling heap 1 -> 2 ranks: $f differs"
    cmp -s "heap/$f" "heap2b/$f" || fail "rolling heap 2 -> 1 ranks: $f differs"
  done
  echo "rolling heap: $rolled rolling rotations through a checkpoint, 1 -> 2 and 2 -> 1 ranks: outputs identical"
  ;;
signals)
  run1 --out ref
  # term_run WHAT ARGS...: starts the binary itself (so that the signal reaches it), waits until
  # history.csv has more than 10 rows and fewer than the earlier run's in the folder (if any),
  # sends SIGTERM, and expects a checkpoint and exit code 75; then resumes.
  term_run() {
    local what=$1 old_rows=1000000000 rows code=0
    shift
    [ -f term/history.csv ] && old_rows=$(wc -l <term/history.csv)
    "$bdem" run "$scene" -q --out term "$@" &
    local pid=$!
    for _ in $(seq 400); do
      rows=$(wc -l <term/history.csv 2>/dev/null || echo 0)
      [ "$rows" -lt "$old_rows" ] && [ "$rows" -gt 10 ] && break
      sleep 0.05
    done
    kill -TERM "$pid"
    wait "$pid" || code=$?
    [ "$code" = 75 ] || fail "SIGTERM ($what): exit code $code, expected 75"
    ls term/checkpoints/ckpt_*.h5 >/dev/null || fail "SIGTERM ($what): no checkpoint written"
    run1 --out term --resume
    same ref term
    echo "SIGTERM ($what): checkpoint, exit 75, resumed to identical outputs"
  }
  term_run "new run"
  # SIGTERM during the specimen generation (a larger specimen, so that it lasts): exit 75 with a
  # message naming where it stopped, before the generation ends, and nothing written that
  # --resume could take. Undercompaction (every rank alone) and radius expansion (the decomposed
  # generation: the ranks stop together).
  gen_term() {  # NAME SCENE COUNT WHERE (a grep pattern of the place in the message)
    local name=$1 what=$2 where=$4
    "$bdem" run "$what" -q --out "$name" --set specimen.count="$3" 2>"$name.err" &
    pid=$!
    sleep 1
    kill -TERM "$pid"
    code=0
    wait "$pid" || code=$?
    [ "$code" = 75 ] || fail "SIGTERM in the generation ($name): exit code $code, expected 75 ($(cat "$name.err"))"
    grep -q "during the specimen generation ($where)" "$name.err" ||
      fail "SIGTERM in the generation ($name): no message naming where it stopped: $(cat "$name.err")"
    [ ! -e "$name/specimen.csv" ] || fail "SIGTERM in the generation ($name): the generation ran to its end first"
    ls "$name"/checkpoints/ckpt_*.h5 >/dev/null 2>&1 && fail "SIGTERM in the generation ($name): a checkpoint was written"
    echo "SIGTERM in the generation ($name): exit 75 at $(grep -o "$where" "$name.err")"
  }
  gen_term gen "$scene" 4000 "layer [0-9]* of [0-9]*, generation step [0-9]*"
  gen_term genx "$here/scenes/expansion_biaxial.toml" 40000 "radius expansion, step [0-9]* of at least [0-9]*"
  # --overwrite: the earlier run's checkpoints go, so a stop and --resume continue the new run.
  term_run "after --overwrite" --overwrite
  # kill -9 at random moments, checkpoints every 100 steps; resume until the run completes.
  opts=(--set checkpoint.every=100 --set checkpoint.keep=2)
  RANDOM=7
  for trial in 1 2 3; do
    dir="kill$trial"
    kills=0
    started=0
    while :; do
      if [ "$started" = 0 ]; then
        "$bdem" run "$scene" -q --out "$dir" --overwrite "${opts[@]}" &
      else
        "$bdem" run "$scene" -q --out "$dir" --resume "${opts[@]}" &
      fi
      pid=$!
      started=1
      if [ "$kills" -lt 2 ]; then
        sleep "$((RANDOM % 2)).$((RANDOM % 10))$((RANDOM % 10))"
        if kill -0 "$pid" 2>/dev/null; then
          kill -9 "$pid" 2>/dev/null || true
          wait "$pid" 2>/dev/null || true
          kills=$((kills + 1))
          newest=$(ls "$dir"/checkpoints/ckpt_*.h5 2>/dev/null | tail -1 || true)
          partial=$(ls "$dir"/checkpoints/*.tmp 2>/dev/null | wc -l || true)
          echo "trial $trial: killed; newest checkpoint ${newest:-none}, $partial unfinished write(s) left"
          [ -n "$newest" ] || started=0 # killed before the first checkpoint
          continue
        fi
      fi
      wait "$pid" || fail "kill -9 trial $trial: the continued run failed"
      break
    done
    same ref "$dir"
    echo "kill -9 trial $trial: $kills kill(s), outputs identical after resuming"
  done
  ;;
refusals)
  run1 --out ref --set checkpoint.every=2000
  last=$(ls ref/checkpoints/ckpt_*.h5 | tail -1)
  expect() {  # expect PATTERN ARGS...: the run must exit 2 with one line matching PATTERN
    local pattern=$1
    shift
    local code=0
    "$bdem" run "$@" -q 2>err.txt || code=$?
    [ "$code" = 2 ] || fail "$*: exit code $code, expected 2"
    [ "$(wc -l <err.txt)" = 1 ] || fail "$*: expected one line on stderr, got: $(cat err.txt)"
    grep -q -- "$pattern" err.txt || fail "$*: message '$(cat err.txt)' lacks '$pattern'"
    echo "refused: $(cat err.txt)"
  }
  cp "$last" trunc.h5
  truncate -s $(($(stat -c %s trunc.h5) / 2)) trunc.h5
  expect "truncated or damaged" "$scene" --restart trunc.h5 --out ref --set checkpoint.every=2000
  "$py" - "$last" <<'EOF'
import shutil, sys
import h5py
src = sys.argv[1]
shutil.copy(src, "flip.h5")
with h5py.File("flip.h5", "r") as f:
    off = f["/particles/state"].id.get_chunk_info(0).byte_offset
b = bytearray(open("flip.h5", "rb").read())
b[off + 1000] ^= 0x10
open("flip.h5", "wb").write(bytes(b))
shutil.copy(src, "version.h5")
with h5py.File("version.h5", "r+") as f:
    other = int(f.attrs["schema_version"]) + 1
    f.attrs.modify("schema_version", other)
open("other_version.txt", "w").write(str(other))
EOF
  expect "fails its checksum" "$scene" --restart flip.h5 --out ref --set checkpoint.every=2000
  # bdem info reads a checkpoint as --restart does: the flipped byte and the truncation are found.
  for bad in "flip.h5:fails its checksum: the file is damaged" "trunc.h5:truncated or damaged"; do
    code=0
    "$bdem" info "${bad%%:*}" >info.txt 2>err.txt || code=$?
    [ "$code" = 2 ] || fail "bdem info ${bad%%:*}: exit code $code, expected 2 ($(cat err.txt))"
    [ "$(wc -l <err.txt)" = 1 ] && grep -q -- "${bad#*:}" err.txt || fail "bdem info ${bad%%:*}: $(cat err.txt)"
    [ ! -s info.txt ] || fail "bdem info ${bad%%:*} printed a damaged file as sound: $(cat info.txt)"
    echo "bdem info refused: $(cat err.txt)"
  done
  "$bdem" info --no-verify flip.h5 | grep -q "not verified (--no-verify)" || fail "bdem info --no-verify"
  expect "schema version $(cat other_version.txt)" "$scene" --restart version.h5 --out ref --set checkpoint.every=2000
  # A folder whose history.csv has another version's columns: refused before anything is cut.
  cp -r ref oldcols
  sed -i '1s/,dt_bound,/,dt_old_x,/' oldcols/history.csv
  cp oldcols/history.csv oldcols_history.csv
  expect "columns are not the ones this bdem writes" "$scene" --restart "$(ls oldcols/checkpoints/ckpt_*.h5 | head -1)" \
    --out oldcols --set checkpoint.every=2000
  cmp -s oldcols/history.csv oldcols_history.csv || fail "a refused continuation changed history.csv"
  sed 's/^Rt = 5e3/Rt = 6e3/' "$scene" >other.toml
  expect "another scene: 'stages\[1\].Rt'" other.toml --restart "$last" --out ref --set checkpoint.every=2000
  expect "give --force" "$scene" --restart "$last" --out ref --set checkpoint.every=1000
  "$bdem" run "$scene" -q --restart "$last" --out ref --set checkpoint.every=1000 --force ||
    fail "--force refused a change of [checkpoint]"
  "$bdem" info "$last" >info.txt || fail "bdem info on a sound checkpoint"
  grep -q "bdem checkpoint, schema version $(($(cat other_version.txt) - 1))" info.txt && grep -q "verified: every table" info.txt ||
    fail "bdem info: $(cat info.txt)"
  # Not the folder of the checkpoint's run: refused on every rank (no rank left waiting).
  mkdir -p empty
  code=0
  timeout 120 "$mpiexec" -n 2 "$bdem" run "$scene" -q --restart "$last" --out empty --set checkpoint.every=2000 \
    2>err.txt || code=$?
  [ "$code" != 0 ] && [ "$code" != 124 ] || fail "restart into another folder on 2 ranks: exit code $code"
  grep -q "no scene.resolved.toml" err.txt || fail "restart into another folder: $(cat err.txt)"
  echo "refused on 2 ranks: $(grep 'bdem:' err.txt | head -1)"
  ;;
snapshots)
  snap=(--set output.snapshot_strains=[0.01,0.02] --set output.snapshot_stage_end=true --set checkpoint.every=1000
    --set checkpoint.keep=1000)
  run1 --out s1 "${snap[@]}"
  runp 2 --out s2 "${snap[@]}"
  same s1 s2
  "$py" "$root/tools/check_snapshots.py" s1
  "$py" "$root/tools/check_snapshots.py" s2
  n=0
  for f in s1/snapshots/*.h5; do
    "$py" "$root/tools/compare_h5.py" "$f" "s2/snapshots/$(basename "$f")" --ignore-attr ranks || fail "snapshot $f"
    n=$((n + 1))
  done
  [ "$n" -ge 5 ] || fail "expected at least 5 snapshots (3 stage ends, 2 strains), found $n"
  # A continued run drops the snapshots after its checkpoint and writes them again.
  cp -r s1 s3
  biax_start=$(awk -F, '$2 == "isotropic" {print $14}' s1/stages.csv)
  at=$(ck s3 $(((biax_start / 1000 + 1) * 1000)))
  "$mpiexec" -n 2 "$bdem" run "$scene" -q --restart "$at" "${snap[@]}"
  "$py" "$root/tools/check_snapshots.py" s3
  for g in particles contacts walls; do
    cmp -s "s1/snapshots/$g.xdmf" "s3/snapshots/$g.xdmf" || fail "the continued run's XDMF index $g.xdmf differs"
  done
  for f in s1/snapshots/*.h5; do
    "$py" "$root/tools/compare_h5.py" "$f" "s3/snapshots/$(basename "$f")" --ignore-attr ranks || fail "snapshot $f"
  done
  "$bdem" info "$(ls s1/snapshots/*.h5 | head -1)" | grep -q "bdem snapshot" || fail "bdem info on a snapshot"
  ;;
batch)
  run1 --out ref
  # stop_run DIR COMMAND...: starts COMMAND, waits until DIR/history.csv has more than 10 rows,
  # sends SIGTERM and leaves the exit code in $code (the signals mode's way of stopping a run).
  stop_run() {
    local dir=$1 rows
    shift
    "$@" &
    local pid=$!
    for _ in $(seq 400); do
      rows=$(wc -l <"$dir/history.csv" 2>/dev/null || echo 0)
      [ "$rows" -gt 10 ] && break
      sleep 0.05
    done
    kill -TERM "$pid"
    code=0
    wait "$pid" || code=$?
  }
  expect() {  # expect PATTERN ARGS...: bdem run must exit 2 with one line matching PATTERN
    local pattern=$1
    shift
    local code=0
    "$bdem" run "$@" -q >out.txt 2>err.txt || code=$?
    [ "$code" = 2 ] || fail "$*: exit code $code, expected 2 ($(cat err.txt))"
    [ "$(wc -l <err.txt)" = 1 ] || fail "$*: expected one line on stderr, got: $(cat err.txt)"
    grep -q -- "$pattern" err.txt || fail "$*: message '$(cat err.txt)' lacks '$pattern'"
    echo "refused: $(cat err.txt)"
  }
  # A new folder: the run starts; stopped by SIGTERM it leaves a checkpoint (exit 75).
  stop_run b "$bdem" run "$scene" -q --out b --resume-or-start
  [ "$code" = 75 ] || fail "--resume-or-start stopped by SIGTERM: exit code $code, expected 75"
  ls b/checkpoints/ckpt_*.h5 >/dev/null || fail "--resume-or-start stopped by SIGTERM: no checkpoint"
  [ ! -e b/summary.json ] || fail "a stopped run left a summary.json"
  cp -r b stopped
  # The same run stopped before its first checkpoint (killed outright): outputs, no checkpoint.
  cp -r b early
  rm -r early/checkpoints
  cp -r early early_other
  # Continued from its checkpoint, to the uninterrupted run's outputs.
  "$bdem" run "$scene" --out b --resume-or-start >b.txt || fail "--resume-or-start did not continue the run"
  grep -q "continuing from b/checkpoints/ckpt_" b.txt || fail "--resume-or-start: $(cat b.txt)"
  same ref b
  [ -e b/summary.json ] || fail "the continued run wrote no summary.json"
  # Finished: left alone, exit 0.
  cp b/summary.json summary_before.json
  "$bdem" run "$scene" --out b --resume-or-start >again.txt || fail "--resume-or-start on a finished run failed"
  grep -q "holds the finished run of this scene (summary.json): nothing to do" again.txt ||
    fail "--resume-or-start on a finished run: $(cat again.txt)"
  cmp -s b/summary.json summary_before.json || fail "--resume-or-start rewrote a finished run's summary.json"
  same ref b
  # Outputs without a checkpoint: started over, to the same outputs.
  "$bdem" run "$scene" --out early --resume-or-start >early.txt || fail "--resume-or-start did not start over"
  grep -q "stopped before its first checkpoint: starting over" early.txt || fail "start over: $(cat early.txt)"
  same ref early
  echo "--resume-or-start: started, stopped (75), continued, left alone when finished, started over"
  # Another scene's run, finished, stopped with a checkpoint, or stopped before one: refused,
  # the folders left as they were.
  cp stopped/history.csv stopped_history.csv
  other=(--set specimen.seed=12)
  expect "holds a finished run of another scene ('specimen.seed'" "$scene" --out b --resume-or-start "${other[@]}"
  expect "written for another scene: 'specimen.seed'" "$scene" --out stopped --resume-or-start "${other[@]}"
  expect "holds an unfinished run, without a checkpoint, of another scene ('specimen.seed'" "$scene" --out early_other --resume-or-start \
    "${other[@]}"
  rm early_other/scene.resolved.toml
  expect "not its scene.resolved.toml" "$scene" --out early_other --resume-or-start
  expect "excludes --resume-or-start" "$scene" --out b --resume-or-start --overwrite
  same ref b
  cmp -s stopped/history.csv stopped_history.csv || fail "a refused --resume-or-start changed history.csv"

  # tools/slurm_bdem.sh, srun and scontrol replaced by stand-ins that log their arguments.
  mkdir -p bin
  printf '#!/bin/sh\necho "srun $*" >>"%s/stub.log"\nexec "$@"\n' "$work" >bin/srun
  printf '#!/bin/sh\necho "scontrol $*" >>"%s/stub.log"\n' "$work" >bin/scontrol
  chmod +x bin/srun bin/scontrol
  slurm=(env BDEM="$bdem" PATH="$work/bin:$PATH" SLURM_JOB_ID=4242 "$root/tools/slurm_bdem.sh")
  stop_run s "${slurm[@]}" "$scene" s -q
  [ "$code" = 75 ] || fail "slurm_bdem.sh stopped by SIGTERM: exit code $code, expected 75"
  grep -q "^srun $bdem run $scene --out s --resume-or-start -q$" stub.log || fail "slurm_bdem.sh: $(cat stub.log)"
  grep -q "^scontrol requeue 4242$" stub.log || fail "slurm_bdem.sh did not requeue the stopped job: $(cat stub.log)"
  : >stub.log
  "${slurm[@]}" "$scene" s -q || fail "slurm_bdem.sh, requeued: the run did not continue to its end"
  same ref s
  grep -q "requeue" stub.log && fail "slurm_bdem.sh requeued a finished run"
  "${slurm[@]}" "$scene" s >s.txt || fail "slurm_bdem.sh on a finished run"
  grep -q "nothing to do" s.txt || fail "slurm_bdem.sh on a finished run: $(cat s.txt)"
  echo "slurm_bdem.sh: stopped by SIGTERM (75, requeued), continued to identical outputs, then nothing to do"
  # A job array over a list of scenes: task 1 runs the second, into OUT_ROOT/<its name>.
  for n in a b; do cp "$here/scenes/bonded_chain.toml" "chain_$n.toml"; done
  printf '# scenes\n%s\n%s\n' "$work/chain_a.toml" "$work/chain_b.toml" >list.txt
  SLURM_ARRAY_TASK_ID=1 BDEM_LAUNCH="" "${slurm[@]}" --scenes list.txt arr -q || fail "slurm_bdem.sh array task 1"
  [ -e arr/chain_b/summary.json ] && [ ! -e arr/chain_a ] || fail "array task 1 did not run chain_b alone"
  code=0
  SLURM_ARRAY_TASK_ID=2 BDEM_LAUNCH="" "${slurm[@]}" --scenes list.txt arr -q 2>arr.err || code=$?
  [ "$code" = 2 ] && grep -q "holds 2 scene(s)" arr.err || fail "array task 2 of 2 scenes: exit $code, $(cat arr.err)"
  echo "slurm_bdem.sh: array task 1 ran the second scene; task 2 of 2 refused"
  ;;
start)
  # [start]: the programme from the end of its consolidation, continued from a run of that
  # preparation alone. Each test then shares the specimen and gives the outputs it gives from
  # its beginning, byte for byte, on any rank counts.
  run1 --out ref
  awk 'BEGIN { RS = ""; ORS = "\n\n" } /kind = "consolidate"/ { print; exit } { print }' "$scene" > prep.toml
  grep -q 'kind = "bond"' prep.toml && fail "prep.toml holds more than the consolidation"
  start_scene() {  # start_scene FROM [EXTRA...]: the scene, started after its consolidation in FROM
    cat "$scene"
    printf '\n[start]\nfrom = "%s"\nafter = "consolidate"\n' "$1"
  }
  "$bdem" run prep.toml --out prep1 -q
  "$mpiexec" -n 2 "$bdem" run prep.toml --out prep2 -q
  start_scene prep1 > from1.toml
  start_scene prep2 > from2.toml
  "$mpiexec" -n 2 "$bdem" run from1.toml --out s12 -q
  same ref s12
  "$bdem" run from2.toml --out s21 -q
  same ref s21
  "$mpiexec" -n 3 "$bdem" run from1.toml --out s13 -q
  same ref s13
  # The started run's first checkpoint is its own: it continues to the same outputs.
  first=$(ls s12/checkpoints/ckpt_*.h5 | head -1)
  "$bdem" run from1.toml --out s12 --restart "$first" -q
  same ref s12
  # Refused, each with one line: a preparation of another scene, a folder without the stage's
  # checkpoint, the --out folder itself.
  sed 's/^seed = 11$/seed = 12/' from1.toml > other.toml
  refused() {  # refused WHAT EXPECTED ARGS...
    local what=$1 expected=$2
    shift 2
    set +e
    "$bdem" "$@" > "$what.out" 2> "$what.err"
    local code=$?
    set -e
    [ "$code" -eq 2 ] || fail "$what: exit $code, expected 2 ($(cat "$what.err"))"
    grep -q "$expected" "$what.err" || fail "$what: '$expected' not in: $(cat "$what.err")"
    [ "$(wc -l < "$what.err")" -eq 1 ] || fail "$what: more than one line: $(cat "$what.err")"
  }
  refused other_scene "a run of another preparation: 'specimen.seed' differs" run other.toml --out o1
  "$bdem" run prep.toml --out prep_nock -q --set checkpoint.stage_end=false --set checkpoint.seconds=0
  start_scene prep_nock > nock.toml
  refused no_checkpoint "holds no checkpoint written at the end of stage 'consolidate'" run nock.toml --out o2
  refused same_folder "is the folder \[start\] continues from" run from1.toml --out prep1 --overwrite
  # The same scene up to the stage, but bonds stiffer than the contacts: the whole scene's
  # critical step counts them (a bond stage follows), its preparation's does not.
  awk '/^\[run\]/ { print "[bond]\nknc = 8.4e8\n" } { print }' prep.toml > stiff_prep.toml
  "$bdem" run stiff_prep.toml --out stiff_prep -q
  awk '/^\[run\]/ { print "[bond]\nknc = 8.4e8\n" } { print }' "$scene" > stiff.toml
  printf '\n[start]\nfrom = "stiff_prep"\nafter = "consolidate"\n' >> stiff.toml
  refused other_dt "ran at dt = " run stiff.toml --out o3
  [ -f prep1/checkpoints/"$(basename "$(ls prep1/checkpoints | tail -1)")" ] || fail "the refusal touched prep1"
  ;;
*)
  fail "unknown mode $mode"
  ;;
esac
echo "PASS ($mode)"
