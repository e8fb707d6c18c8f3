#!/usr/bin/env bash
# Work-precision of the study's tests (benchmarks/README.md, results in RESULTS.md): what each
# loading rate, time-step factor and equilibrium tolerance costs and what error it buys.
#
# Usage: benchmarks/run_precision.sh [--build DIR] [--work DIR] [--count N] [--np P] [--jobs J] [--quick]
#   defaults: build/release, /tmp/bdem-precision, N = 1000 disks, 1 rank per run, 2 runs at once
#
# Biaxial: the study's bonded biaxial test (scenes/study/biax_e28_rt20_s100.toml: e0 = 0.28,
# R_t = 20 kN/m, sigma_3 = 100 kPa, to 16 % axial strain) on N disks, at inertial numbers 1e-2,
# 3e-3, 1e-3 and 3e-4 (dt_factor 0.25) and at dt_factor 0.1, 0.25, 0.5 and 0.8 (I = 1e-3); the
# reference is I = 1e-4 at dt_factor 0.1. Each point runs the whole programme (generation,
# consolidation, bonding, isotropic 100 kPa, shear), so a dt_factor point also prepares its
# specimen at its own time step. Reported against the reference: peak q, q at 16 %, eps_v at
# 16 % and m at 16 %, with steps and wall time.
# Isotropic: the study's isotropic test (iso_e28_rt20: 25 kPa x 1.5^k to 10 MPa, unloading,
# reloading) on N disks with equilibrium tolerances (stress_tol, unbalanced_tol) scaled by 4, 2,
# 1 (the defaults 0.01, 0.005) and 0.5; the reference uses 0.25 x the defaults. Reported: the
# largest and the mean |e - e_ref| over the stages, with steps and wall time.
# The study's preparation friction (0.35 with rotation held, chosen for 5,000 disks) jams smaller
# specimens before e = 0.28; --prep-friction MU (default 0.2, which jams 1,000 disks at
# e = 0.279) replaces it in both scenes. A run that stops (a stage that does not converge) is
# listed with bdem's message instead of its errors.
# --quick: N = 300, two biaxial points and two tolerances (a smoke test of the script).
# --seeds "1 2 3": instead, the biaxial points once per specimen seed, to measure the spread
# between specimens beside the error: per seed, the reference is I = 1e-4 at dt_factor 0.25 (the
# same prepared specimen as the rate points, so that their difference is the rate's alone), the
# rate points I = 1e-2, 3e-3, 1e-3, 3e-4 at dt_factor 0.25, and dt_factor 0.1 and 0.5 at I = 1e-3
# (each of those prepares its own specimen at its own step). History rows about 400 per shear
# stage; the peak is also given as the running mean over 1 % of axial strain. No isotropic runs.
set -euo pipefail
# shellcheck source=lib.sh
. "$(dirname "$0")/lib.sh"
bench_init /tmp/bdem-precision 2,29
count=1000
np=1
jobs=2
quick=0
prep=0.2
seeds=""
quick_preset() { quick=1 count=300 prep=0.2; }
bench_parse --count=count --np=np --jobs=jobs --prep-friction=prep --quick+quick_preset --seeds=seeds -- "$@"
bdem="$build/drivers/bdem"
bench_mpi_env
mkdir -p "$work/scenes" "$work/runs"
biax="$root/scenes/study/biax_e28_rt20_s100.toml"
iso="$root/scenes/study/iso_e28_rt20.toml"
for f in "$biax" "$iso"; do
  grep -q '^count = 5000$' "$f" && grep -q '^dt_factor = 0.25$' "$f" ||
    { echo "run_precision.sh: $f no longer has 'count = 5000' and 'dt_factor = 0.25'" >&2; exit 1; }
done
for f in "$biax" "$iso"; do
  [ "$(grep -c '^friction = 0.35$' "$f")" = 2 ] ||
    { echo "run_precision.sh: $f no longer has two 'friction = 0.35' lines (generation, consolidation)" >&2; exit 1; }
done
grep -q '^inertial = 1e-3$' "$biax" || { echo "run_precision.sh: $biax has no 'inertial = 1e-3'" >&2; exit 1; }

grep -q '^seed = 1$' "$biax" && grep -q '^every = 2000$' "$biax" ||
  { echo "run_precision.sh: $biax no longer has 'seed = 1' and 'every = 2000'" >&2; exit 1; }

# biax NAME INERTIAL DT_FACTOR [SEED EVERY]; iso NAME TOL_SCALE
biax() {
  sed -e "s/^count = 5000$/count = $count/" -e "s/^dt_factor = 0.25$/dt_factor = $3/" -e "s/^friction = 0.35$/friction = $prep/" \
    -e "s/^inertial = 1e-3$/inertial = $2/" -e '/^snapshot_strains/d' -e "s/^seed = 1$/seed = ${4:-1}/" \
    -e "s/^every = 2000$/every = ${5:-2000}/" "$biax" > "$work/scenes/$1.toml"
}
# About 400 history rows over the shear stage: its steps scale as 1/(I dt_factor) (130,933 at
# I = 1e-3 and 0.25 on 1,000 disks).
every_for() { awk -v I="$1" -v f="$2" 'BEGIN { e = int(130933 * (1e-3 / I) * (0.25 / f) / 400); print (e < 10 ? 10 : e) }'; }
iso() {
  local st su
  st=$(awk -v s="$2" 'BEGIN { printf "%.6g", 0.01 * s }')
  su=$(awk -v s="$2" 'BEGIN { printf "%.6g", 0.005 * s }')
  sed -e "s/^count = 5000$/count = $count/" -e "s/^friction = 0.35$/friction = $prep/" \
    -e "/^kind = \"\\(consolidate\\|isotropic\\)\"$/a stress_tol = $st\\nunbalanced_tol = $su\\nmax_steps = 50000000" \
    "$iso" > "$work/scenes/$1.toml"
}
if [ -n "$seeds" ]; then
  for sd in $seeds; do
    for I in 1e-4 1e-2 3e-3 1e-3 3e-4; do biax "b_I${I}_f0.25_s$sd" "$I" 0.25 "$sd" "$(every_for "$I" 0.25)"; done
    for f in 0.1 0.5; do biax "b_I1e-3_f${f}_s$sd" 1e-3 "$f" "$sd" "$(every_for 1e-3 "$f")"; done
  done
elif [ "$quick" = 1 ]; then
  biax b_ref 1e-3 0.25
  biax b_I1e-2_f0.25 1e-2 0.25
  iso i_ref 0.5
  iso i_tol1 1
else
  biax b_ref 1e-4 0.1
  for I in 1e-2 3e-3 1e-3 3e-4; do biax "b_I${I}_f0.25" "$I" 0.25; done
  for f in 0.1 0.5 0.8; do biax "b_I1e-3_f$f" 1e-3 "$f"; done
  iso i_ref 0.25
  for s in 4 2 1 0.5; do iso "i_tol$s" "$s"; done
fi

run_one() {
  local scene="$1" name
  name="$(basename "${scene%.toml}")"
  # Done already, or stopped with a message (delete WORK/runs/NAME.err to run it again).
  if [ -f "$work/runs/$name/summary.json" ] || [ -s "$work/runs/$name.err" ]; then return; fi
  local args=(run "$scene" --out "$work/runs/$name" -q --overwrite)
  if [ "$np" = 1 ]; then "$bdem" "${args[@]}" 2> "$work/runs/$name.err"
  else mpirun -n "$np" "$bdem" "${args[@]}" 2> "$work/runs/$name.err"; fi
}
for scene in "$work"/scenes/*.toml; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  run_one "$scene" &
done
while [ "$(jobs -rp | wc -l)" -gt 0 ]; do wait -n || true; done

/usr/bin/python3 - "$work" <<'EOF' | tee "$work/results.md"
import csv, json, os, sys
work = sys.argv[1]
runs = os.path.join(work, "runs")

def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))

def summary(name):
    with open(os.path.join(runs, name, "summary.json")) as f:
        return json.load(f)

def biaxial(name):
    st = rows(os.path.join(runs, name, "stages.csv"))
    k = [i for i, r in enumerate(st) if r["kind"] == "biaxial"][0]
    a, b = int(st[k - 1]["steps"]), int(st[k]["steps"])
    h = [r for r in rows(os.path.join(runs, name, "history.csv")) if a < int(r["step"]) <= b]
    q = [float(r["q"]) for r in h]
    last = h[-1]
    return dict(peak=max(q), q16=float(last["q"]), ev16=float(last["eps_v"]), m16=float(last["m"]),
                ea=float(last["eps_a"]), steps=b - a)

def rel(x, r):
    return abs(x - r) / abs(r) if r else float("nan")

names = sorted(d for d in os.listdir(runs) if os.path.exists(os.path.join(runs, d, "summary.json")))
for d in sorted(os.listdir(runs)):
    err = os.path.join(runs, d + ".err")
    if os.path.isdir(os.path.join(runs, d)) and d not in names and os.path.exists(err):
        lines = [l.strip() for l in open(err) if l.strip()]
        print(f"{d}: did not finish: {lines[-1] if lines else '(no message)'}\n")
def running_peak(name):
    st = rows(os.path.join(runs, name, "stages.csv"))
    k = [i for i, r in enumerate(st) if r["kind"] == "biaxial"][0]
    a, b = int(st[k - 1]["steps"]), int(st[k]["steps"])
    h = [r for r in rows(os.path.join(runs, name, "history.csv")) if a < int(r["step"]) <= b]
    ea, q = [float(r["eps_a"]) for r in h], [float(r["q"]) for r in h]
    best = 0.0
    for x in ea:
        w = [qq for e, qq in zip(ea, q) if abs(e - x) <= 0.005]
        best = max(best, sum(w) / len(w))
    return best

seeded = sorted({n.rsplit("_s", 1)[0] for n in names if n.startswith("b_") and "_s" in n})
if seeded:
    import statistics
    seeds = sorted({n.rsplit("_s", 1)[1] for n in names if n.startswith("b_") and "_s" in n}, key=int)
    ref_key = "b_I1e-4_f0.25"
    def val(n):
        b = biaxial(n)
        b["rpeak"] = running_peak(n)
        b["wall"] = summary(n)["wall_seconds"]
        return b
    data = {(k, sd): val(f"{k}_s{sd}") for k in seeded for sd in seeds if f"{k}_s{sd}" in names}
    print(f"Biaxial, {summary(next(iter(n for n in names if '_s' in n)))['particles']} disks, seeds {' '.join(seeds)}; "
          f"mean (sample standard deviation) over the seeds; errors against the same seed's reference "
          f"({ref_key}: I = 1e-4, dt_factor 0.25), mean |error| over the seeds\n")
    print("| I | dt_factor | seeds | peak q, running mean (kPa) | its error | q16 (kPa) | its error | eps_v16 (%) | m16 | shear steps | wall s, mean |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    def ms(xs, scale=1.0):
        xs = [x * scale for x in xs]
        return f"{statistics.mean(xs):.4g} ({statistics.stdev(xs):.2g})" if len(xs) > 1 else f"{xs[0]:.4g}"
    order = [ref_key] + [k for k in seeded if k != ref_key]
    for k in order:
        have = [sd for sd in seeds if (k, sd) in data]
        if not have:
            continue
        v = [data[(k, sd)] for sd in have]
        errs_p = [rel(data[(k, sd)]["rpeak"], data[(ref_key, sd)]["rpeak"]) for sd in have if (ref_key, sd) in data]
        errs_q = [rel(data[(k, sd)]["q16"], data[(ref_key, sd)]["q16"]) for sd in have if (ref_key, sd) in data]
        I, f = k.split("_")[1][1:], k.split("_")[2][1:]
        ep = f"{100 * statistics.mean(errs_p):.1f} %" if k != ref_key and errs_p else "–"
        eq = f"{100 * statistics.mean(errs_q):.1f} %" if k != ref_key and errs_q else "–"
        print(f"| {I} | {f} | {len(have)} | {ms([x['rpeak'] for x in v], 1e-3)} | {ep} | {ms([x['q16'] for x in v], 1e-3)} | {eq} | "
              f"{ms([x['ev16'] for x in v], 100)} | {ms([x['m16'] for x in v])} | {int(statistics.mean(x['steps'] for x in v))} | "
              f"{statistics.mean(x['wall'] for x in v):.0f} |")
    print()

bn = [n for n in names if n.startswith("b_") and "_s" not in n]
if "b_ref" in bn:
    ref = biaxial("b_ref")
    sref = summary("b_ref")
    print(f"Biaxial, {sref['particles']} disks; reference b_ref: peak q = {ref['peak'] / 1e3:.4g} kPa, "
          f"q16 = {ref['q16'] / 1e3:.4g} kPa, eps_v16 = {100 * ref['ev16']:.4g} %, m16 = {ref['m16']:.4g}, "
          f"{ref['steps']} shear steps, {sref['wall_seconds']:.0f} s\n")
    print("| run | I | dt_factor | peak q err | q16 err | eps_v16 - ref (% strain) | m16 - ref | shear steps | wall s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in bn:
        b, s = biaxial(n), summary(n)
        parts = n.split("_")
        I = parts[1][1:] if n != "b_ref" else "ref"
        f = parts[2][1:] if n != "b_ref" else "ref"
        print(f"| {n} | {I} | {f} | {100 * rel(b['peak'], ref['peak']):.2f} % | {100 * rel(b['q16'], ref['q16']):.2f} % | "
              f"{100 * (b['ev16'] - ref['ev16']):+.3f} | {b['m16'] - ref['m16']:+.4f} | {b['steps']} | {s['wall_seconds']:.0f} |")
    print()
inn = [n for n in names if n.startswith("i_")]
if "i_ref" in inn:
    def es(n):
        return [(r["target"], float(r["e"])) for r in rows(os.path.join(runs, n, "stages.csv")) if r["kind"] == "isotropic"]
    ref = es("i_ref")
    print(f"Isotropic, {summary('i_ref')['particles']} disks; reference i_ref ({len(ref)} stages)\n")
    print("| run | tolerance scale | max abs(e - e_ref) | mean abs(e - e_ref) | steps | wall s |")
    print("|---|---|---|---|---|---|")
    for n in inn:
        e = es(n)
        if [t for t, _ in e] != [t for t, _ in ref]:
            print(f"| {n} | – | stages differ from the reference | | | |")
            continue
        d = [abs(a[1] - b[1]) for a, b in zip(e, ref)]
        s = summary(n)
        print(f"| {n} | {n[5:] if n != 'i_ref' else 'ref'} | {max(d):.2e} | {sum(d) / len(d):.2e} | {s['steps']} | {s['wall_seconds']:.0f} |")
EOF
echo "results in $work/results.md"
