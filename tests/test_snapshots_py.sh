#!/usr/bin/env bash
# The Python side of the HDF5 snapshots (docs/snapshots.md), without bdem: makes a fake output folder
# with tests/make_fake_snapshots.py, checks that tools/check_snapshots.py accepts it and rejects
# copies with one thing broken each, and that tools/figures.py draws the snapshot figures from it.
# Usage: test_snapshots_py.sh WORKDIR   (exit 77: /usr/bin/python3 lacks h5py, numpy or matplotlib)
set -euo pipefail
work=$1
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
py=/usr/bin/python3
check="$root/tools/check_snapshots.py"
figures="$root/tools/figures.py"
fake="$root/tests/make_fake_snapshots.py"

if ! "$py" -c 'import h5py, numpy, matplotlib' 2>/dev/null; then
  echo "skipped: $py cannot import h5py, numpy and matplotlib (apt-get install python3-h5py python3-matplotlib)"
  exit 77
fi

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

rm -rf "$work"
mkdir -p "$work"
"$py" "$fake" "$work/fake" > /dev/null
"$py" "$fake" "$work/plain" --no-box --no-bonds > /dev/null
"$py" "$fake" "$work/hist" --history > /dev/null
s1=snapshots/snap_0000001000.h5
s2=snapshots/snap_0000002000.h5

# 1. The fake folders pass.
for d in fake plain hist; do
  "$py" "$check" "$work/$d" > "$work/check_$d.log" || { cat "$work/check_$d.log"; fail "check_snapshots.py rejects $d"; }
  grep -Eq '^2 snapshots .* datasets checked' "$work/check_$d.log" || fail "no summary line for $d: $(cat "$work/check_$d.log")"
done
grep -q ', 2 against history.csv: no problems' "$work/check_hist.log" || fail "hist: $(cat "$work/check_hist.log")"
echo "check_snapshots.py: $(cat "$work/check_hist.log")"

# 2. Each broken copy fails, with a line saying what is wrong.
expect_fail() {  # expect_fail NAME PATTERN: check_snapshots.py exits 1 on WORKDIR/NAME and prints PATTERN
  local rc=0
  "$py" "$check" "$work/$1" > "$work/check_$1.log" || rc=$?
  [ "$rc" = 1 ] || { cat "$work/check_$1.log"; fail "check_snapshots.py exit code $rc on $1, not 1"; }
  grep -Eq -- "$2" "$work/check_$1.log" || { cat "$work/check_$1.log"; fail "$1: no line matching: $2"; }
  echo "$1: rejected ($(grep -Ec ': ' "$work/check_$1.log") lines), e.g. $(grep -E -m1 -- "$2" "$work/check_$1.log" | sed "s|$work/||g")"
}
copy() {  # copy NAME [FROM]: a copy of the fake folder (or of WORKDIR/FROM)
  cp -r "$work/${2:-fake}" "$work/$1"
}
edit_xdmf() {  # edit_xdmf NAME GRID CODE: runs Python CODE on s, the text of WORKDIR/NAME/snapshots/GRID.xdmf
  "$py" - "$work/$1/snapshots/$2.xdmf" <<PYEOF
import re
import sys
s = open(sys.argv[1]).read()
t = s
$3
assert t != s, "the edit changed nothing"
open(sys.argv[1], "w").write(t)
PYEOF
}
edit_h5() {  # edit_h5 NAME FILE CODE: runs Python CODE with f = WORKDIR/NAME/FILE opened for writing
  "$py" - "$work/$1/$2" <<PYEOF
import sys
import h5py
import numpy as np
f = h5py.File(sys.argv[1], "r+")
$3
f.close()
PYEOF
}

copy bad_dims
sed -i '0,/Dimensions="120 2"/s//Dimensions="121 2"/' "$work/bad_dims/snapshots/particles.xdmf"
expect_fail bad_dims 'Dimensions "121 2" but the dataset has shape 120 x 2'

copy no_dataset
edit_h5 no_dataset $s2 'del f["/contacts/fn"]'
expect_fail no_dataset 'snap_0000002000.h5: dataset /contacts/fn missing'
grep -q 'no dataset /contacts/fn' "$work/check_no_dataset.log" || fail "no_dataset: the XDMF data item is not reported"

copy no_file
rm "$work/no_file/$s1"
expect_fail no_file 'snap_0000001000.h5:/particles/index: file .* missing'

copy time_order
sed -i 's/<Time Value="0.002"\/>/<Time Value="0.0005"\/>/' "$work/time_order/snapshots/particles.xdmf"
expect_fail time_order 'Time values not increasing'
grep -q "contacts.xdmf: names 2 time steps .* unlike particles.xdmf's 2 .*, or at other times" \
  "$work/check_time_order.log" || fail "time_order: the indexes' disagreement is not reported"

# The particles' Polyvertex topology without its connectivity: ParaView would read no cells.
copy no_connectivity
edit_xdmf no_connectivity particles \
  't = re.sub(r"(<Topology [^>]*)><DataItem[^<]*</DataItem></Topology>", r"\1/>", s)'
expect_fail no_connectivity 'grid particles: the Polyvertex connectivity is not /particles/index'

# A time step's grid named otherwise (ParaView would give the dataset another name there).
copy renamed_step
edit_xdmf renamed_step contacts 'k = s.rindex("<Grid Name=\"contacts\""); t = s[:k] + s[k:].replace("contacts", "step 2000", 1)'
expect_fail renamed_step "time step 1: Grid named 'step 2000', not 'contacts'"

copy missing_step
edit_xdmf missing_step walls 'k = s.rindex("    <Grid Name="); t = s[:k] + s[s.index("    </Grid>", k) + 12:]'
expect_fail missing_step "walls.xdmf: names 1 time steps \(snap_0000001000.h5\) unlike particles.xdmf's 2"

copy wrong_type
edit_h5 wrong_type $s2 'm = f["/contacts/mode"][()]; del f["/contacts/mode"]; f["/contacts/mode"] = m.astype(np.int32)'
expect_fail wrong_type '/contacts/mode is int32, not int8'
grep -q 'NumberType Char Precision 1 but the dataset is int32' "$work/check_wrong_type.log" ||
  fail "wrong_type: the XDMF type mismatch is not reported"

copy id_order
edit_h5 id_order $s1 'i = f["/particles/id"][()]; i[[3, 4]] = i[[4, 3]]; f["/particles/id"][...] = i'
expect_fail id_order '/particles/id not strictly increasing'

copy bad_index
edit_h5 bad_index $s1 'x = f["/contacts/index"][()]; x[5] = x[5][::-1]; f["/contacts/index"][...] = x'
expect_fail bad_index '/contacts/index: 1 rows do not point at the rows of id1, id2'

copy pair_order
edit_h5 pair_order $s1 'x = f["/contacts/id"][()]; x[7] = x[7][::-1]; f["/contacts/id"][...] = x'
expect_fail pair_order '/contacts/id: 1 rows without id1 < id2'

copy bond_state
edit_h5 bond_state $s2 'b = f["/contacts/bonded"][()]; k = int(np.nonzero(b == 1)[0][0]); b[k] = 0; f["/contacts/bonded"][...] = b'
expect_fail bond_state '/particles/bonds disagrees with the intact bonds of /contacts'
grep -q 'bonded/mode disagree with /bonds' "$work/check_bond_state.log" || fail "bond_state: /bonds mismatch not reported"

copy bad_mode
edit_h5 bad_mode $s2 'm = f["/contacts/mode"][()]; m[0] = 4; f["/contacts/mode"][...] = m'
expect_fail bad_mode '/contacts/mode: 1 values outside'

copy no_schema
edit_h5 no_schema $s1 'del f.attrs["schema"]'
expect_fail no_schema "root attribute 'schema' missing"

copy half_box
edit_h5 half_box $s1 'del f.attrs["eps_v"]'
expect_fail half_box 'box attributes incomplete'

copy unlisted
cp "$work/unlisted/$s2" "$work/unlisted/snapshots/snap_0000003000.h5"
expect_fail unlisted 'snap_0000003000.h5: not named in particles.xdmf'
grep -q 'root attribute step = 2000 but the file name says 3000' "$work/check_unlisted.log" ||
  fail "unlisted: step/file name mismatch not reported"

copy bad_row_index
edit_h5 bad_row_index $s1 'x = f["/particles/index"][()]; x[[3, 4]] = x[[4, 3]]; f["/particles/index"][...] = x'
expect_fail bad_row_index '/particles/index is not 0, 1, ..., N-1'

copy bad_sizes
edit_h5 bad_sizes $s2 'z = f.attrs["sizes"]; z[3] = 3; f.attrs["sizes"] = z'
expect_fail bad_sizes 'root attribute sizes is \[120, [0-9]+, [0-9]+, 3\], but the tables have N, M, B, W = \[120, [0-9]+, [0-9]+, 4\]'

copy wall_off
edit_h5 wall_off $s1 'e = f["/walls/ends"][()]; e[5] += 1e-4; f["/walls/ends"][...] = e'
expect_fail wall_off "wall 2: its segment's ends lie .* m off its line"
grep -q "the walls' segments span .*, not the box attribute" "$work/check_wall_off.log" ||
  fail "wall_off: the segments beyond the box are not reported"

# Against the run's other outputs: a history.csv contact count, a void ratio, the disk count.
copy history_contacts hist
sed -i '2s/^\(1000,0.001,\)\([0-9]*\),/\1999,/' "$work/history_contacts/history.csv"
sed -i '3s/,\([0-9.e-]*\),\([0-9.e+-]*\),\([0-9.e+-]*\)$/,0.5,\2,\3/' "$work/history_contacts/history.csv"
sed -i 's/"particles": 120/"particles": 121/' "$work/history_contacts/summary.json"
expect_fail history_contacts "snap_0000001000.h5 against history.csv \(step 1000\): [0-9]+ contacts carrying a force, but history.csv's contacts is 999"
grep -q "snap_0000002000.h5 against history.csv (step 2000): attribute e = .*, but history.csv has 0.5" \
  "$work/check_history_contacts.log" || fail "history_contacts: the void ratio is not compared"
grep -q "120 particles, but summary.json says the run has 121" "$work/check_history_contacts.log" ||
  fail "history_contacts: the disk count is not compared"

# Without h5py: exit 77.
no_h5py() {  # no_h5py SCRIPT ARGS...: runs SCRIPT with h5py made unimportable
  "$py" -c 'import runpy, sys; sys.modules["h5py"] = None; sys.argv = sys.argv[1:]; runpy.run_path(sys.argv[0], run_name="__main__")' "$@"
}
rc=0
no_h5py "$check" "$work/fake" > /dev/null || rc=$?
[ "$rc" = 77 ] || fail "check_snapshots.py without h5py: exit code $rc, not 77"

# 3. figures.py on the fake folder.
# shellcheck source=figure_checks.sh
. "$(dirname "$0")/figure_checks.sh"
run_figures() {  # run_figures LOG ARGS...
  local log=$1
  shift
  "$py" "$figures" "$@" > "$log" 2>&1 || { cat "$log"; fail "figures.py $*"; }
}

# Default strains 2, 5, 16 %: the snapshots at 2 % and 5 % (16 % is nearest to 5 %).
run_figures "$work/figures_fake.log" "$work/fake"
f=$work/fake/figures
png "$f" force_chains_0000001000.png force_chains_0000002000.png velocity_0000001000.png velocity_0000002000.png
s=$f/summary.txt
has "$s" '^== snapshots \[fake\]: 2 of 2 \(nearest in eps_a to 2 %, 5 %, 16 %\)'
has "$s" '^\[fake\] snapshot step 2000 \(.*nearest to 5 %, 16 %\): 120 disks, [0-9]+ contacts'
has "$s" '^\[fake\] snapshot step 1000: force chains: [0-9]+ contacts in compression, [1-9][0-9]* bonds in tension, largest \|fn\| = '
has "$s" 'bonds: [0-9]+ intact, [1-9][0-9]* broken \(tension [0-9]+, tension-shear [0-9]+, compression-shear [0-9]+\)'
has "$s" '^\[fake\] snapshot step 2000: velocity: rms \|v\| = .* affine fit L = '
cmp -s "$s" "$work/figures_fake.log" || fail "$s differs from what figures.py printed"

# One strain: only the snapshot nearest to it.
run_figures "$work/figures_one.log" "$work/fake" --snapshot-strains 0.045 --out "$work/fig_one"
png "$work/fig_one" force_chains_0000002000.png velocity_0000002000.png
[ ! -e "$work/fig_one/force_chains_0000001000.png" ] || fail "--snapshot-strains 0.045 also drew step 1000"

# No eps_a, no bonds: every snapshot, force chains in one panel. Two runs: the run's tag in the names.
run_figures "$work/figures_two.log" "$work/fake" "$work/plain" --out "$work/fig_two"
png "$work/fig_two" force_chains_plain_0000001000.png force_chains_plain_0000002000.png \
  velocity_plain_0000001000.png force_chains_fake_0000002000.png velocity_fake_0000001000.png
has "$work/fig_two/summary.txt" '^== snapshots \[plain\]: 2 of 2 \(all files, which have no eps_a\)'

# Nothing to draw: a folder without snapshots, and no h5py.
mkdir -p "$work/empty"
run_figures "$work/figures_empty.log" "$work/empty"
has "$work/figures_empty.log" '^skip: force chains, particle velocity field \[empty\]: no snapshots'
no_h5py "$figures" "$work/fake" --out "$work/fig_noh5" > "$work/figures_noh5.log" 2>&1 ||
  { cat "$work/figures_noh5.log"; fail "figures.py without h5py"; }
has "$work/figures_noh5.log" '^skip: force chains, particle velocity field: h5py is not installed'
rc=0
"$py" "$figures" "$work/fake" --snapshot-strains x,y > /dev/null 2>&1 || rc=$?
[ "$rc" = 2 ] || fail "figures.py --snapshot-strains x,y: exit code $rc, not 2"
echo "snapshots (Python side): all checks passed"
