#!/usr/bin/env bash
# ParaView reads bdem's snapshots as they are written: a run of the miniature study programme
# (tests/scenes/ucm_biaxial.toml) with a snapshot every 2,000 steps, opened with ParaView's own
# XDMF readers on a virtual X display (tests/paraview_check.py: time steps, grids, cells, arrays, the
# disks' area as drawn, against the HDF5 files, history.csv and final.csv), and a picture of the
# last snapshot by tools/paraview_view.py, checked too. A copy with the particles' vertex
# connectivity taken out of the index and a time step missing from the contacts' must fail.
# One Xvfb serves every pvpython call. It runs with -noreset: by default Xvfb resets when its last
# client disconnects and drops a client that connected meanwhile, and ParaView opens the display,
# closes it and opens it again as it starts (its rendering-capability probe), so that about half
# of the pvpython calls ended with `bad X server connection` (xvfb-run does not pass -noreset).
# Its display number is drawn at random from a wide range and proven by a first render view before
# the checks run; one that another X server on the machine answers is replaced by another number.
# Usage: test_paraview.sh BDEM WORKDIR   (exit 77: no pvpython or Xvfb)
set -euo pipefail
bdem=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
py=/usr/bin/python3
every=2000

for tool in pvpython Xvfb; do
  if ! command -v "$tool" > /dev/null; then
    echo "skipped: $tool not found (Debian: apt-get install python3-paraview xvfb)"
    exit 77
  fi
done

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
pv() { pvpython "$@"; }

rm -rf "$work"
mkdir -p "$work"
cd "$work"

xvfb=
trap '[ -z "$xvfb" ] || kill $xvfb 2> /dev/null || true' EXIT
display_ok=0
for try in 1 2 3 4 5 6 7 8; do
  n=$((1000 + (RANDOM * 32768 + RANDOM) % 50000))
  rm -f xvfb.display
  # Xvfb writes the display's number to fd 3 once it accepts connections.
  Xvfb ":$n" -displayfd 3 -noreset -screen 0 1280x1024x24 -nolisten tcp 3> xvfb.display 2> "xvfb.$try.log" &
  xvfb=$!
  until grep -q '^[0-9][0-9]*$' xvfb.display 2> /dev/null; do
    kill -0 $xvfb 2> /dev/null || break
    sleep 0.1
  done
  if kill -0 $xvfb 2> /dev/null && DISPLAY=":$n" pvpython -c \
    "from paraview.simple import GetActiveViewOrCreate; GetActiveViewOrCreate('RenderView')" > "probe.$try.log" 2>&1; then
    display_ok=1
    break
  fi
  echo "display :$n refused (try $try): $(grep -m1 -o 'bad X server connection.*\|Cannot establish.*\|server already running' \
    "probe.$try.log" "xvfb.$try.log" 2> /dev/null | head -n 1)"
  kill $xvfb 2> /dev/null || true
  wait $xvfb 2> /dev/null || true
  xvfb=
done
[ $display_ok = 1 ] || { tail -n 5 xvfb.*.log probe.*.log; fail "no X display answered in 8 tries"; }
export DISPLAY=":$n"
echo "display :$n (try $try)"
"$bdem" run "$here/scenes/ucm_biaxial.toml" -q --out run --set output.snapshot_every=$every --set output.final_state=true

# 1. The viewer draws the last snapshot (checked below), and another with the other options; a
# field it does not know is a usage error.
pv "$root/tools/paraview_view.py" run --png view.png --size 800x800 > view.log 2>&1 ||
  { cat view.log; fail "paraview_view.py"; }
grep -q '^view.png: step [0-9]*' view.log || fail "paraview_view.py: $(cat view.log)"
pv "$root/tools/paraview_view.py" run --png options.png --step $((2 * every)) --color force:X --contact-color bonded \
  --disks gaussian > options.log 2>&1 || { cat options.log; fail "paraview_view.py with options"; }
grep -q "^options.png: step $((2 * every)) " options.log || fail "paraview_view.py with options: $(cat options.log)"
rc=0
pv "$root/tools/paraview_view.py" run --png x.png --color pressure > usage.log 2>&1 || rc=$?
[ "$rc" = 2 ] || { cat usage.log; fail "paraview_view.py --color pressure: exit code $rc, not 2"; }
grep -q "unknown field 'pressure'" usage.log || fail "paraview_view.py --color pressure: $(cat usage.log)"

# 2. What ParaView reads, and the picture.
pv "$here/paraview_check.py" run $every view.png > check.log 2>&1 || { cat check.log; fail "paraview_check.py"; }
grep -E '^ParaView .* read [0-9]+ time steps' check.log || fail "paraview_check.py: $(cat check.log)"
grep -E '^view.png: ' check.log

# 3. A broken copy: the particles' Polyvertex topology without its connectivity (ParaView then
# reads points without cells), and the contacts' last time step dropped.
cp -r run broken
"$py" - broken/snapshots <<'PYEOF'
import re, sys
d = sys.argv[1]
p = f"{d}/particles.xdmf"
s = open(p).read()
t = re.sub(r'(<Topology [^>]*)>\s*<DataItem[^<]*</DataItem>\s*</Topology>', r'\1/>', s)
assert t != s
open(p, "w").write(t)
p = f"{d}/contacts.xdmf"
s = open(p).read()
k = s.rindex('   <Grid Name="contacts" GridType="Uniform">')
open(p, "w").write(s[:k] + s[s.index("   </Grid>\n", k) + len("   </Grid>\n"):])
PYEOF
rc=0
pv "$here/paraview_check.py" broken $every > broken.log 2>&1 || rc=$?
[ "$rc" = 1 ] || { cat broken.log; fail "paraview_check.py on the broken copy: exit code $rc, not 1"; }
grep -q 'particles.xdmf (default reader .*), step 0: 300 points and 0 cells' broken.log ||
  { cat broken.log; fail "broken copy: the particles without cells are not reported"; }
grep -q 'contacts.xdmf (default reader .*): [0-9]* time steps, but the run wrote snapshots' broken.log ||
  { cat broken.log; fail "broken copy: the missing time step is not reported"; }
echo "broken copy rejected: $(grep -c ': ' broken.log) lines, e.g. $(grep -m1 'points and 0 cells' broken.log)"
echo "PASS"
