#!/usr/bin/env bash
# Checkpoint write and read times and file sizes (benchmarks/README.md, results in RESULTS.md).
#
# Usage: benchmarks/run_checkpoint.sh [--build DIR] [--work DIR] [--sizes "..."] [--ranks "..."] [--repeat R]
#   defaults: build/release, /tmp/bdem-ckpt, sizes "1000000", ranks "1 2", repeat 3
# For every size (a multiple of 5000) a fully bonded dense packing (every contact bonded, so the
# contact and bond tables are at their largest) runs 2 steps with a checkpoint after the first;
# the run then continues from that checkpoint. summary.json gives the write time
# (checkpoint_seconds: gathering into global order, the collective HDF5 write, fsync and
# rename) and the read time (restart_read_seconds: reading and verifying every table, the
# partition, and rebuilding ghosts and the pair table). The best of R repetitions is reported,
# per million particles, with the file size.
set -euo pipefail
# shellcheck source=lib.sh
. "$(dirname "$0")/lib.sh"
bench_init /tmp/bdem-ckpt 2,12
sizes="1000000"
ranks="1 2"
repeat=3
bench_parse --sizes=sizes --ranks=ranks --repeat=repeat -- "$@"
bdem="$build/drivers/bdem"
bench_mpi_env
mkdir -p "$work/packings"
# shellcheck disable=SC2086
"$root/tools/make_packing.sh" --build "$build" "$work/packings" $sizes >/dev/null
json() { grep -o "\"$2\": [0-9.e+-]*" "$1" | awk '{print $2}'; }
echo "size,ranks,rep,write_s,read_s,file_bytes,contacts,bonds" >"$work/raw.csv"
for n in $sizes; do
  packing="$work/packings/packing_$n.csv"
  read -r _ _ x0 y0 x1 y1 < <(head -1 "$packing")
  scene="$work/ckpt_$n.toml"
  cat >"$scene" <<EOT
# Checkpoint benchmark: $n disks, every contact bonded (benchmarks/run_checkpoint.sh)
[packing]
file = "$packing"
[box]
xmin = $x0
ymin = $y0
xmax = $x1
ymax = $y1
[bond]
all_contacts = true
Rt = 20e3
[damping]
local = 0.7
[run]
steps = 2
[output]
every = 1000000000
[checkpoint]
every = 1
seconds = 0
EOT
  for np in $ranks; do
    for ((rep = 1; rep <= repeat; rep++)); do
      d="$work/runs/${n}_np${np}_r$rep"
      rm -rf "$d"
      mkdir -p "$d"
      "$(command -v mpirun)" -n "$np" "$bdem" run "$scene" --out "$d/out" -q
      ck="$d/out/checkpoints/ckpt_0000000001.h5"
      write=$(json "$d/out/summary.json" checkpoint_seconds)
      "$(command -v mpirun)" -n "$np" "$bdem" run "$scene" --restart "$ck" --out "$d/out" -q
      read_s=$(json "$d/out/summary.json" restart_read_seconds)
      info=$("$bdem" info "$ck")
      contacts=$(echo "$info" | grep -o 'contacts [0-9]*' | awk '{print $2}')
      bonds=$(echo "$info" | grep -o 'bonds [0-9]*' | awk '{print $2}')
      echo "$n,$np,$rep,$write,$read_s,$(stat -c %s "$ck"),$contacts,$bonds" | tee -a "$work/raw.csv"
    done
  done
done
/usr/bin/python3 - "$work/raw.csv" <<'EOPY' | tee "$work/results.md"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
best = {}
for r in rows:
    k = (int(r["size"]), int(r["ranks"]))
    w, rd = float(r["write_s"]), float(r["read_s"])
    b = best.setdefault(k, dict(w=w, r=rd, bytes=int(r["file_bytes"]), c=r["contacts"], b=r["bonds"]))
    b["w"], b["r"] = min(b["w"], w), min(b["r"], rd)
print("| disks | ranks | contacts | bonds | file (MB) | B/disk | write (s) | read + rebuild (s) | write s per 1e6 | read s per 1e6 |")
print("|---|---|---|---|---|---|---|---|---|---|")
for (n, np), b in sorted(best.items()):
    m = n / 1e6
    print(f"| {n:,} | {np} | {int(b['c']):,} | {int(b['b']):,} | {b['bytes'] / 1e6:.1f} | {b['bytes'] / n:.0f} | "
          f"{b['w']:.3f} | {b['r']:.3f} | {b['w'] / m:.3f} | {b['r'] / m:.3f} |")
EOPY
