#!/usr/bin/python3
"""Draws the study's figures from bdem output folders (docs/figures.md).

Usage: /usr/bin/python3 tools/figures.py OUTDIR [OUTDIR ...] [--out FIGDIR] [--rate-step 0.002]
                                        [--snapshot-strains 0.02,0.05,0.16] [--dpi 150]

Reads history.csv, stages.csv, breakage.csv, final.csv, specimen.csv and scene.resolved.toml
of each run, draws what their data support (isotropic compression, biaxial curves, breakage
rate, strength envelope, broken-bond map), skips the rest with a one-line note, prints every
number it derives and writes them to FIGDIR/summary.txt. FIGDIR defaults to OUTDIR/figures for
one run and to <common parent of the runs>/figures for several.

From the HDF5 snapshots OUTDIR/snapshots/*.h5 (docs/snapshots.md) it also draws, for chosen
snapshots, the force chains with the broken-bond map over them (force_chains_STEP.png) and the
particle velocity field, whole and relative to the best affine field (velocity_STEP.png). The
snapshots are all files, or, when they carry eps_a, those nearest to --snapshot-strains.

Needs the standard library, numpy and matplotlib (Agg backend), and h5py for the snapshot
figures (skipped without it): use Debian's /usr/bin/python3. The readers are in bdem_data.py, the
measures in analysis.py and the figures in plots/, beside this file.
"""
import argparse
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plots import biaxial, bond_map, envelope, isotropic, snapshots, specimen  # noqa: E402
from plots.common import Figures, Report, StudyRun  # noqa: E402


def make_tags(paths):
    base = [re.sub(r"[^A-Za-z0-9_.+-]", "_", os.path.basename(os.path.normpath(p)) or "run") for p in paths]
    tags = []
    for i, b in enumerate(base):
        tags.append(b if base.count(b) == 1 else f"{b}_{i + 1}")
    return tags


def main(argv=None):
    ap = argparse.ArgumentParser(description="Figures of the study from bdem output folders (docs/figures.md).")
    ap.add_argument("outdirs", nargs="+", metavar="OUTDIR", help="bdem output folder(s)")
    ap.add_argument("--out", metavar="FIGDIR",
                    help="figure folder (default OUTDIR/figures for one run, <common parent>/figures for several)")
    ap.add_argument("--rate-step", type=float, default=0.002,
                    help="axial-strain increment of the breakage rate (default 0.002 = 0.2 %%)")
    ap.add_argument("--snapshot-strains", default="0.02,0.05,0.16", metavar="E1,E2,...",
                    help="axial strains whose nearest snapshots are drawn, when the snapshots carry eps_a "
                         "(default 0.02,0.05,0.16); 'all' draws every snapshot")
    ap.add_argument("--smooth", type=float, default=0.01, metavar="W",
                    help="axial-strain window of the running mean of q whose peak is also reported "
                         "(default 0.01 = 1 %%; 0: none)")
    ap.add_argument("--dpi", type=int, default=150)
    a = ap.parse_args(argv)
    if not a.smooth >= 0:
        print("figures.py: --smooth must be >= 0", file=sys.stderr)
        return 2
    strains = None
    if a.snapshot_strains.strip().lower() != "all":
        try:
            strains = [float(e) for e in a.snapshot_strains.split(",")]
        except ValueError:
            strains = []
        if not strains or not all(math.isfinite(e) for e in strains):
            print("figures.py: --snapshot-strains must be 'all' or numbers separated by commas", file=sys.stderr)
            return 2
    for d in a.outdirs:
        if not os.path.isdir(d):
            print(f"figures.py: {d}: not a folder", file=sys.stderr)
            return 2
    if not a.rate_step > 0:
        print("figures.py: --rate-step must be > 0", file=sys.stderr)
        return 2
    if a.out:
        figdir = a.out
    elif len(a.outdirs) == 1:
        figdir = os.path.join(a.outdirs[0], "figures")
    else:
        figdir = os.path.join(os.path.commonpath([os.path.abspath(d) for d in a.outdirs]), "figures")
    os.makedirs(figdir, exist_ok=True)
    rep = Report()
    runs = [StudyRun(p, t) for p, t in zip(a.outdirs, make_tags(a.outdirs))]
    for run in runs:
        have = [n for n in ("history", "stages", "breakage", "final", "specimen") if getattr(run, n) is not None]
        rep.out(f"run {run.tag}: {run.path} ({', '.join(f + '.csv' for f in have) or 'no outputs'})")
        if run.history is None:
            rep.note(f"[{run.tag}] no history.csv")
        elif "q" not in run.history:
            rep.note(f"[{run.tag}] history.csv has no wall-box columns (no box of four walls)")
    figs = Figures(runs, figdir, rep, a.rate_step, a.dpi, strains, a.smooth)
    for family in (specimen, isotropic, biaxial, envelope, bond_map, snapshots):
        family.draw(figs)
    summary = os.path.join(figdir, "summary.txt")
    rep.out(f"wrote {summary}")
    rep.write(summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
