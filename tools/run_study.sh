#!/usr/bin/env bash
# Runs the study's whole programme (scenes/study/, see tools/make_study_scenes.py) and draws
# every figure: each run into OUT/<scene>, the comparisons into OUT/figures_*.
#   tools/run_study.sh [--from-start] [--scenes DIR] [--no-figures] [OUT] [NP] [JOBS]
#   (default OUT = out/study, NP = 1 rank per run, JOBS = 1)
# JOBS runs at once, each on NP ranks (use NP x JOBS = cores).
#   --from-start   every scene from its beginning, each generating and consolidating its own
#                  specimen (to the same outputs)
#   --scenes DIR   the scenes of another folder (DIR/*.toml), run the same way; their figures are
#                  drawn together into OUT/figures
#   --no-figures   the runs only
#
# One preparation, many tests: the scenes that share a preparation run it once, as the study
# bonded one specimen per void ratio and tested it at several bond strengths and confining
# stresses. The scenes are grouped by their specimen and first stage, compared as bdem compares
# them for [start] (every key outside [start], [checkpoint], [parallel] and
# output.snapshot_strains); a group shares the stages its scenes all have in common, never a
# scene's last. In scenes/study/ that is each void ratio's specimen generation and `consolidate`
# stage (the bond stage, which takes no steps, differs by R_t): 4 preparations for 22 runs. The
# group's preparation, its first scene cut after the shared stage, is written to
# OUT/prep_<group>.toml and run into OUT/prep_<group> (<group>: e28 for a void ratio of 0.28;
# e28_s1, with the seed, where two groups have the same void ratio); then each scene of the
# group runs with `--set start.from=OUT/prep_<group> --set start.after=<that stage>`, which
# copies the preparation's history.csv, traces, breakage.csv, stages.csv, specimen.csv and
# snapshots into the run's folder and gives its outputs, byte for byte, as from its beginning
# (docs/scene-format.md, "[start]"). A scene alone in its group, or with a [start] or a [packing]
# of its own, runs from its beginning.
#
# Resumable: checkpoints every 10 minutes of wall time, so a run stopped midway (SIGTERM, a
# crash, the end of a batch job) continues from its newest checkpoint when this script is called
# again, as it was begun (from its preparation or from its beginning, whatever the options say
# now); a finished run is skipped, and a preparation is run only while a scene of its group has
# yet to start, never again once finished.
# The wall time of each call of bdem is appended to OUT/times.txt (prep_<group> for a
# preparation; a continued run adds a line).
# In the source tree it runs build/release/drivers/bdem and OUT defaults to out/study there;
# installed (PREFIX/share/bdem/tools/run_study.sh) it runs PREFIX/bin/bdem and OUT defaults to
# out/study in the current folder. The environment variable BDEM names another bdem executable.
# Needs /usr/bin/python3 (3.11 or later: tomllib) to group the scenes and for the figures.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
usage() {
  sed -n '2,/^set -euo/p' "$0" | sed '$d' | cut -c3-
}
scenes="$root/scenes/study"
from_start=0
figures=1
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --scenes)
      [ $# -ge 2 ] || { echo "run_study.sh: --scenes needs a folder" >&2; exit 2; }
      scenes=$2
      shift 2
      ;;
    --from-start) from_start=1; shift ;;
    --no-figures) figures=0; shift ;;
    -h | --help) usage; exit 0 ;;
    -*) echo "run_study.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
[ "${#args[@]}" -le 3 ] || { echo "run_study.sh: at most OUT, NP and JOBS (see --help)" >&2; exit 2; }
if [ -f "$root/CMakeLists.txt" ]; then  # the source tree
  out="${args[0]:-$root/out/study}"
  bdem="${BDEM:-$root/build/release/drivers/bdem}"
else  # installed: root is PREFIX/share/bdem
  out="${args[0]:-$PWD/out/study}"
  bdem="${BDEM:-$(cd "$root/../.." && pwd)/bin/bdem}"
fi
np="${args[1]:-1}"
jobs="${args[2]:-1}"
py=/usr/bin/python3
[ -x "$bdem" ] || { echo "run_study.sh: no bdem executable at $bdem (build it, or set BDEM)" >&2; exit 2; }
[ -d "$scenes" ] || { echo "run_study.sh: --scenes $scenes: no such folder" >&2; exit 2; }
scenes="$(cd "$scenes" && pwd)"
mkdir -p "$out"
out="$(cd "$out" && pwd)"  # absolute: [start] reads a relative from as relative to the scene

# The plan: which scenes share a preparation, and its scene OUT/prep_<group>.toml (written only
# when its text changes). One line a preparation, "prep GROUP STAGE SCENE...", then one a scene,
# "run NAME PATH GROUP STAGE" (GROUP and STAGE "-" for a run from the beginning).
plan="$("$py" - "$scenes" "$out" "$from_start" "$bdem" <<'EOF'
import json, os, re, subprocess, sys, tomllib

scenes, out, from_start = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
docs, texts = {}, {}
for f in sorted(os.listdir(scenes)):
    if not f.endswith(".toml"):
        continue
    name = f[:-5]
    if name.startswith("prep_"):
        sys.exit(f"run_study.sh: {scenes}/{f}: a scene's name may not begin with prep_ (the preparations' folders)")
    with open(os.path.join(scenes, f), encoding="utf-8") as fh:
        texts[name] = fh.read()
    try:
        docs[name] = tomllib.loads(texts[name])
    except tomllib.TOMLDecodeError as e:
        sys.exit(f"run_study.sh: {scenes}/{f}: not TOML ({e})")
if not docs:
    sys.exit(f"run_study.sh: {scenes}: no *.toml scene")


def dt_of(path):
    """The time step `bdem check` gives the scene at path (its "dt" line), or None."""
    r = subprocess.run([sys.argv[4], "check", path], capture_output=True, text=True)
    m = re.search(r"(?m)^dt\s+(\S+) s", r.stdout)
    return m.group(1) if r.returncode == 0 and m else None


def canon(v):  # 1 and 1.0 differ, as they do for bdem
    if isinstance(v, dict):
        return {k: canon(x) for k, x in v.items()}
    if isinstance(v, list):
        return [canon(x) for x in v]
    if isinstance(v, (bool, str)):
        return v
    if isinstance(v, (int, float)):
        return [type(v).__name__, v]
    return str(v)


def prefix(doc, n):
    """What bdem compares for [start] after the n-th stage (io/scene/compare.cpp)."""
    d = {k: v for k, v in doc.items() if k not in ("start", "checkpoint", "parallel")}
    if isinstance(d.get("output"), dict):
        d["output"] = {k: v for k, v in d["output"].items() if k != "snapshot_strains"}
    if isinstance(d.get("stages"), list):
        d["stages"] = d["stages"][:n]
    return json.dumps(canon(d), sort_keys=True)


def same(cut_doc, doc, n):
    rest = lambda d: {k: v for k, v in d.items() if k != "stages"}
    return (canon(rest(cut_doc)) == canon(rest(doc)) and isinstance(cut_doc.get("stages"), list)
            and canon(cut_doc["stages"]) == canon(doc["stages"][:n]))


def names(doc):
    return [s.get("name", s.get("kind")) if isinstance(s, dict) else None for s in doc["stages"]]


def shareable(doc):
    st = doc.get("stages")
    return isinstance(st, list) and len(st) >= 2 and "start" not in doc and "packing" not in doc


def cut(text, n):
    """The scene's text without its stages after the n-th: from the (n+1)-th [[stages]] header to
    the next header of another table."""
    header = re.compile(r"^\s*\[\[?\s*[A-Za-z0-9_.\"' -]+\s*\]\]?\s*(#.*)?$")
    stage = re.compile(r"^\s*\[\[\s*stages\s*\]\]\s*(#.*)?$")
    kept, k, drop = [], 0, False
    for line in text.splitlines(keepends=True):
        if stage.match(line):
            k += 1
            drop = k > n
        elif header.match(line):
            drop = False
        if not drop:
            kept.append(line)
    return "".join(kept)


groups = {}
for name, doc in docs.items():
    if not from_start and shareable(doc):
        groups.setdefault(prefix(doc, 1), []).append(name)
plan = []  # (label, stage name, members)
for members in groups.values():
    if len(members) < 2:
        continue
    ds = [docs[m] for m in members]
    n = min(len(d["stages"]) for d in ds) - 1  # the last stage of a scene is never shared
    while n > 0 and len({prefix(d, n) for d in ds}) > 1:
        n -= 1
    while n > 0 and any(names(d).count(names(d)[n - 1]) != 1 for d in ds):
        n -= 1  # [start] after = a stage of its own name
    if n > 0:
        plan.append([None, names(ds[0])[n - 1], members, n])


def label(doc, first, level):
    sp = doc.get("specimen")
    if not isinstance(sp, dict):
        return first
    e = f"e{round(100 * sp.get('void_ratio', 0.28))}"
    return e if level == 0 else f"{e}_s{sp.get('seed', 1)}"


plan.sort(key=lambda p: p[2][0])
for level in (0, 1):
    for p in plan:
        p[0] = label(docs[p[2][0]], p[2][0], level)
    if len({p[0] for p in plan}) == len(plan):
        break
else:
    for i, p in enumerate(plan):
        p[0] = f"{p[0]}_{i + 1}"

lines, grouped = [], {}
for lab, stage, members, n in plan:
    first = members[0]
    text = (f"# The preparation shared by {', '.join(members)}: {first}.toml up to the end of its stage "
            f"'{stage}'\n# (written by tools/run_study.sh).\n" + cut(texts[first], n))
    try:  # the cut must be the scene itself with its first n stages alone
        ok = same(tomllib.loads(text), docs[first], n)
    except tomllib.TOMLDecodeError:
        ok = False
    if not ok:
        print(f"run_study.sh: cannot cut {first}.toml after its stage '{stage}': "
              f"{', '.join(members)} run from their beginning", file=sys.stderr)
        continue
    path = os.path.join(out, f"prep_{lab}.toml")
    old = open(path, encoding="utf-8").read() if os.path.exists(path) else None
    if old != text:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    # The time step counts every stage of a scene (a bond stage's stiffnesses, a stage's rolling
    # resistance), so a scene may run at another dt than its cut preparation: bdem refuses to
    # start it from there, and it runs from its beginning.
    prep_dt = dt_of(path)
    alone = [m for m in members if dt_of(os.path.join(scenes, m + ".toml")) != prep_dt]
    for m in alone:
        print(f"run_study.sh: {m}.toml runs at another time step than its preparation prep_{lab} "
              f"(a later stage changes the critical step): it runs from its beginning", file=sys.stderr)
    members = [m for m in members if m not in alone]
    if not members:
        continue
    lines.append("\t".join(["prep", lab, stage] + members))
    for m in members:
        grouped[m] = (lab, stage)
for name in docs:
    lab, stage = grouped.get(name, ("-", "-"))
    lines.append("\t".join(["run", name, os.path.join(scenes, name + ".toml"), lab, stage]))
print("\n".join(lines))
EOF
)" || exit 2

# recorded_start DIR: the [start] from and after of the run begun in DIR, one a line (none for a
# run begun from its beginning).
recorded_start() {
  "$py" -c 'import sys, tomllib
s = tomllib.load(open(sys.argv[1], "rb")).get("start")
if s: print(s["from"]); print(s["after"])' "$1/scene.resolved.toml"
}
toml_string() {  # a TOML basic string
  local s=${1//\\/\\\\}
  printf '"%s"' "${s//\"/\\\"}"
}
# timed NAME ARGS...: bdem ARGS on NP ranks, its wall time appended to OUT/times.txt.
timed() {
  local name=$1
  shift
  if [ "$np" = 1 ]; then /usr/bin/time -f "$name %e s" -a -o "$out/times.txt" "$bdem" "$@"
  else /usr/bin/time -f "$name %e s" -a -o "$out/times.txt" mpirun -n "$np" "$bdem" "$@"; fi
}
# (bdem run --resume-or-start: continued from the newest checkpoint, or started; a finished run
# is skipped here, so that times.txt records only the runs that ran.)
common=(-q --set checkpoint.seconds=600 --resume-or-start)
run_prep() {
  local group=$1 dir="$out/prep_$1"
  if [ -f "$dir/summary.json" ]; then echo "done already: preparation $group"; return; fi
  if ls "$dir"/checkpoints/ckpt_*.h5 >/dev/null 2>&1; then echo "continuing preparation $group"; else echo "running preparation $group"; fi
  timed "prep_$group" run "$out/prep_$group.toml" --out "$dir" "${common[@]}"
}
run_one() {
  local name=$1 scene=$2 group=$3 stage=$4 dir="$out/$1" start=() rec=()
  if [ -f "$dir/summary.json" ]; then echo "done already: $name"; return; fi
  if [ -f "$dir/scene.resolved.toml" ]; then  # begun: continued as it was begun
    mapfile -t rec < <(recorded_start "$dir")
  elif [ "$group" != - ]; then
    if [ ! -f "$out/prep_$group/summary.json" ]; then
      echo "not run: $name (its preparation prep_$group did not finish)" >&2
      return 1
    fi
    rec=("$out/prep_$group" "$stage")
  fi
  if [ "${#rec[@]}" = 2 ]; then start=(--set "start.from=$(toml_string "${rec[0]}")" --set "start.after=$(toml_string "${rec[1]}")"); fi
  if ls "$dir"/checkpoints/ckpt_*.h5 >/dev/null 2>&1; then echo "continuing $name"
  elif [ "${#rec[@]}" = 2 ]; then echo "running $name (from ${rec[0]##*/}, after '${rec[1]}')"
  else echo "running $name"; fi
  timed "$name" run "$scene" --out "$dir" "${common[@]}" "${start[@]}"
}
# SIGTERM to this script stops every run at a checkpoint (each bdem of this session writes one
# and exits 75); calling the script again continues them.
trap 'pkill -TERM -s 0 -x bdem; wait; exit 75' TERM INT
# spawn COMMAND...: COMMAND in the background once fewer than JOBS run; drain: waits for them all.
# Every job's exit status is collected (a failed one makes the script fail).
status=0
declare -A pending=()
spawn() {
  local id rc
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do
    id='' rc=0
    wait -n -p id || rc=$?
    [ -z "$id" ] || unset "pending[$id]"
    [ "$rc" = 0 ] || status=$rc
  done
  "$@" </dev/null &
  pending[$!]=1
}
drain() {
  local id
  for id in "${!pending[@]}"; do wait "$id" || status=$?; done
  pending=()
}

# The preparations first (JOBS at a time), each only while a scene of its group has yet to start.
while IFS=$'\t' read -r kind group stage members; do
  [ "$kind" = prep ] || continue
  needed=0
  for m in $members; do
    if [ ! -f "$out/$m/summary.json" ] && ! ls "$out/$m"/checkpoints/ckpt_*.h5 >/dev/null 2>&1; then needed=1; fi
  done
  echo "preparation $group, to the end of stage '$stage', shared by ${members//$'\t'/ }"
  if [ "$needed" = 1 ]; then spawn run_prep "$group"; fi
done <<<"$plan"
drain
# Then every scene, JOBS at a time.
while IFS=$'\t' read -r kind name scene group stage; do
  [ "$kind" = run ] || continue
  spawn run_one "$name" "$scene" "$group" "$stage"
done <<<"$plan"
drain
if [ "$status" != 0 ]; then echo "a run failed (exit $status): figures not drawn" >&2; exit "$status"; fi
[ "$figures" = 1 ] || exit 0
if [ "$scenes" != "$(cd "$root/scenes/study" 2>/dev/null && pwd)" ]; then
  mapfile -t runs < <(awk -F'\t' -v out="$out" '$1 == "run" {print out "/" $2}' <<<"$plan")
  $py "$root/tools/figures.py" "${runs[@]}" --out "$out/figures"
  echo "figures in $out/figures"
  exit 0
fi
for e in 28 30 32 34; do $py "$root/tools/figures.py" "$out"/iso_e${e}_rt* --out "$out/figures_iso_e$e"; done
$py "$root/tools/figures.py" "$out"/iso_e* --out "$out/figures_iso_all"
for rt in 0 10 20; do $py "$root/tools/figures.py" "$out"/biax_e28_rt${rt}_s* --out "$out/figures_biax_rt$rt"; done
$py "$root/tools/figures.py" "$out"/biax_e28_* --out "$out/figures_biax_all"
echo "figures in $out/figures_*"
