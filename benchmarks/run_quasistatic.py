#!/usr/bin/python3
"""Strength against the numerics: the study's biaxial test on 5,000-disk specimens at several
inertial numbers, local dampings and damping frames, several seeds each (benchmarks/RESULTS.md,
"Strengths that do not depend on the numerics").

Usage: benchmarks/run_quasistatic.py [--bdem BIN] [--work DIR] [--jobs N] [--seeds 1,2,5]
                                     [--count N] [--only NAME,...] [--rt 0,20] [--table]
       benchmarks/run_quasistatic.py --programme I [--seeds ...] [--table] ...
       benchmarks/run_quasistatic.py [--programme I] --table --figure PNG

Each seed's specimen is generated and consolidated once (the study scenes' preparation,
scenes/study/biax_e28_rt20_s100.toml), then bonded (R_t = 20 kN/m) or not (R_t = 0) and
compressed isotropically to 100 kPa, each of these once; every biaxial test starts from the end of
its isotropic stage ([start], docs/scene-format.md), so that the settings compared share the
specimen exactly. A run that has finished (summary.json) is not run again, and one that was stopped
continues from its newest checkpoint (one every 10 minutes, --resume-or-start), so the script
continues where it stopped. --table prints the tables from what has finished, without running.

The settings (SETTINGS below) are the defaults of the study scenes and one change each: the
inertial number, the local damping, the damping frame (from rest instead of the box's affine
field). For each: the peak deviator stress q (the largest value of q smoothed over 1 % of axial
strain) and where it comes, the residual q (its mean over 10-16 %), the volumetric strain at 16 %, the quasi-static measures of stages.csv, and the
run time; the mean and the sample standard deviation over the seeds.
"""
import argparse
import concurrent.futures as cf
import json
import os
import re
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

# name: (biaxial stage keys, which R_t, which seeds: None = all)
BASE = {"inertial": "3e-5", "local_damping": "0.7", "damping_frame": '"affine"', "servo_gain": "1.0",
        "ramp_strain": "0.01"}
PROGRAMME_RT = (0, 10, 20)  # kN/m
PROGRAMME_S3 = (50, 100)  # kPa
# In the order they are run for each specimen: the cheap faster rates first.
SETTINGS = {
    "I=1e-3": ({"inertial": "1e-3"}, None),
    "I=3e-4": ({"inertial": "3e-4"}, None),
    "I=1e-4": ({"inertial": "1e-4"}, None),
    "I=3e-5": ({}, None),
    "I=1.5e-5": ({"inertial": "1.5e-5"}, "first"),
    "alpha=0.3": ({"local_damping": "0.3"}, None),
    "alpha=0.3@1e-4": ({"local_damping": "0.3", "inertial": "1e-4"}, "first"),
    "alpha=0.1@1e-4": ({"local_damping": "0.1", "inertial": "1e-4"}, "first"),
    "frame=absolute": ({"damping_frame": '"absolute"'}, "first"),
}
WINDOW = 0.01  # axial strain over which q is smoothed before its peak is taken
RESIDUAL = (0.10, 0.16)  # axial strain window of the residual strength


def study_scene(rt, s3=100):
    with open(os.path.join(ROOT, "scenes", "study", f"biax_e28_rt{rt}_s{s3}.toml")) as f:
        return f.read()


def split_stages(text):
    """The scene's head (everything before the first [[stages]]) and its stages, as text."""
    parts = re.split(r"(?m)^\[\[stages\]\]\n", text)
    return parts[0], ["[[stages]]\n" + p for p in parts[1:]]


def with_keys(stage, keys):
    for k, v in keys.items():
        if re.search(rf"(?m)^{k}\s*=", stage):
            stage = re.sub(rf"(?m)^{k}\s*=.*$", f"{k} = {v}", stage)
        else:
            stage = stage.rstrip("\n") + f"\n{k} = {v}\n"
    return stage


def scene(rt, seed, count, upto, start=None, biaxial_keys=None, s3=100):
    head, stages = split_stages(study_scene(rt, s3))
    head = re.sub(r"(?m)^seed = .*$", f"seed = {seed}", head)
    head = re.sub(r"(?m)^count = .*$", f"count = {count}", head)
    head = re.sub(r"(?m)^every = .*$", "every = 500", head)
    stages = stages[:upto]
    if biaxial_keys is not None:
        stages[-1] = with_keys(stages[-1], biaxial_keys)
    text = head + "\n".join(s.rstrip("\n") + "\n" for s in stages)
    if start:
        text += f'\n[start]\nfrom = "{start[0]}"\nafter = "{start[1]}"\n'
    # A checkpoint every 10 minutes: a run stopped (a reboot, a kill) continues where it was.
    text += "\n[checkpoint]\nseconds = 600\n"
    return text


def runs(work, seeds, count):
    """(name, scene text, dependency) for every run, in an order that respects the dependencies."""
    out = []
    for seed in seeds:
        prep = os.path.join(work, f"prep_s{seed}")
        out.append((f"prep_s{seed}", scene(20, seed, count, 1), None))
        for rt, n in ((0, 2), (20, 3)):
            iso = f"iso_rt{rt}_s{seed}"
            out.append((iso, scene(rt, seed, count, n, (prep, "consolidate")), f"prep_s{seed}"))
            for name, (keys, which) in SETTINGS.items():
                if which == "first" and seed != seeds[0]:
                    continue
                k = dict(BASE)
                k.update(keys)
                out.append((f"biax_rt{rt}_s{seed}_{name}", scene(rt, seed, count, n + 1,
                                                                  (os.path.join(work, iso), "isotropic"), k), iso))
    return out


def programme_runs(work, seeds, count, inertial):
    """The study's biaxial programme at one inertial number: R_t 0, 10 and 20 kN/m, sigma_3 50 and
    100 kPa, every seed; each isotropic stage from its seed's preparation, each biaxial test from its
    isotropic stage. The settings are BASE's but for the inertial number."""
    out = []
    for seed in seeds:
        out.append((f"prep_s{seed}", scene(20, seed, count, 1), None))
        for rt in PROGRAMME_RT:
            n = 2 if rt == 0 else 3
            for s3 in PROGRAMME_S3:
                # The 100 kPa isotropic stages are those of the settings above.
                iso = f"iso_rt{rt}_s{seed}" if s3 == 100 else f"iso_rt{rt}_s{seed}_p{s3}"
                out.append((iso, scene(rt, seed, count, n, (os.path.join(work, f"prep_s{seed}"), "consolidate"),
                                       s3=s3), f"prep_s{seed}"))
                k = dict(BASE)
                k["inertial"] = inertial
                out.append((programme_name(rt, s3, seed, inertial),
                            scene(rt, seed, count, n + 1, (os.path.join(work, iso), "isotropic"), k, s3), iso))
    # Each run once (the preparations and the 100 kPa isotropic stages are shared).
    seen, unique = set(), []
    for r in out:
        if r[0] not in seen:
            seen.add(r[0])
            unique.append(r)
    return unique


def programme_name(rt, s3, seed, inertial):
    # At 100 kPa with R_t 0 or 20 the test is the one of the settings above (the same scene).
    if s3 == 100 and rt in (0, 20):
        return f"biax_rt{rt}_s{seed}_I={inertial}"
    return f"prog_rt{rt}_p{s3}_s{seed}_I={inertial}"


def run_one(bdem, work, name, text):
    d = os.path.join(work, name)
    if os.path.exists(os.path.join(d, "summary.json")):
        return name, "done before"
    sc = os.path.join(work, name + ".toml")
    with open(sc, "w") as f:
        f.write(text)
    t0 = time.time()
    r = subprocess.run([bdem, "run", sc, "--out", d, "--resume-or-start", "-q"], capture_output=True, text=True)
    if r.returncode == 2 and os.path.exists(os.path.join(d, "history.csv")):
        # An unfinished run this bdem does not continue (an earlier version of this script's
        # scene, a checkpoint of an older schema): run it anew.
        r = subprocess.run([bdem, "run", sc, "--out", d, "--overwrite", "-q"], capture_output=True, text=True)
    with open(os.path.join(work, name + ".log"), "w") as f:
        f.write(r.stdout + r.stderr + f"\nexit {r.returncode} wall {time.time() - t0:.1f}\n")
    return name, f"exit {r.returncode} in {time.time() - t0:.0f} s"


def ms(v, f="{:.1f}"):
    """The mean ± sample standard deviation of v (one value as it is, none as a dash)."""
    if not v:
        return "–"
    if len(v) == 1:
        return f.format(v[0])
    return (f + " ± " + f).format(statistics.mean(v), statistics.stdev(v))


def biaxial_stage(work, name):
    """A finished run's history rows of its last (biaxial) stage, its stages.csv rows, and q
    smoothed over WINDOW of axial strain (a 5,000-disk specimen's q fluctuates by several per cent
    from row to row; its largest fluctuation is no strength); None if the run has not finished."""
    d = os.path.join(work, name)
    if not os.path.exists(os.path.join(d, "summary.json")):
        return None
    h = np.genfromtxt(os.path.join(d, "history.csv"), delimiter=",", names=True)
    st = np.atleast_1d(np.genfromtxt(os.path.join(d, "stages.csv"), delimiter=",", names=True, dtype=None,
                                     encoding=None))
    h = h[(h["step"] > st["steps"][-2]) & (h["step"] <= st["steps"][-1])]
    eps = h["eps_a"]
    smooth = np.array([h["q"][np.abs(eps - e) <= WINDOW / 2].mean() for e in eps])
    return h, st, smooth


def measure(work, name):
    got = biaxial_stage(work, name)
    if got is None:
        return None
    h, st, smooth = got
    b = st[-1]
    eps, q = h["eps_a"], h["q"]
    # The peak of the smoothed curve, and the mean over the residual window RESIDUAL.
    ok = (eps >= WINDOW / 2) & (eps <= eps[-1] - WINDOW / 2)
    k = np.flatnonzero(ok)[np.argmax(smooth[ok])]
    res = (eps >= RESIDUAL[0]) & (eps <= RESIDUAL[1])
    with open(os.path.join(work, name, "summary.json")) as f:
        summ = json.load(f)
    p_smooth = h["p"][np.abs(eps - eps[k]) <= WINDOW / 2].mean()
    return {"peak": smooth[k] / 1e3, "at": 100 * eps[k], "res": q[res].mean() / 1e3, "p_peak": p_smooth / 1e3,
            "p_res": h["p"][res].mean() / 1e3, "ev16": 100 * h["eps_v"][-1],
            "unb": b["unbalanced_mean"], "ke": b["ke_ratio_mean"], "servo": 100 * b["servo_rms"],
            "servo_max": 100 * b["servo_max"], "drift": 100 * b["drift_rms"], "m": b["m"],
            "steps": int(b["steps"] - st["steps"][-2]), "wall": summ["wall_seconds"]}


def table(work, seeds):
    lines = []
    for rt in (0, 20):
        lines.append(f"\nR_t = {rt} kN/m, sigma_3 = 100 kPa (mean ± standard deviation over the seeds; n seeds)\n")
        lines.append("| setting | n | peak q (kPa) | at eps_a (%) | q over 10-16 % (kPa) | eps_v at 16 % (%) | unbalanced | KE ratio | "
                     "servo rms / max (%) | drift rms (%) | m at 16 % | steps | run time (s) |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for name in SETTINGS:
            rs = [m for s in seeds if (m := measure(work, f"biax_rt{rt}_s{s}_{name}"))]
            col = lambda k: [r[k] for r in rs]
            lines.append(f"| {name} | {len(rs)} | {ms(col('peak'))} | {ms(col('at'))} | {ms(col('res'))} | {ms(col('ev16'), '{:.2f}')} | "
                         f"{ms(col('unb'), '{:.4f}')} | {ms(col('ke'), '{:.2f}')} | "
                         f"{ms(col('servo'), '{:.2f}')} / {ms(col('servo_max'), '{:.1f}')} | {ms(col('drift'))} | "
                         f"{ms(col('m'), '{:.3f}') if rt else '–'} | {ms(col('steps'), '{:.0f}')} | "
                         f"{ms(col('wall'), '{:.0f}')} |")
    return "\n".join(lines)


def curves(work, name):
    """eps_a (%), q (kPa) smoothed over WINDOW, eps_v (%) of a finished run's biaxial stage, or None."""
    got = biaxial_stage(work, name)
    if got is None:
        return None
    h, _, smooth = got
    return 100 * h["eps_a"], smooth / 1e3, 100 * h["eps_v"]


GRID = np.linspace(0.5, 15.5, 151)  # axial strain (%) on which the seeds' curves are averaged


def figure_settings(work, seeds, path):
    """q and eps_v against eps_a for every inertial number (first seed), and peak q against run time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rates = [n for n in SETTINGS if n.startswith("I=")]
    fig, ax = plt.subplots(2, 3, figsize=(15, 8.5))
    for row, rt in enumerate((0, 20)):
        cmap = plt.get_cmap("viridis")
        for i, name in enumerate(rates):
            c = curves(work, f"biax_rt{rt}_s{seeds[0]}_{name}")
            if c is None:
                continue
            col = cmap(i / max(1, len(rates) - 1))
            ax[row, 0].plot(c[0], c[1], color=col, label=name.replace("I=", "I = "))
            ax[row, 1].plot(c[0], c[2], color=col, label=name.replace("I=", "I = "))
        for name, mk in (("alpha=0.3", "s"), ("frame=absolute", "^")):
            c = curves(work, f"biax_rt{rt}_s{seeds[0]}_{name}")
            if c is not None:
                ax[row, 0].plot(c[0], c[1], "k--", lw=0.8, label=f"{name} (I = {BASE['inertial']})")
        for name in SETTINGS:
            rs = [m for s in seeds if (m := measure(work, f"biax_rt{rt}_s{s}_{name}"))]
            for r in rs:
                ax[row, 2].plot(r["wall"], r["peak"], "o" if name.startswith("I=") else "s",
                                color="C0" if name.startswith("I=") else "C1")
            if rs and name.startswith("I="):
                ax[row, 2].annotate(name.replace("I=", ""), (rs[0]["wall"], rs[0]["peak"]), fontsize=8,
                                    xytext=(4, 4), textcoords="offset points")
        ax[row, 0].set_ylabel(f"R_t = {rt} kN/m\nq (kPa), mean over 1 % of axial strain")
        ax[row, 1].set_ylabel("volumetric strain (%) (+ contraction)")
        ax[row, 2].set_ylabel("peak q (kPa)")
        ax[row, 2].set_xscale("log")
        ax[row, 0].legend(fontsize=8)
    for a in ax[1]:
        a.set_xlabel("axial strain (%)")
    ax[1, 2].set_xlabel("run time (s, one rank)")
    ax[0, 0].set_title(f"seed {seeds[0]}, sigma_3 = 100 kPa")
    ax[0, 2].set_title("peak q against run time (o: I, s: damping)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"{path}: written")


def figure_programme(work, seeds, inertial, path):
    """The programme's q and eps_v against eps_a: the seeds' mean and their spread (one standard
    deviation), one colour for each R_t, solid 100 kPa, dashed 50 kPa."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(13, 5))
    for ci, rt in enumerate(PROGRAMME_RT):
        for s3, ls in zip(PROGRAMME_S3, ("--", "-")):
            cs = [c for s in seeds if (c := curves(work, programme_name(rt, s3, s, inertial)))]
            if not cs:
                continue
            for k, a in ((1, ax[0]), (2, ax[1])):
                ys = np.array([np.interp(GRID, c[0], c[k]) for c in cs])
                m = ys.mean(axis=0)
                a.plot(GRID, m, ls, color=f"C{ci}", label=f"R_t = {rt} kN/m, {s3} kPa (n = {len(cs)})")
                if len(cs) > 1:
                    sd = ys.std(axis=0, ddof=1)
                    a.fill_between(GRID, m - sd, m + sd, color=f"C{ci}", alpha=0.15, lw=0)
    ax[0].set_ylabel("q (kPa), mean over 1 % of axial strain")
    ax[1].set_ylabel("volumetric strain (%) (+ contraction)")
    for a in ax:
        a.set_xlabel("axial strain (%)")
    ax[0].legend(fontsize=8)
    ax[0].set_title(f"I = {inertial}: mean of the seeds, band one standard deviation")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"{path}: written")


def programme_table(work, seeds, inertial):
    lines = [f"\nThe programme at I = {inertial} (mean ± standard deviation over the seeds; n seeds)\n",
             "| R_t (kN/m) | sigma_3 (kPa) | n | peak q (kPa) | at eps_a (%) | q over 10-16 % (kPa) | "
             "eps_v at 16 % (%) | m at 16 % | unbalanced | KE ratio | servo rms / max (%) | drift rms (%) | "
             "run time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    fits = []
    for rt in PROGRAMME_RT:
        per_seed = {}
        for s3 in PROGRAMME_S3:
            rs = []
            for seed in seeds:
                m = measure(work, programme_name(rt, s3, seed, inertial))
                if m:
                    rs.append(m)
                    per_seed.setdefault(seed, {})[s3] = m
            col = lambda k: [r[k] for r in rs]
            lines.append(f"| {rt} | {s3} | {len(rs)} | {ms(col('peak'))} | {ms(col('at'))} | {ms(col('res'))} | "
                         f"{ms(col('ev16'), '{:.2f}')} | {ms(col('m'), '{:.3f}') if rt else '–'} | "
                         f"{ms(col('unb'), '{:.4f}')} | {ms(col('ke'), '{:.2f}')} | "
                         f"{ms(col('servo'), '{:.2f}')} / {ms(col('servo_max'), '{:.1f}')} | {ms(col('drift'))} | "
                         f"{ms(col('wall'), '{:.0f}')} |")
        # The Mohr-Coulomb envelope q = c cos(phi) + p sin(phi) through each seed's two states.
        env = {"peak": [], "res": []}
        for seed, by in per_seed.items():
            if len(by) < 2:
                continue
            lo, hi = by[min(PROGRAMME_S3)], by[max(PROGRAMME_S3)]
            for which, pk, qk in (("peak", "p_peak", "peak"), ("res", "p_res", "res")):
                sin_phi = (hi[qk] - lo[qk]) / (hi[pk] - lo[pk])
                if abs(sin_phi) < 1:
                    phi = np.arcsin(sin_phi)
                    env[which].append((float((hi[qk] - hi[pk] * sin_phi) / np.cos(phi)), float(np.degrees(phi))))
        fits.append((rt, env))
    lines += ["\nMohr-Coulomb envelopes through each seed's two confining stresses (mean ± standard deviation "
              "over the seeds)\n", "| R_t (kN/m) | n | peak: c (kPa) | peak: phi (deg) | residual: c (kPa) | "
              "residual: phi (deg) |", "|---|---|---|---|---|---|"]
    for rt, env in fits:
        pc, pf = [c for c, _ in env["peak"]], [f for _, f in env["peak"]]
        rc, rf = [c for c, _ in env["res"]], [f for _, f in env["res"]]
        lines.append(f"| {rt} | {len(pc)} | {ms(pc)} | {ms(pf)} | {ms(rc)} | {ms(rf)} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bdem", default=os.path.join(ROOT, "build", "release", "drivers", "bdem"))
    ap.add_argument("--work", default="/tmp/bdem-quasistatic")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seeds", default="1,2,5")
    ap.add_argument("--count", type=int, default=5000)
    ap.add_argument("--only", default="", help="comma-separated settings to run (default: all)")
    ap.add_argument("--rt", default="0,20", help="comma-separated R_t (kN/m) to run: 0, 20 or both")
    ap.add_argument("--programme", metavar="I", default="",
                    help="run the study's programme (R_t 0/10/20, sigma_3 50/100 kPa) at this inertial number")
    ap.add_argument("--table", action="store_true")
    ap.add_argument("--figure", metavar="PNG", help="with --table: draw the curves (the settings' or the programme's)")
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    os.makedirs(a.work, exist_ok=True)
    if not a.table:
        plan = runs(a.work, seeds, a.count) if not a.programme else programme_runs(a.work, seeds, a.count,
                                                                                     a.programme)
        if a.only and not a.programme:
            keep = set(a.only.split(","))
            plan = [r for r in plan if not r[0].startswith("biax") or r[0].split("_", 3)[3] in keep]
        if not a.programme:
            rts = {f"rt{r}" for r in a.rt.split(",")}
            plan = [r for r in plan if r[0].startswith("prep") or r[0].split("_")[1] in rts]
        done = {}
        with cf.ThreadPoolExecutor(a.jobs) as pool:
            pending = {}
            queue = list(plan)
            while queue or pending:
                for r in list(queue):
                    if len(pending) >= a.jobs:
                        break
                    if r[2] is None or done.get(r[2]) is True:
                        queue.remove(r)
                        pending[pool.submit(run_one, a.bdem, a.work, r[0], r[1])] = r[0]
                    elif done.get(r[2]) is False:
                        queue.remove(r)
                        done[r[0]] = False
                        print(f"{r[0]}: skipped ({r[2]} failed)", flush=True)
                if not pending:
                    break
                fin, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                for f in fin:
                    name, msg = f.result()
                    del pending[f]
                    done[name] = msg == "done before" or msg.startswith("exit 0")
                    print(f"{name}: {msg}", flush=True)
    print(table(a.work, seeds) if not a.programme else programme_table(a.work, seeds, a.programme))
    if a.figure:
        if a.programme:
            figure_programme(a.work, seeds, a.programme, a.figure)
        else:
            figure_settings(a.work, seeds, a.figure)


if __name__ == "__main__":
    sys.exit(main())
