#!/usr/bin/env python3
"""Summarises the runs of benchmarks/run_throughput.sh into WORK/raw.csv and WORK/results.md.

Usage: benchmarks/summarize.py WORK "SIZES"
Every measurement is repeated; rates are the best repetition (the least disturbed by other
processes), memory the largest.
"""
import csv
import json
import os
import re
import sys

work, sizes = sys.argv[1], [int(s) for s in sys.argv[2].split()]
runs = os.path.join(work, "runs")


def time_v(path):
    """Elapsed seconds, peak RSS (KiB) and user + system seconds from /usr/bin/time -v."""
    text = open(path).read()
    el = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", text).group(1)
    secs = 0.0
    for part in el.split(":"):
        secs = 60 * secs + float(part)
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", text).group(1))
    cpu = float(re.search(r"User time \(seconds\): (\S+)", text).group(1)) + \
        float(re.search(r"System time \(seconds\): (\S+)", text).group(1))
    return secs, rss, cpu


rows = []
for name in sorted(os.listdir(runs)):
    m = re.fullmatch(r"(\d+)_(unbonded|bonded|unbonded-shuffled)_(bdem|core)_(\d+)_r(\d+)", name)
    if not m:
        continue
    n, mode, tool, rep = int(m[1]), m[2], m[3], int(m[5])
    d = os.path.join(runs, name)
    try:
        elapsed, rss, cpu = time_v(os.path.join(d, "time.txt"))
        busy = float(open(os.path.join(d, "busy.txt")).read())
        if tool == "bdem":
            s = json.load(open(os.path.join(d, "out", "summary.json")))
            loop = s.get("step_loop_seconds")
            row = dict(steps=s["steps"], rate=s["particle_steps_per_second"], wall_seconds=s["wall_seconds"],
                       loop_seconds=loop if loop is not None else "",
                       setup_seconds=s["wall_seconds"] - loop if loop is not None else "",
                       rebuilds=s.get("neighbour_rebuilds", ""), bonds=s.get("bonds_formed", ""))
        else:
            s = json.load(open(os.path.join(d, "core.json")))
            ph = s["phase_seconds"]
            row = dict(steps=s["steps"], warmup=s["warmup"], chunk=s["chunk"], rate=s["particle_steps_per_second"],
                       best_chunk=s["best_chunk_particle_steps_per_second"],
                       median_chunk=s["median_chunk_particle_steps_per_second"],
                       cpu_rate=s["particle_steps_per_cpu_second"],
                       rate_norebuild=s["particle_steps_per_second_without_rebuilds"],
                       wall_seconds=s["setup_seconds"] + s["step_seconds"], loop_seconds=s["step_seconds"],
                       setup_seconds=s["setup_seconds"], load_seconds=s["load_seconds"],
                       first_rebuild=s["first_rebuild_seconds"], cheapest_rebuild=s["cheapest_rebuild_seconds"],
                       rebuilds=s["rebuilds"], bonds=s["bonds_formed"], kick_drift=ph["kick_drift"],
                       rebuild=ph["rebuild"], compute_forces=ph["compute_forces"], kick=ph["kick"],
                       pairs=s["pairs"], coordination=s["coordination"], bonds_intact=s["bonds_intact"],
                       bpp_particles=s["bytes_per_particle_particles"], bpp_pairs=s["bytes_per_particle_pairs"])
    except (OSError, KeyError, ValueError, AttributeError) as e:
        print(f"summarize.py: skipping {name}: {e}", file=sys.stderr)
        continue
    row.update(size=n, mode=mode, tool=tool, rep=rep, busy=busy, elapsed_seconds=elapsed, cpu_seconds=cpu,
               peak_rss_kib=rss)
    rows.append(row)

cols = ["size", "mode", "tool", "rep", "busy", "steps", "warmup", "chunk", "rate", "best_chunk", "median_chunk",
        "cpu_rate", "rate_norebuild", "wall_seconds", "loop_seconds", "setup_seconds", "load_seconds",
        "elapsed_seconds", "cpu_seconds", "peak_rss_kib", "rebuilds", "first_rebuild", "cheapest_rebuild", "bonds",
        "kick_drift", "rebuild", "compute_forces", "kick", "pairs", "coordination", "bonds_intact", "bpp_particles",
        "bpp_pairs"]
with open(os.path.join(work, "raw.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=cols)
    w.writeheader()
    for r in rows:
        w.writerow(r)


def sel(n, mode, tool):
    return [r for r in rows if r["size"] == n and r["mode"] == mode and r["tool"] == tool]


def best(rs, key):
    return max(r[key] for r in rs)


head = ["| disks | bonds | steady, engine (fastest chunk) | engine, median chunk | engine, all timed steps "
        "| `bdem run` (summary.json) | rebuilds / 1000 steps | one rebuild (s; in steps) | setup s (+ load s) "
        "| others busy (cores) |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
phase = ["| disks | bonds | pairs in table | coordination | intact bonds | kick_drift | rebuild | compute_forces "
         "| kick | us/step (fastest chunk) |",
         "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
mem = ["| disks | bonds | peak RSS of `bdem run` (MiB) | RSS / disk (bytes) | engine arrays per disk "
       "(particle + pair arrays, bytes) |",
       "|---:|---|---:|---:|---:|"]
rss_by = {}
for n in sizes:
    for mode in ("unbonded", "bonded"):
        b, c = sel(n, mode, "bdem"), sel(n, mode, "core")
        if not b or not c:
            continue
        steady = best(c, "best_chunk")
        timed = sum(r["steps"] for r in c)
        rb = sum(r["rebuilds"] for r in c)
        cheap = min((r["cheapest_rebuild"] for r in c if r["rebuilds"]), default=0.0)
        in_steps = cheap * steady / n
        setup = min(r["setup_seconds"] for r in b) if all(r["setup_seconds"] != "" for r in b) else float("nan")
        busy = [r["busy"] for r in b + c]
        head.append(f"| {n} | {mode} | {steady:.3g} | {best(c, 'median_chunk'):.3g} | {best(c, 'rate'):.3g} "
                    f"| {best(b, 'rate'):.3g} | {1000 * rb / timed:.1f} | {cheap:.3g}; {in_steps:.0f} "
                    f"| {setup:.2f} + {min(r['load_seconds'] for r in c):.2f} | {min(busy):.2f}-{max(busy):.2f} |")
        bc = max(c, key=lambda r: r["best_chunk"])
        tot = bc["kick_drift"] + bc["rebuild"] + bc["compute_forces"] + bc["kick"]
        pc = lambda k: f"{100 * bc[k] / tot:.0f}%"
        phase.append(f"| {n} | {mode} | {bc['pairs']} | {bc['coordination']:.2f} | {bc['bonds_intact']} "
                     f"| {pc('kick_drift')} | {pc('rebuild')} | {pc('compute_forces')} | {pc('kick')} "
                     f"| {1e6 * n / steady:.0f} |")
        rss = max(r["peak_rss_kib"] for r in b)
        rss_by[(n, mode)] = rss
        mem.append(f"| {n} | {mode} | {rss / 1024:.1f} | {1024 * rss / n:.0f} "
                   f"| {bc['bpp_particles']:.0f} + {bc['bpp_pairs']:.0f} |")
for mode in ("unbonded", "bonded"):
    have = sorted(n for (n, m) in rss_by if m == mode)
    if len(have) >= 2:
        a, z = have[0], have[-1]
        mem.append(f"| {a} to {z} | {mode} | (marginal) | {1024 * (rss_by[(z, mode)] - rss_by[(a, mode)]) / (z - a):.0f} "
                   "| |")
order = ["| disks | spatial order | shuffled | slowdown |", "|---:|---:|---:|---:|"]
for n in sizes:
    a, z = sel(n, "unbonded", "core"), sel(n, "unbonded-shuffled", "core")
    if a and z:
        order.append(f"| {n} | {best(a, 'best_chunk'):.3g} | {best(z, 'best_chunk'):.3g} "
                     f"| {best(a, 'best_chunk') / best(z, 'best_chunk'):.2f}x |")

text = ["Particle-steps per second, one rank (best of the repetitions):", ""] + head
text += ["", "Engine phases (share of the timed steps of the repetition with the fastest chunk):", ""] + phase
text += ["", "Memory:", ""] + mem
if len(order) > 2:
    text += ["", "Storage order (engine, unbonded, fastest chunk, particle-steps/s):", ""] + order
with open(os.path.join(work, "results.md"), "w") as f:
    f.write("\n".join(text) + "\n")
print("\n".join(text))
