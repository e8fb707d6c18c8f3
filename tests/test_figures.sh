#!/usr/bin/env bash
# tools/figures.py on real bdem output: the miniature study programme (tests/scenes/ucm_biaxial.toml),
# two copies of it at other confining stresses (strength envelope) and one with an isotropic
# loading-unloading-reloading programme instead of the shear (e-log p, yield, K).
# Checks that the figures exist and are PNGs, that summary.txt has the derived numbers, and that
# the peak q printed equals the largest history.csv q of the biaxial stage, found here with awk.
# Usage: test_figures.sh BDEM WORKDIR   (exit 77: no numpy/matplotlib, the test is skipped)
set -euo pipefail
bdem=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
py=/usr/bin/python3
figures="$root/tools/figures.py"
scene="$root/tests/scenes/ucm_biaxial.toml"

if ! "$py" -c 'import numpy, matplotlib' 2>/dev/null; then
  echo "skipped: $py cannot import numpy and matplotlib (apt-get install python3-numpy python3-matplotlib)"
  exit 77
fi

rm -rf "$work"
mkdir -p "$work/ompi"
# A fast single-rank start: an isolated singleton, no network transports.
export OMPI_MCA_ess_singleton_isolated=1 OMPI_MCA_btl=self OMPI_MCA_pml=ob1
export OMPI_MCA_mtl='^all' OMPI_MCA_osc='^all' OMPI_MCA_orte_tmpdir_base="$work/ompi"

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# Scene variants, made from the test scene so that they follow it.
grep -q '^pressures = \[100e3\]' "$scene" && grep -q '^confining = 100e3' "$scene" ||
  fail "$scene no longer has 'pressures = [100e3]' and 'confining = 100e3'; update this test"
for c in 50 200; do
  sed -e "s/^pressures = \[100e3\]/pressures = [${c}e3]/" -e "s/^confining = 100e3/confining = ${c}e3/" \
    "$scene" > "$work/ucm_c$c.toml"
done
# Isotropic only: drop the biaxial stage (a blank-line separated block), load, unload, reload.
awk 'BEGIN { RS = ""; ORS = "\n\n" } !/kind = "biaxial"/' "$scene" |
  sed -e 's/^pressures = \[100e3\]/pressures = [25e3, 50e3, 100e3, 200e3, 400e3, 800e3, 1.6e6, 800e3, 400e3, 800e3, 1.6e6, 3.2e6]/' \
    > "$work/ucm_iso.toml"
grep -q 'kind = "biaxial"' "$work/ucm_iso.toml" && fail "biaxial stage not removed from the isotropic scene"
# The same programme from a denser specimen (a lower preparation friction), and both unbonded: yield against e0 for each R_t.
grep -q '^void_ratio = 0.30$' "$work/ucm_iso.toml" || fail "$scene no longer has 'void_ratio = 0.30'; update this test"
sed -e 's/^void_ratio = 0.30$/void_ratio = 0.26/' -e 's/^friction = 0.3$/friction = 0.1/' "$work/ucm_iso.toml" > "$work/ucm_iso26.toml"
for v in iso iso26; do
  awk 'BEGIN { RS = ""; ORS = "\n\n" } !/kind = "bond"/' "$work/ucm_$v.toml" > "$work/ucm_${v}_rt0.toml"
done

run() {  # run NAME SCENE
  "$bdem" run "$2" --out "$work/$1" > "$work/$1.log" 2>&1 || { cat "$work/$1.log"; fail "bdem run $2"; }
}
run ucm "$scene"
run ucm_c50 "$work/ucm_c50.toml"
run ucm_c200 "$work/ucm_c200.toml"
run ucm_iso "$work/ucm_iso.toml"
for v in iso26 iso_rt0 iso26_rt0; do run "ucm_$v" "$work/ucm_$v.toml"; done

# shellcheck source=figure_checks.sh
. "$(dirname "$0")/figure_checks.sh"

# 1. One run: default folder OUTDIR/figures.
"$py" "$figures" "$work/ucm" > "$work/figures_ucm.log" || { cat "$work/figures_ucm.log"; fail "figures.py ucm"; }
f=$work/ucm/figures
png "$f" biaxial_curves.png biaxial_breakage_rate.png broken_bonds_map.png specimen_layers.png
s=$f/summary.txt
[ -s "$s" ] || fail "$s missing"
has "$s" '^\[ucm\] biaxial \(stage [0-9]+\): peak q = .* kPa \(.* Pa\) at eps_a = '
has "$s" 'at the last strain eps_a = .*: q = '
has "$s" 'peak of the running mean of q over 1 % of axial strain = [0-9.e+-]+ kPa at eps_a = '
has "$s" 'largest breakage rate r_m = '
has "$s" '^skip: strength envelope: '
has "$s" '^skip: force chains'
cmp -s "$s" "$work/figures_ucm.log" || fail "$s differs from what figures.py printed"

# The peak q, independently: the biaxial stage is the history rows after the previous stage's end step.
read -r start end < <(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "steps") c = i; next }
  { if ($2 == "biaxial") { print prev, $c; exit } prev = $c }' "$work/ucm/stages.csv")
[ -n "${end:-}" ] || fail "no biaxial row in stages.csv"
qmax=$(awk -F, -v a="$start" -v b="$end" '
  NR == 1 { for (i = 1; i <= NF; i++) if ($i == "q") c = i; next }
  $1 + 0 > a + 0 && $1 + 0 <= b + 0 { if (!n++ || $c + 0 > m) m = $c + 0 }
  END { if (!c || !n) exit 1; printf "%.17g\n", m }' "$work/ucm/history.csv") || fail "no q in history.csv"
printed=$(sed -nE 's/^\[ucm\] biaxial \(stage [0-9]+\): peak q = .* kPa \(([^ ]+) Pa\).*/\1/p' "$s")
[ -n "$printed" ] || fail "peak q not found in $s"
awk -v x="$printed" -v y="$qmax" 'BEGIN { exit !(x + 0 == y + 0) }' ||
  fail "peak q printed $printed Pa, history.csv max over steps $start..$end is $qmax Pa"
echo "peak q: printed $printed Pa = history.csv max $qmax Pa (steps $start..$end]"

# 2. Isotropic compression with unloading and reloading.
"$py" "$figures" "$work/ucm_iso" --out "$work/fig_iso" > "$work/figures_iso.log" ||
  { cat "$work/figures_iso.log"; fail "figures.py ucm_iso"; }
png "$work/fig_iso" isotropic_e_logp.png isotropic_coordination.png isotropic_breakage_ratio.png broken_bonds_map.png
s=$work/fig_iso/summary.txt
has "$s" 'branches: loading \(7 pts\), unloading \(3 pts\), reloading \(4 pts\)'
has "$s" '(primary yield stress p_y = [0-9.e+-]+ kPa)|(no yield point)'
has "$s" 'bulk modulus before yield K = dp/d eps_v = [0-9.e+-]+ MPa'
has "$s" '^skip: biaxial curves'
has "$s" '^skip: yield stress and bulk modulus against initial void ratio: '

# 2b. Isotropic runs of two initial void ratios, bonded and not: yield and K against e0.
"$py" "$figures" "$work"/ucm_iso "$work"/ucm_iso26 "$work"/ucm_iso_rt0 "$work"/ucm_iso26_rt0 --out "$work/fig_e0" \
  > "$work/figures_e0.log" || { cat "$work/figures_e0.log"; fail "figures.py (four isotropic runs)"; }
png "$work/fig_e0" isotropic_yield_e0.png isotropic_e_logp.png
s=$work/fig_e0/summary.txt
# Two e0 for each R_t, each with its own initial void ratio from stages.csv.
for rt in '0' '5'; do
  n=$(grep -cE "^  R_t = $rt kN/m: e0 = 0\.[0-9]+ \(target 0\.(3|26)\)" "$s" || true)
  [ "$n" = 2 ] || fail "expected 2 e0 lines for R_t = $rt kN/m in $s, found $n"
done
# The e0 printed is the consolidated state's void ratio: the e of the consolidate row of stages.csv.
e_cons=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "e") c = i; next } $2 == "consolidate" { print $c; exit }' \
  "$work/ucm_iso26_rt0/stages.csv")
printed=$(sed -nE 's/^  R_t = 0 kN\/m: e0 = ([0-9.]+) \(target 0\.26\).*/\1/p' "$s")
awk -v a="$e_cons" -v b="$printed" 'BEGIN { exit !(sprintf("%.4f", a) == b) }' ||
  fail "e0 printed $printed, consolidate row of stages.csv has e = $e_cons"

# A specimen that collapses in its first isotropic step (ucm_iso_rt0: loose, unbonded, friction
# and rotation released after the preparation) has only a bound on its yield stress: the first
# isotropic state's p. The bonded one of the same packing has a fitted knee.
read -r e_start e_first p_first < <(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "e") c = i; if ($i == "p") d = i }; next }
  $2 == "isotropic" { print prev, $c, $d; exit } { prev = $c }' "$work/ucm_iso_rt0/stages.csv")
awk -v a="$e_start" -v b="$e_first" 'BEGIN { exit !(a - b > 0.02) }' ||
  fail "ucm_iso_rt0 no longer collapses in its first step (e $e_start -> $e_first); the check below needs a run that does"
bound=$(sed -nE 's/^\[ucm_iso_rt0\] primary yield stress p_y = ([0-9.e+-]+) kPa at most: yield before the first isotropic stage.*/\1/p' "$s")
[ -n "$bound" ] || fail "no 'at most' yield bound for ucm_iso_rt0 in $s"
awk -v a="$bound" -v b="$p_first" 'BEGIN { d = a * 1e3 - b; exit !(d < 1e-4 * b && -d < 1e-4 * b) }' ||
  fail "yield bound $bound kPa is not the first isotropic p = $p_first Pa"
has "$s" '^\[ucm_iso_rt0\] bulk modulus before yield: not measured'
grep -q '^\[ucm_iso\] primary yield stress p_y = [0-9.e+-]* kPa (' "$s" || fail "bonded ucm_iso lost its fitted knee"
grep -q '^\[ucm_iso\] .*at most' "$s" && fail "bonded ucm_iso reported as collapsing"
grep -qE '^  R_t = 5 kN/m: e0 = .*p_y = .* >= ' "$s" || fail "no lower-bound increment over the bounded unbonded yield"

# 3. Three confining stresses of one R_t: a common folder by default, the envelope fitted.
"$py" "$figures" "$work/ucm_c50" "$work/ucm" "$work/ucm_c200" > "$work/figures_env.log" ||
  { cat "$work/figures_env.log"; fail "figures.py (three runs)"; }
f=$work/figures
png "$f" biaxial_curves.png envelope_pq.png broken_bonds_map_ucm_c50.png broken_bonds_map_ucm.png \
  broken_bonds_map_ucm_c200.png biaxial_breakage_rate_ucm.png
has "$f/summary.txt" 'peak envelope: cohesion c = [0-9.e+-]+ kPa, friction angle phi = [0-9.e+-]+ deg \(3 runs'
has "$f/summary.txt" 'running-mean peak envelope: cohesion c = [0-9.e+-]+ kPa, friction angle phi = [0-9.e+-]+ deg \(3 runs'
echo "figures: all checks passed"
