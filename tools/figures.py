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
figures (skipped without it): use Debian's /usr/bin/python3.
"""
import argparse
import csv
import glob
import math
import os
import re
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

try:
    import tomllib
except ImportError:  # Python < 3.11: scene metadata is optional
    tomllib = None

try:
    import h5py
except ImportError:  # the snapshot figures are skipped
    h5py = None

MODE_NAMES = {1: "tension", 2: "tension-shear", 3: "compression-shear"}
MODE_STYLE = {1: ("tab:red", "o"), 2: ("tab:orange", "^"), 3: ("tab:blue", "s")}
BRANCH_STYLE = {"loading": ("-", "o"), "unloading": ("--", "v"), "reloading": (":", "^")}


# ----------------------------------------------------------------------------------------------
# Reporting: every printed line goes to stdout and to summary.txt.


class Report:
    def __init__(self):
        self.lines = []

    def out(self, line=""):
        print(line)
        self.lines.append(line)

    def note(self, line):
        self.out("note: " + line)

    def skip(self, what, why):
        self.out(f"skip: {what}: {why}")

    def write(self, path):
        with open(path, "w") as f:
            f.write("\n".join(self.lines) + "\n")


def kpa(x):
    return f"{x / 1e3:.6g} kPa"


def pct(x):
    return f"{100.0 * x:.4g} %"


# ----------------------------------------------------------------------------------------------
# Reading a run.


def read_csv(path):
    """Columns of a CSV file as numpy float arrays (or lists of strings for text columns).
    Returns None if the file is missing or has no header. Rows of the wrong length (a file cut
    short by a stopped run) are dropped."""
    if not os.path.isfile(path):
        return None
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return None
    head = [h.strip() for h in rows[0]]
    body = [r for r in rows[1:] if len(r) == len(head)]
    cols = {}
    for k, name in enumerate(head):
        vals = [r[k] for r in body]
        try:
            cols[name] = np.array([float(v) for v in vals], dtype=float)
        except ValueError:
            cols[name] = [v.strip() for v in vals]
    cols["_n"] = len(body)
    return cols


def read_scene(path):
    if tomllib is None or not os.path.isfile(path):
        return None
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except (tomllib.TOMLDecodeError, OSError):
        return None


class Run:
    def __init__(self, path, tag):
        self.path = path
        self.tag = tag
        self.history = read_csv(os.path.join(path, "history.csv"))
        self.stages = read_csv(os.path.join(path, "stages.csv"))
        self.breakage = read_csv(os.path.join(path, "breakage.csv"))
        self.final = read_csv(os.path.join(path, "final.csv"))
        self.specimen = read_csv(os.path.join(path, "specimen.csv"))
        self.snapshots = sorted(glob.glob(os.path.join(path, "snapshots", "*.h5")))
        self.scene = read_scene(os.path.join(path, "scene.resolved.toml")) or {}
        self.thickness = float(self.scene.get("material", {}).get("thickness", 1.0))
        self.e0 = self.scene.get("specimen", {}).get("void_ratio")  # target void ratio of a generated specimen
        self.rt = self._bond_strength()
        self.biaxial = extract_biaxial(self)
        self.label = self.tag + self._label_suffix()

    def has(self, table, *cols):
        t = getattr(self, table)
        return t is not None and t["_n"] > 0 and all(c in t for c in cols)

    def stage_rows(self):
        """stages.csv as a list of dicts, in file order."""
        if not self.has("stages", "stage", "kind", "steps"):
            return []
        s = self.stages
        names = [k for k in s if k != "_n"]
        return [{k: s[k][i] for k in names} for i in range(s["_n"])]

    def _bond_strength(self):
        """R_t (N) of the bond stage (the last one before the first biaxial stage), 0 without bonds,
        None if stages.csv is missing."""
        rows = self.stage_rows()
        if not rows:
            return None
        rt = 0.0
        for r in rows:
            if r["kind"] == "biaxial":
                break
            if r["kind"] == "bond":
                rt = float(r["target"])
        return rt

    def _label_suffix(self):
        parts = []
        if self.rt is not None:
            parts.append(f"R_t = {self.rt / self.thickness / 1e3:.4g} kN/m")
        if self.biaxial:
            parts.append(f"σ2 = {self.biaxial[0]['confining'] / 1e3:.4g} kPa")
        return " (" + ", ".join(parts) + ")" if parts else ""


def extract_biaxial(run):
    """The biaxial stages of a run: for each, the history rows of the stage (previous stage's end
    step < step <= this stage's end step) and the start state (the history row at the previous
    stage's end, with zero strains when the stage zeroes them). A last biaxial stage that did not
    finish (no stages.csv row; bdem exit code 4) is included, marked unfinished."""
    if not run.has("history", "step", "eps_a", "q", "p"):
        return []
    rows = run.stage_rows()
    scene_stages = run.scene.get("stages", [])
    found = []
    prev_end = 0
    seen = set()
    for r in rows:
        st = int(r["stage"])
        if r["kind"] == "biaxial" and st not in seen:
            found.append((st, prev_end, int(r["steps"]), True, float(r["target"])))
        seen.add(st)
        prev_end = int(r["steps"])
    last_stage = int(rows[-1]["stage"]) if rows else 0
    if len(scene_stages) > last_stage:
        nxt = scene_stages[last_stage]
        if nxt.get("kind") == "biaxial":
            end = int(run.history["step"][-1])
            if end > prev_end:
                found.append((last_stage + 1, prev_end, end, False, float(nxt.get("confining", float("nan")))))
    h = run.history
    out = []
    for st, start, end, finished, confining in found:
        sel = (h["step"] > start) & (h["step"] <= end)
        if not sel.any():
            continue
        zero = True
        if 0 < st <= len(scene_stages):
            zero = bool(scene_stages[st - 1].get("zero_strain", True))
        cols = ["step", "eps_a", "eps_v", "e", "p", "q", "m", "inertial", "sxx", "syy"]
        b = {c: h[c][sel] for c in cols if c in h}
        at = np.nonzero(h["step"] == start)[0]
        s0 = {c: (h[c][at[-1]] if len(at) else np.nan) for c in cols if c in h}
        if zero:
            s0["eps_a"] = 0.0
            if "eps_v" in s0:
                s0["eps_v"] = 0.0
        b.update(stage=st, start_step=start, end_step=end, finished=finished, confining=confining, start=s0)
        out.append(b)
    return out


def with_start(b, col):
    """Stage series of column col with the start state prepended (eps_a = 0 when zeroed)."""
    v0 = b["start"].get(col, np.nan)
    if not np.isfinite(v0):
        return b[col]
    return np.concatenate([[v0], b[col]])


def bonds_formed(run):
    """N_0: intact plus broken bonds after bonding (history), or None."""
    if not run.has("history", "bonds_intact", "bonds_broken"):
        return None
    n0 = run.history["bonds_intact"] + run.history["bonds_broken"]
    return int(n0.max()) if n0.max() > 0 else None


# ----------------------------------------------------------------------------------------------
# Algorithms.


def running_mean(x, y, w):
    """Mean of y over the rows with |x_j - x_i| <= w/2, for each row i (a centred window in x)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    c = np.concatenate(([0.0], np.cumsum(y)))
    lo = np.searchsorted(x, x - 0.5 * w, side="left")
    hi = np.searchsorted(x, x + 0.5 * w, side="right")
    return (c[hi] - c[lo]) / (hi - lo)


def initial_void_ratio(run):
    """The void ratio at the start of isotropic compression: that of the last stages.csv row before
    the first isotropic row (the consolidated or bonded state), else that of the first row."""
    rows = run.stage_rows()
    prev = None
    for r in rows:
        if r["kind"] == "isotropic":
            return float((prev or r)["e"])
        prev = r
    return float(rows[0]["e"]) if rows else float("nan")


def initial_state(run):
    """p, e and eps_v at the start of isotropic compression (the stages.csv row before the first
    isotropic row), or None when the run starts with an isotropic row."""
    prev = None
    for r in run.stage_rows():
        if r["kind"] == "isotropic":
            return None if prev is None else {k: float(prev[k]) for k in ("p", "e", "eps_v")}
        prev = r
    return None


def isotropic_points(run):
    """Isotropic rows of stages.csv in order, split into branches by the direction of the target:
    the first rising run is 'loading', then 'unloading', 'reloading', 'unloading 2', ...
    Each branch includes the turning point it starts from, so the curves join."""
    rows = [r for r in run.stage_rows() if r["kind"] == "isotropic"]
    if not rows:
        return None, []
    keys = ["target", "p", "e", "eps_v", "C", "Cb", "m"]
    pts = {k: np.array([float(r[k]) for r in rows]) for k in keys}
    t = pts["target"]
    n = len(t)
    branches = []  # (name, index array)
    if n == 1:
        return pts, [("loading", np.array([0]))]
    counts = {"loading": 0, "unloading": 0}
    start = 0
    cur = None
    for i in range(n - 1):
        d = "loading" if t[i + 1] >= t[i] else "unloading"
        if cur is None:
            cur = d
        elif d != cur:
            branches.append((cur, start, i))
            start, cur = i, d
    branches.append((cur, start, n - 1))
    named = []
    for kind, a, z in branches:
        counts[kind] += 1
        k = counts[kind]
        if kind == "loading":
            name = "loading" if k == 1 else ("reloading" if k == 2 else f"reloading {k - 1}")
        else:
            name = "unloading" if k == 1 else f"unloading {k}"
        named.append((name, np.arange(a, z + 1)))
    return pts, named


def bilinear_yield(p, e):
    """Primary yield from the loading branch: a continuous two-segment line in
    x = log10(p), e = a + b1 min(x - x0, 0) + b2 max(x - x0, 0), fitted by least squares for
    each hinge x0 on a fine grid between the second and the second-to-last point (so each
    segment rests on at least two points); the x0 with the least residual is the yield point.
    Returns dict(p_y, e_y, b1, b2, r2) or None (fewer than 4 points, or the curve does not
    steepen at the hinge)."""
    x = np.log10(p)
    n = len(x)
    if n < 4 or np.any(np.diff(x) <= 0):
        return None
    best = None
    grid = np.unique(np.concatenate([np.linspace(x[1], x[-2], 2001), x[1:-1]]))
    for x0 in grid:
        A = np.column_stack([np.ones(n), np.minimum(x - x0, 0.0), np.maximum(x - x0, 0.0)])
        coef, *_ = np.linalg.lstsq(A, e, rcond=None)
        sse = float(np.sum((A @ coef - e) ** 2))
        if best is None or sse < best[0]:
            best = (sse, x0, coef)
    sse, x0, (a, b1, b2) = best
    if not b2 < b1:  # e falls faster after the hinge than before, or it is no yield
        return None
    sst = float(np.sum((e - e.mean()) ** 2))
    return {"p_y": 10.0**x0, "e_y": a, "b1": b1, "b2": b2, "r2": 1.0 - sse / sst if sst > 0 else 1.0}


def slope(x, y):
    """Least-squares slope of y against x."""
    if len(x) < 2 or np.ptp(x) == 0:
        return float("nan")
    return float(np.polyfit(x, y, 1)[0])


def breakage_curve(run, b, step):
    """m resampled at eps_a = 0, step, 2 step, ... up to the stage's last strain, and the forward
    rate r_m,i = (m_{i+1} - m_i) / (eps_{i+1} - eps_i). m comes from breakage.csv (each failed
    bond counted at its own eps_a: exact, whatever output.every) when the stage's events agree
    with history.csv's count, else from history.csv's m interpolated linearly in eps_a.
    Returns (grid, m, rate, source)."""
    eps = with_start(b, "eps_a")
    m_hist = with_start(b, "m") if "m" in b else None
    if m_hist is None or len(eps) < 2:
        return None
    order = np.argsort(eps, kind="stable")
    eps_s, m_s = eps[order], m_hist[order]
    top = eps_s[-1]
    k = int(math.floor(top / step + 1e-9))
    if k < 1:
        return None
    grid = step * np.arange(k + 1)
    source = "history.csv (linear in eps_a between output rows)"
    m = np.interp(grid, eps_s, m_s)
    n0 = bonds_formed(run)
    if n0 and run.has("breakage", "step", "eps_a"):
        bk = run.breakage
        sel = (bk["step"] > b["start_step"]) & (bk["step"] <= b["end_step"])
        ev = np.sort(bk["eps_a"][sel])
        m0 = b["start"].get("m", np.nan)
        if np.isfinite(m0) and abs(m0 + len(ev) / n0 - m_hist[-1]) < 0.5 / n0:
            m = m0 + np.searchsorted(ev, grid, side="right") / n0
            source = "breakage.csv (event strains)"
    rate = np.diff(m) / np.diff(grid)
    return grid, m, rate, source


def envelope_fit(p, q):
    """Least squares q = a + b p; sin(phi) = b, c = a / cos(phi). Returns (c, phi_deg, r2) or None."""
    if len(p) < 2 or np.ptp(p) == 0:
        return None
    b, a = np.polyfit(p, q, 1)
    if not -1.0 < b < 1.0:
        return None
    phi = math.asin(b)
    res = q - (a + b * p)
    sst = float(np.sum((q - q.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / sst if sst > 0 else 1.0
    return a / math.cos(phi), math.degrees(phi), r2


# ----------------------------------------------------------------------------------------------
# Snapshots (HDF5, docs/snapshots.md).


def attr_value(v):
    """An HDF5 attribute as a Python value: strings decoded, one-element arrays as scalars."""
    if isinstance(v, np.ndarray) and v.size == 1 and v.dtype.kind in "SUOifu":
        v = v.reshape(-1)[0]
    if isinstance(v, (bytes, np.bytes_)):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.generic):
        return v.item()
    return v


def snapshot_meta(path):
    """The root attributes of a snapshot that choose it: dict(path, step, time, eps_a (or None),
    stage), or None if the file cannot be read."""
    try:
        with h5py.File(path, "r") as f:
            a = {k: attr_value(f.attrs[k]) for k in f.attrs}
    except OSError:
        return None
    step = a.get("step")
    if not isinstance(step, int):
        m = re.search(r"(\d+)\.h5$", os.path.basename(path))
        step = int(m.group(1)) if m else -1
    eps = a.get("eps_a")
    return {"path": path, "step": step, "time": a.get("time"),
            "eps_a": float(eps) if isinstance(eps, (int, float)) else None, "stage": str(a.get("stage", ""))}


def choose_snapshots(meta, strains):
    """The snapshots to draw: all of them (strains None, or a snapshot without eps_a), else for
    each strain the one nearest to it in eps_a, among the snapshots of biaxial stages if there
    are any. Returns [(meta, [strains it is nearest to])] in step order, each snapshot once."""
    if strains is None or any(m["eps_a"] is None for m in meta):
        return [(m, []) for m in sorted(meta, key=lambda m: m["step"])]
    pool = [m for m in meta if "biaxial" in m["stage"].lower()] or meta
    chosen = {}
    for target in strains:
        best = min(pool, key=lambda m: (abs(m["eps_a"] - target), m["step"]))
        chosen.setdefault(best["step"], (best, []))[1].append(target)
    return [chosen[k] for k in sorted(chosen)]


def read_snapshot(path):
    """The fields of one snapshot the figures use, with contacts and bonds as pairs of particle
    rows. Returns a dict, or a string saying why the file could not be used."""
    try:
        with h5py.File(path, "r") as f:
            a = {k: attr_value(f.attrs[k]) for k in f.attrs}
            s = {"attrs": a,
                 "id": f["particles/id"][()],
                 "x": f["particles/position"][()],
                 "r": f["particles/radius"][()],
                 "v": f["particles/velocity"][()][:, :2],
                 "index": f["contacts/index"][()].reshape(-1, 2),
                 "fn": f["contacts/fn"][()],
                 "bonded": f["contacts/bonded"][()]}
            if "bonds" in f:
                s["bond_id"] = f["bonds/id"][()].reshape(-1, 2)
                s["bond_state"] = f["bonds/state"][()]
    except (OSError, KeyError, IndexError, ValueError) as err:
        return f"{path}: {err}"
    n = len(s["id"])
    if len(s["x"]) != n or len(s["r"]) != n or len(s["v"]) != n:
        return f"{path}: particle tables of different lengths"
    if len(s["index"]) and (s["index"].min() < 0 or s["index"].max() >= n):
        return f"{path}: /contacts/index outside the particle rows"
    if "bond_id" in s:  # bond ids to particle rows (ids are in increasing order)
        rows = np.searchsorted(s["id"], s["bond_id"]).clip(0, max(n - 1, 0))
        known = (s["id"][rows] == s["bond_id"]).all(axis=1) if n else np.zeros(len(rows), dtype=bool)
        s["bond_rows"] = rows[known]
        s["bond_state"] = s["bond_state"][known]
        s["bonds_unknown"] = int((~known).sum())
    box = a.get("box")
    s["box"] = np.asarray(box, dtype=float) if isinstance(box, np.ndarray) and box.shape == (4,) else None
    return s


def rms_speed(v):
    """Root mean square of |v| over the rows of v."""
    return float(np.sqrt(np.mean(np.sum(v**2, axis=1)))) if len(v) else 0.0


def affine_fit(x, v):
    """Least-squares affine velocity field v = a + L x over the particles. Returns (a, L) with
    L[i, j] = dv_i/dx_j, or None with fewer than three particles not on one line."""
    A = np.column_stack([np.ones(len(x)), x])
    if len(x) < 3 or np.linalg.matrix_rank(A) < 3:
        return None
    coef, *_ = np.linalg.lstsq(A, v, rcond=None)
    return coef[0], coef[1:].T


# ----------------------------------------------------------------------------------------------
# Figures.


class Figures:
    def __init__(self, runs, figdir, rep, rate_step, dpi, snapshot_strains=None, smooth=0.01):
        self.runs = runs
        self.smooth = smooth  # axial-strain window of the running mean of q (0: none)
        self.snapshot_strains = snapshot_strains  # None: every snapshot
        self.dir = figdir
        self.rep = rep
        self.rate_step = rate_step
        self.dpi = dpi
        self.written = []
        self.multi = len(runs) > 1
        self.colors = {r.tag: f"C{i % 10}" for i, r in enumerate(runs)}

    def save(self, fig, name):
        path = os.path.join(self.dir, name)
        fig.savefig(path, dpi=self.dpi, bbox_inches="tight")
        plt.close(fig)
        self.written.append(path)
        self.rep.out(f"wrote {path}")

    def per_run_name(self, base, run):
        return f"{base}_{run.tag}.png" if self.multi else f"{base}.png"

    # -- 0. specimen layers -------------------------------------------------------------------
    def specimen(self):
        runs = [r for r in self.runs if r.has("specimen", "layer", "y_bottom", "y_top", "e")]
        if not runs:
            self.rep.skip("specimen layers", "no specimen.csv")
            return
        self.rep.out("== specimen (void ratios of the horizontal bands of specimen.csv)")
        fig, ax = plt.subplots(figsize=(4.5, 4.5))
        for run in runs:
            s = run.specimen
            ym = 0.5 * (s["y_bottom"] + s["y_top"]) * 1e3
            ax.plot(s["e"], ym, "o-", color=self.colors[run.tag], label=run.label)
            vals = ", ".join(f"{v:.4f}" for v in s["e"])
            h = s["y_top"] - s["y_bottom"]
            mean = float(np.sum(s["e"] * h) / np.sum(h))
            self.rep.out(f"[{run.tag}] layer void ratios (bottom to top): {vals}; "
                         f"height-weighted mean {mean:.4f}, spread {np.ptp(s['e']):.4f}")
        ax.set_xlabel("planar void ratio e of the layer (–)")
        ax.set_ylabel("layer mid-height y (mm)")
        ax.set_title("Specimen: void ratio by layer")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        self.save(fig, "specimen_layers.png")

    # -- 1, 2. isotropic compression ----------------------------------------------------------
    def isotropic(self):
        data = []
        for run in self.runs:
            pts, br = isotropic_points(run)
            if pts is not None:
                data.append((run, pts, br))
        if not data:
            self.rep.skip("isotropic compression (e-log p, C, C_b, m against p)",
                          "no isotropic rows in stages.csv")
            return
        if max(len(pts["p"]) for _, pts, _ in data) < 2:
            self.rep.skip("isotropic compression (e-log p, C, C_b, m against p)",
                          "one isotropic state only (a single pressure)")
            return
        self.rep.out("== isotropic compression")
        fig, ax = plt.subplots(figsize=(6.5, 4.8))
        fig2, (a1, a2) = plt.subplots(2, 1, figsize=(6.5, 6.5), sharex=True)
        fig3, a3 = plt.subplots(figsize=(6.5, 4.2))
        fit_labelled = False
        self.bulk = {}
        yields = []  # (run, e0, fit or None)
        for run, pts, br in data:
            col = self.colors[run.tag]
            self._table(run, pts, br)
            y = self._yield(run, pts, br)
            yields.append((run, initial_void_ratio(run), y))
            for bi, (name, idx) in enumerate(br):
                ls, mk = BRANCH_STYLE[name.split()[0]]
                if self.multi:
                    lab = run.label if bi == 0 else None
                    rel = "<=" if y and y.get("bound") else "="
                    elab = lab + (f", p_y {rel} {y['p_y'] / 1e3:.4g} kPa" if y and lab else "") if lab else None
                else:
                    lab = elab = name
                x = pts["p"][idx] / 1e3
                ax.semilogx(x, pts["e"][idx], ls=ls, marker=mk, ms=4, color=col, label=elab)
                a1.semilogx(x, pts["C"][idx], ls=ls, marker=mk, ms=4, color=col, label=lab)
                a2.semilogx(x, pts["Cb"][idx], ls=ls, marker=mk, ms=4, color=col, label=lab)
                a3.semilogx(x, pts["m"][idx], ls=ls, marker=mk, ms=4, color=col, label=lab)
            if y and y.get("bound"):  # yielded before the first stage: the step from the start, and p_y <= p[0]
                ax.semilogx([y["p0"] / 1e3, y["p_y"] / 1e3], [y["e0"], y["e_y"]], ls=":", marker="s", ms=4,
                            color=col, label=None if self.multi else "from the consolidated state")
                ax.plot([y["p_y"] / 1e3], [y["e_y"]], marker="v", ms=10, color=col, mec="k", ls="none", zorder=5,
                        label=None if self.multi else f"yield before this stage, p_y <= {y['p_y'] / 1e3:.4g} kPa")
            elif y:
                ax.plot([y["p_y"] / 1e3], [y["e_y"]], marker="*", ms=14, color=col, mec="k", ls="none", zorder=5,
                        label=None if self.multi else f"primary yield p_y = {y['p_y'] / 1e3:.4g} kPa")
                xs = np.log10(pts["p"][br[0][1]])
                x0 = math.log10(y["p_y"])
                xx = np.linspace(xs[0], xs[-1], 100)
                ee = y["e_y"] + y["b1"] * np.minimum(xx - x0, 0) + y["b2"] * np.maximum(xx - x0, 0)
                ax.semilogx(10**xx / 1e3, ee, color="0.3", lw=0.8, ls="-.", zorder=1,
                            label=None if fit_labelled else "bilinear fit (★ yield)")
                fit_labelled = True
        ax.set_xlabel("mean stress p (kPa, log scale)")
        ax.set_ylabel("planar void ratio e (–)")
        ax.set_title("Isotropic compression: e – log p")
        a1.set_ylabel("coordination number C (–)")
        a2.set_ylabel("bonded coordination C_b (–)")
        a2.set_xlabel("mean stress p (kPa, log scale)")
        a1.set_title("Isotropic compression: C and C_b against p")
        a3.set_xlabel("mean stress p (kPa, log scale)")
        a3.set_ylabel("bond breakage ratio m (–)")
        a3.set_title("Isotropic compression: breakage ratio m against p")
        locs = {ax: ("upper right", "lower left"), a1: ("upper left", "lower right"), a2: ("best", None),
                a3: ("upper left", "center left")}
        for a in (ax, a1, a2, a3):
            a.grid(alpha=0.3, which="both")
            leg = a.legend(fontsize=7, loc=locs[a][0] if self.multi else "best")
            if self.multi and a is not a2:  # colours name the runs; a second legend the branches
                a.add_artist(leg)
                names = []
                for _, _, br in data:
                    names += [n for n, _ in br if n not in names]
                hs = [Line2D([], [], color="k", ls=BRANCH_STYLE[n.split()[0]][0], marker=BRANCH_STYLE[n.split()[0]][1],
                             ms=4, label=n) for n in names]
                a.legend(handles=hs, fontsize=7, loc=locs[a][1])
        self.save(fig, "isotropic_e_logp.png")
        self.save(fig2, "isotropic_coordination.png")
        self.save(fig3, "isotropic_breakage_ratio.png")
        self._yield_against_e0(yields)

    def _yield_against_e0(self, yields):
        """Primary yield stress, its increase over the unbonded specimen of the same target void
        ratio, and the bulk modulus before yield, against the initial void ratio, one line per R_t."""
        if len({round(e0, 3) for _, e0, _ in yields}) < 2:
            self.rep.skip("yield stress and bulk modulus against initial void ratio",
                          "isotropic runs of one initial void ratio only")
            return
        self.rep.out("== yield stress and bulk modulus against initial void ratio")
        groups = {}
        for run, e0, y in yields:
            rt = (run.rt or 0.0) / run.thickness
            groups.setdefault(rt, []).append((e0, y["p_y"] if y else float("nan"), self.bulk.get(run.tag, float("nan")),
                                              run.e0, bool(y and y.get("bound"))))
        # Unbonded p_y per target; an upper bound (yield before the first stage) makes the increment a lower bound.
        unbonded = {x[3]: (x[1], x[4]) for x in groups.get(0.0, [])}
        fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(6.0, 9.0), sharex=True)
        for k, rt in enumerate(sorted(groups)):
            pts = sorted(groups[rt])
            e0 = np.array([x[0] for x in pts])
            py = np.array([x[1] for x in pts])
            K = np.array([x[2] for x in pts])
            ub = [unbonded.get(x[3], (float("nan"), False)) for x in pts]
            # Both only bounded (each yielded before the first stage): no increment to report.
            inc = np.array([float("nan") if x[4] and u[1] else x[1] - u[0] for x, u in zip(pts, ub)])
            bound = np.array([x[4] for x in pts])
            lab = f"R_t = {rt / 1e3:.4g} kN/m"
            col = f"C{k}"
            a1.plot(e0, py / 1e3, "-", color=col)
            a1.plot(e0[~bound], py[~bound] / 1e3, "o", color=col, label=lab)
            if bound.any():
                a1.plot(e0[bound], py[bound] / 1e3, "v", mfc="none", color=col,
                        label=f"{lab}: yield before the first stage (upper bound)")
            if rt > 0:
                lower = np.array([u[1] for u in ub])
                a2.plot(e0, inc / 1e3, "-", color=col)
                a2.plot(e0[~lower], inc[~lower] / 1e3, "o", color=col, label=lab)
                if lower.any():
                    a2.plot(e0[lower], inc[lower] / 1e3, "^", mfc="none", color=col,
                            label=f"{lab}: lower bound (unbonded yield bounded)")
            a3.plot(e0, K / 1e6, "o-", color=col, label=lab)
            for x, u, d in zip(pts, ub, inc):
                self.rep.out(f"  {lab}: e0 = {x[0]:.4f} (target {x[3]}), p_y {'<=' if x[4] else '='} {kpa(x[1])}, "
                             f"p_y - p_y(R_t = 0) {'>=' if u[1] and not x[4] else '='} {kpa(d)}, "
                             f"K = {x[2] / 1e6:.5g} MPa")
        a1.set_yscale("log")
        a1.set_ylabel("primary yield stress p_y (kPa)")
        a2.set_ylabel("p_y − p_y(unbonded) (kPa)")
        a3.set_yscale("log")
        a3.set_ylabel("bulk modulus before yield K (MPa)")
        a3.set_xlabel("initial void ratio e0 (after consolidation, –)")
        a1.set_title("Isotropic yield and stiffness against initial void ratio")
        for a in (a1, a2, a3):
            a.grid(alpha=0.3, which="both")
            a.legend(fontsize=7)
        self.save(fig, "isotropic_yield_e0.png")

    def _table(self, run, pts, br):
        self.rep.out(f"[{run.tag}] {len(pts['p'])} isotropic states; branches: "
                     + ", ".join(f"{n} ({len(i)} pts)" for n, i in br))
        self.rep.out(f"[{run.tag}]   {'target':>10} {'p (kPa)':>10} {'e':>8} {'eps_v (%)':>9} "
                     f"{'C':>6} {'C_b':>6} {'m':>7}")
        for i in range(len(pts["p"])):
            self.rep.out(f"[{run.tag}]   {pts['target'][i] / 1e3:10.5g} {pts['p'][i] / 1e3:10.5g} "
                         f"{pts['e'][i]:8.5f} {100 * pts['eps_v'][i]:9.4f} {pts['C'][i]:6.3f} "
                         f"{pts['Cb'][i]:6.3f} {pts['m'][i]:7.4f}")

    def _yield(self, run, pts, br):
        """Prints the primary yield stress, the first breakage and K; returns the fit or None."""
        name, idx = br[0]
        if name != "loading":
            self.rep.note(f"[{run.tag}] isotropic: first branch is not a loading branch; no yield point")
            return None
        p, e, ev, m = pts["p"][idx], pts["e"][idx], pts["eps_v"][idx], pts["m"][idx]
        y = bilinear_yield(p, e)
        y = self._collapse_before_first(run, p, e, y)
        if y is not None and y.get("bound"):
            pre = np.zeros(len(p), dtype=bool)
            what = None
        elif y is None:
            why = "fewer than 4 loading points" if len(p) < 4 else "the e-log p curve does not steepen"
            self.rep.note(f"[{run.tag}] isotropic: no yield point ({why})")
            pre = np.ones(len(p), dtype=bool)
            what = "all loading points, no yield found"
        else:
            ratio = y["b2"] / y["b1"] if y["b1"] != 0 else float("inf")
            self.rep.out(f"[{run.tag}] primary yield stress p_y = {kpa(y['p_y'])} ({y['p_y']!r} Pa), e_y = "
                         f"{y['e_y']:.5f}; slopes de/dlog10(p) before {y['b1']:.5g}, after {y['b2']:.5g} "
                         f"(ratio {ratio:.3g}); bilinear fit R^2 = {y['r2']:.5f}")
            if ratio < 2.0:
                self.rep.note(f"[{run.tag}] weak knee (slope ratio < 2): the yield point is poorly defined")
            pre = p <= y["p_y"] * (1 + 1e-12)
            what = "loading points with p <= p_y"
            if pre.sum() < 2:
                pre = np.zeros(len(p), dtype=bool)
                pre[:2] = True
                what = "first two loading points (fewer than two below p_y)"
        broke = np.nonzero(m > 0)[0]
        if len(broke):
            k = int(broke[0])
            since = f" (none at {kpa(p[k - 1])})" if k > 0 else " (already at the first state)"
            self.rep.out(f"[{run.tag}] first bond breakage in loading: m = {m[k]:.4g} at p = {kpa(p[k])}{since}")
        elif np.max(pts["m"]) == 0:
            self.rep.out(f"[{run.tag}] no bond breaks in isotropic compression")
        else:
            self.rep.out(f"[{run.tag}] no bond breaks on the loading branch (m = {pts['m'][-1]:.4g} at the end)")
        self._reversibility(run, pts, br)
        if len(p) < 2:
            self.rep.note(f"[{run.tag}] isotropic: one loading state only; no bulk modulus")
            return y
        if what is None:
            self.rep.out(f"[{run.tag}] bulk modulus before yield: not measured (no loading state before the yield)")
            self.bulk[run.tag] = float("nan")
            return y
        K = slope(ev[pre], p[pre])
        self.rep.out(f"[{run.tag}] bulk modulus before yield K = dp/d eps_v = {K / 1e6:.6g} MPa "
                     f"(least squares over {pre.sum()} {what})")
        self.bulk[run.tag] = K
        return y

    def _collapse_before_first(self, run, p, e, y):
        """A specimen that yields before the first isotropic stage has no initial straight part:
        its first step, from the state the compression starts from (p0, e0) to the first stage,
        is steeper in e-log p than the curve after the fitted knee (or than the whole loading
        branch when there is no knee). Its primary yield stress is then only bounded, p_y <= p[0];
        the knee fitted to the states after it is reported as a second one."""
        s0 = initial_state(run)
        if s0 is None or not (0 < s0["p"] < p[0]):
            return y
        first = (e[0] - s0["e"]) / (math.log10(p[0]) - math.log10(s0["p"]))
        after = y["b2"] if y else slope(np.log10(p), e)
        if not (first < after and first < 0):
            return y
        if y:
            self.rep.out(f"[{run.tag}] knee of e-log p after the first stage: p = {kpa(y['p_y'])}, slopes "
                         f"{y['b1']:.5g} / {y['b2']:.5g} (a second knee: the specimen had yielded before)")
        self.rep.out(f"[{run.tag}] primary yield stress p_y = {kpa(p[0])} at most: yield before the first isotropic "
                     f"stage (e {s0['e']:.5f} -> {e[0]:.5f} from p = {kpa(s0['p'])} to {kpa(p[0])}, slope "
                     f"de/dlog10(p) {first:.5g}, steeper than {after:.5g} after it)")
        return {"p_y": float(p[0]), "e_y": float(e[0]), "bound": True, "p0": s0["p"], "e0": s0["e"]}

    def _reversibility(self, run, pts, br):
        """For each unloading branch: the irreversible change of e, loading-curve e (interpolated in
        log p) minus the e reached on unloading, at the unloading's lowest p. A cycle that comes back
        onto the loading curve shows the compression up to its top was elastic, so a knee of e-log p
        below that top is contact compliance, not yield of the fabric."""
        _, lidx = br[0]
        lp, le = np.log10(pts["p"][lidx]), pts["e"][lidx]
        for name, idx in br[1:]:
            if not name.startswith("unloading") or len(idx) < 2:
                continue
            ptop, pbot = pts["p"][idx[0]], pts["p"][idx[-1]]
            xb = math.log10(pbot)
            if not lp[0] <= xb <= lp[-1]:
                continue
            eb_load = float(np.interp(xb, lp, le))
            de = eb_load - pts["e"][idx[-1]]
            swing = pts["e"][idx[-1]] - pts["e"][idx[0]]
            frac = abs(de) / swing if swing > 0 else float("nan")
            self.rep.out(f"[{run.tag}] {name} {kpa(ptop)} -> {kpa(pbot)}: irreversible change of e = {de:.5g} "
                         f"(loading e {eb_load:.5f}, unloaded e {pts['e'][idx[-1]]:.5f}; {100 * frac:.3g} % of the "
                         f"e recovered on unloading)")
            if frac < 0.02:
                self.rep.note(f"[{run.tag}] the cycle to {kpa(ptop)} is nearly reversible: the compression up to "
                              f"it was elastic (contact compliance), so a knee of e-log p below it is not a yield "
                              f"of the fabric")

    # -- 3, 4. biaxial ------------------------------------------------------------------------
    def biaxial(self):
        data = [(run, b) for run in self.runs for b in run.biaxial]
        if not data:
            self.rep.skip("biaxial curves, breakage rate", "no biaxial stage in history.csv/stages.csv")
            return
        self.rep.out("== biaxial compression")
        fig, (aq, av, ae) = plt.subplots(3, 1, figsize=(6.5, 9), sharex=True)
        k_sm = False  # the running-mean curve is named once in the legend
        for run, b in data:
            col = self.colors[run.tag]
            lab = run.label if len(run.biaxial) == 1 else f"{run.label} stage {b['stage']}"
            eps = with_start(b, "eps_a") * 100
            aq.plot(eps, with_start(b, "q") / 1e3, color=col, label=lab if self.multi else lab + " (walls)")
            if not self.multi and "sxx" in b and "syy" in b:
                qlw = 0.5 * (with_start(b, "syy") - with_start(b, "sxx"))
                aq.plot(eps, qlw / 1e3, color=col, lw=0.7, ls="--", alpha=0.7, label=lab + " (contacts, Love–Weber)")
            if "eps_v" in b:
                av.plot(eps, with_start(b, "eps_v") * 100, color=col, label=lab)
            if "e" in b:
                ae.plot(eps, with_start(b, "e"), color=col, label=lab)
            i = int(np.argmax(b["q"]))
            aq.plot([b["eps_a"][i] * 100], [b["q"][i] / 1e3], "*", ms=12, color=col, mec="k")
            self._biaxial_numbers(run, b, i)
            sm = self._smoothed_peak(run, b)
            if sm is not None:
                qs, j = sm
                aq.plot(b["eps_a"] * 100, qs / 1e3, color=col, lw=2.2, alpha=0.55,
                        label=None if self.multi and k_sm else f"running mean over {pct(self.smooth)} (◆ its peak)")
                aq.plot([b["eps_a"][j] * 100], [qs[j] / 1e3], "D", ms=7, color=col, mec="k")
                k_sm = True
        aq.set_ylabel("q = (σ1 − σ2)/2 (kPa)")
        av.set_ylabel("volumetric strain ε_v (%)\n(+ contraction)")
        ae.set_ylabel("planar void ratio e (–)")
        ae.set_xlabel("axial strain ε_a (%)")
        aq.set_title("Biaxial compression (★ peak q)")
        for a in (aq, av, ae):
            a.grid(alpha=0.3)
        aq.legend(fontsize=7)
        self.save(fig, "biaxial_curves.png")
        for run in self.runs:
            for b in run.biaxial:
                self._breakage_rate(run, b)

    def _smoothed_peak(self, run, b):
        """The running mean of q over self.smooth of axial strain and the row of its peak, printed;
        None without smoothing or with fewer than three rows in a window."""
        if not self.smooth > 0 or len(b["q"]) < 3:
            return None
        eps, q, p = b["eps_a"], b["q"], b["p"]
        if not np.all(np.diff(eps) >= 0):
            self.rep.note(f"[{run.tag}] biaxial (stage {b['stage']}): axial strain not monotonic; no running mean")
            return None
        qs = running_mean(eps, q, self.smooth)
        ps = running_mean(eps, p, self.smooth)
        j = int(np.argmax(qs))
        sphi = qs[j] / ps[j] if ps[j] > 0 else float("nan")
        phim = f"{math.degrees(math.asin(sphi)):.4g} deg" if -1 < sphi < 1 else "n/a"
        self.rep.out(f"[{run.tag}] biaxial (stage {b['stage']}): peak of the running mean of q over {pct(self.smooth)} "
                     f"of axial strain = {kpa(qs[j])} at eps_a = {pct(eps[j])}, p = {kpa(ps[j])}; q/p = {sphi:.4g} "
                     f"(mobilised friction angle {phim}); at the last strain {kpa(qs[-1])}")
        return qs, j

    def _biaxial_numbers(self, run, b, i):
        t = f"[{run.tag}] biaxial (stage {b['stage']}{'' if b['finished'] else ', unfinished'})"
        self.rep.out(f"{t}: confining σ2 = {kpa(b['confining'])}, {len(b['q'])} history rows, steps "
                     f"{b['start_step']}..{b['end_step']}")
        q, p, eps = b["q"], b["p"], b["eps_a"]
        sphi = q[i] / p[i] if p[i] > 0 else float("nan")
        phim = f"{math.degrees(math.asin(sphi)):.4g} deg" if -1 < sphi < 1 else "n/a"
        self.rep.out(f"{t}: peak q = {kpa(q[i])} ({q[i]!r} Pa) at eps_a = {pct(eps[i])}, p = {kpa(p[i])}; "
                     f"q/p = {sphi:.4g} (mobilised friction angle {phim})")
        ev = b.get("eps_v")
        last = f"{t}: at the last strain eps_a = {pct(eps[-1])}: q = {kpa(q[-1])} ({q[-1]!r} Pa), p = {kpa(p[-1])}"
        if ev is not None:
            last += f", eps_v = {pct(ev[-1])}"
        if "e" in b:
            last += f", e = {b['e'][-1]:.5f}"
        if "m" in b:
            last += f", m = {b['m'][-1]:.5g}"
        self.rep.out(last)
        if ev is not None:
            j = int(np.argmax(ev))
            self.rep.out(f"{t}: largest contraction eps_v = {pct(max(ev[j], 0.0))} at eps_a = {pct(eps[j])}; "
                         f"dilation at the end {pct(-ev[-1])}")
        if "inertial" in b and len(b["inertial"]):
            imax = float(np.max(b["inertial"]))
            self.rep.out(f"{t}: inertial number mean {float(np.mean(b['inertial'])):.3g}, max {imax:.3g}")
            if imax > 1e-3:
                self.rep.note(f"{t}: inertial number above 1e-3 (not quasi-static by the study's criterion)")
        if len(eps) > 1:
            de = float(np.max(np.diff(with_start(b, "eps_a"))))
            if de > self.rate_step:
                self.rep.note(f"{t}: history.csv rows are up to {pct(de)} of axial strain apart, coarser than "
                              f"the {pct(self.rate_step)} rate increment (curves are sampled coarsely)")

    def _breakage_rate(self, run, b):
        t = f"[{run.tag}] biaxial (stage {b['stage']})"
        res = breakage_curve(run, b, self.rate_step)
        if res is None:
            self.rep.skip(f"{t} breakage rate", f"no m column or the stage is shorter than {pct(self.rate_step)}")
            return
        grid, m, rate, source = res
        k = int(np.argmax(rate))
        ip = int(np.argmax(b["q"]))
        self.rep.out(f"{t}: breakage ratio m from {source}; m at the last grid strain {pct(grid[-1])} = {m[-1]:.5g}")
        self.rep.out(f"{t}: largest breakage rate r_m = {rate[k]:.5g} over eps_a {pct(grid[k])}..{pct(grid[k + 1])} "
                     f"(increment {pct(self.rate_step)}); peak q at eps_a = {pct(b['eps_a'][ip])}")
        n0 = bonds_formed(run)
        if n0:
            quantum = 1.0 / (n0 * self.rate_step)
            self.rep.out(f"{t}: N_0 = {n0} bonds formed: one bond per increment is r_m = {quantum:.4g}")
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.5, 7), sharex=True)
        eps = with_start(b, "eps_a") * 100
        q = with_start(b, "q") / 1e3
        for a in (a1, a2):
            a.plot(eps, q, color="k", label="q")
            a.set_ylabel("deviator q (kPa)")
            a.grid(alpha=0.3)
        r1 = a1.twinx()
        r1.plot(grid * 100, m, color="tab:red", marker=".", label="m")
        r1.set_ylabel("bond breakage ratio m (–)", color="tab:red")
        r2 = a2.twinx()
        r2.step(grid * 100, np.append(rate, rate[-1]), where="post", color="tab:blue", label="r_m")
        r2.set_ylabel("breakage rate r_m = Δm/Δε_a (–)", color="tab:blue")
        a2.set_xlabel("axial strain ε_a (%)")
        a1.set_title(f"{run.label}\nbreakage ratio m and rate r_m (Δε_a = {100 * self.rate_step:g} %) with q")
        for a, r in ((a1, r1), (a2, r2)):
            h1, l1 = a.get_legend_handles_labels()
            h2, l2 = r.get_legend_handles_labels()
            a.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower right")
        name = self.per_run_name("biaxial_breakage_rate", run)
        if len(run.biaxial) > 1:
            name = name[:-4] + f"_stage{b['stage']}.png"
        self.save(fig, name)

    # -- 5. strength envelope -----------------------------------------------------------------
    def envelope(self):
        pts = []
        for run in self.runs:
            for b in run.biaxial:
                i = int(np.argmax(b["q"]))
                sp = sq = float("nan")  # peak of the running mean of q (and p there), as in biaxial()
                if self.smooth > 0 and len(b["q"]) >= 3 and np.all(np.diff(b["eps_a"]) >= 0):
                    qs = running_mean(b["eps_a"], b["q"], self.smooth)
                    j = int(np.argmax(qs))
                    sp, sq = running_mean(b["eps_a"], b["p"], self.smooth)[j], qs[j]
                pts.append((run, b, b["p"][i], b["q"][i], b["p"][-1], b["q"][-1], b["eps_a"][-1], sp, sq))
        if len(pts) < 2:
            self.rep.skip("strength envelope", f"needs >= 2 biaxial runs, have {len(pts)}")
            return
        self.rep.out("== strength envelopes q = c cos(phi) + p sin(phi)")
        groups = {}  # by R_t and, when the runs differ in it, the specimen's target void ratio
        e0s = {x[0].e0 for x in pts}
        for x in pts:
            rt = x[0].rt if x[0].rt is not None else float("nan")
            groups.setdefault((rt, x[0].e0 if len(e0s) > 1 else None), []).append(x)
        fig, ax = plt.subplots(figsize=(6.5, 5))
        pmax = 0.0
        fitted = 0
        for gi, ((rt, e0), g) in enumerate(sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1] or 0))):
            col = f"C{gi % 10}"
            th = g[0][0].thickness
            name = f"R_t = {rt / th / 1e3:.4g} kN/m" if np.isfinite(rt) else "R_t unknown"
            if e0 is not None:
                name += f", e0 = {e0:.4g}"
            pp, pq, rp, rq, ends, sp, sq = (np.array([x[k] for x in g]) for k in (2, 3, 4, 5, 6, 7, 8))
            pmax = max(pmax, pp.max(), rp.max())
            ax.plot(pp / 1e3, pq / 1e3, "o", color=col, label=f"{name}: peak")
            ax.plot(rp / 1e3, rq / 1e3, "s", mfc="none", color=col, label=f"{name}: last strain")
            smoothed = bool(np.all(np.isfinite(sq)))
            if smoothed:
                ax.plot(sp / 1e3, sq / 1e3, "D", ms=4, mfc="none", color=col,
                        label=f"{name}: peak of q's running mean over {pct(self.smooth)}")
            for x in g:
                self.rep.out(f"[{x[0].tag}] {name}, σ2 = {kpa(x[1]['confining'])}: peak (p, q) = "
                             f"({kpa(x[2])}, {kpa(x[3])}); last strain {pct(x[6])}: ({kpa(x[4])}, {kpa(x[5])})")
            if np.ptp(ends) > 1e-3:
                self.rep.note(f"{name}: the runs end at different axial strains ({pct(ends.min())} to "
                              f"{pct(ends.max())}); the 'residual' states are not at one strain")
            if len(g) < 2:
                self.rep.skip(f"{name} envelope fit", "one run only")
                continue
            confs = {round(x[1]["confining"]) for x in g}
            if len(confs) < 2:
                self.rep.note(f"{name}: all runs at one confining stress; the fit is ill-conditioned")
            fits = [("peak", pp, pq, "-"), ("last-strain", rp, rq, "--")]
            if smoothed:
                fits.append(("running-mean peak", sp, sq, ":"))
            for what, p, q, ls in fits:
                f = envelope_fit(p, q)
                if f is None:
                    self.rep.skip(f"{name} {what} envelope", "no fit (p all equal or slope outside (-1, 1))")
                    continue
                c, phi, r2 = f
                fitted += 1
                if phi < 0 or c < 0:
                    self.rep.note(f"{name} {what}: negative c or phi: these states do not lie on a Coulomb line")
                self.rep.out(f"{name} {what} envelope: cohesion c = {kpa(c)}, friction angle phi = {phi:.4g} deg "
                             f"({len(p)} runs{f', R^2 = {r2:.4f}' if len(p) > 2 else ', exact through 2 points'})")
                xx = np.linspace(0, 1.1 * p.max(), 50)
                s = math.sin(math.radians(phi))
                ax.plot(xx / 1e3, (c * math.cos(math.radians(phi)) + s * xx) / 1e3, ls=ls, color=col, lw=1,
                        label=f"{name} {what}: c = {c / 1e3:.3g} kPa, φ = {phi:.3g}°")
        ax.set_xlim(0, 1.1 * pmax / 1e3)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("mean stress p = (σ1 + σ2)/2 (kPa)")
        ax.set_ylabel("deviator q = (σ1 − σ2)/2 (kPa)")
        ax.set_title("Strength envelopes: q = c cos φ + p sin φ")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        self.save(fig, "envelope_pq.png")
        if not fitted:
            self.rep.note("no envelope could be fitted (each R_t needs >= 2 runs)")

    # -- 6. broken-bond map -------------------------------------------------------------------
    def bond_maps(self):
        for run in self.runs:
            if not run.has("final", "x", "y", "r"):
                self.rep.skip(f"[{run.tag}] broken-bond map", "no final.csv (output.final_state = false?)")
                continue
            fig, ax = plt.subplots(figsize=(6.5, 6.5))
            f = run.final
            disks = [Circle((x * 1e3, y * 1e3), r * 1e3) for x, y, r in zip(f["x"], f["y"], f["r"])]
            ax.add_collection(PatchCollection(disks, facecolor="none", edgecolor="0.6", linewidth=0.4))
            counts = {}
            if run.breakage is not None and run.breakage["_n"] > 0 and "mode" in run.breakage:
                bk = run.breakage
                for mode, (col, mk) in MODE_STYLE.items():
                    sel = bk["mode"] == mode
                    counts[mode] = int(sel.sum())
                    if sel.any():
                        ax.plot(bk["x"][sel] * 1e3, bk["y"][sel] * 1e3, mk, ms=4, color=col, mec="k", mew=0.3,
                                ls="none", label=f"{MODE_NAMES[mode]} ({counts[mode]})")
            total = sum(counts.values())
            self.rep.out(f"[{run.tag}] broken bonds: {total} ("
                         + ", ".join(f"{MODE_NAMES[k]} {counts.get(k, 0)}" for k in MODE_STYLE) + ")")
            pad = 0.02 * max(np.ptp(f["x"]), np.ptp(f["y"])) * 1e3
            ax.set_xlim((f["x"] - f["r"]).min() * 1e3 - pad, (f["x"] + f["r"]).max() * 1e3 + pad)
            ax.set_ylim((f["y"] - f["r"]).min() * 1e3 - pad, (f["y"] + f["r"]).max() * 1e3 + pad)
            ax.set_aspect("equal")
            ax.set_xlabel("x (mm)")
            ax.set_ylabel("y (mm)")
            ax.set_title(f"{run.label}\nbroken bonds (where they failed) on the final disks")
            if total:
                ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3, title="failure mode")
            self.save(fig, self.per_run_name("broken_bonds_map", run))

    # -- 7, 8. snapshots: force chains and broken bonds, velocity field -----------------------
    def snapshot_figures(self):
        what = "force chains, particle velocity field"
        if h5py is None:
            self.rep.skip(what, "h5py is not installed (Debian: apt-get install python3-h5py)")
            return
        for run in self.runs:
            if not run.snapshots:
                self.rep.skip(f"{what} [{run.tag}]", f"no snapshots ({os.path.join(run.path, 'snapshots', '*.h5')})")
                continue
            meta = []
            for path in run.snapshots:
                m = snapshot_meta(path)
                if m is None:
                    self.rep.note(f"[{run.tag}] {path}: not a readable HDF5 file, left out")
                else:
                    meta.append(m)
            if not meta:
                self.rep.skip(f"{what} [{run.tag}]", "no readable snapshot")
                continue
            chosen = choose_snapshots(meta, self.snapshot_strains)
            if chosen[0][1]:
                how = "nearest in eps_a to " + ", ".join(pct(e) for e in self.snapshot_strains)
            else:
                how = "all files" + ("" if self.snapshot_strains is None else ", which have no eps_a")
            self.rep.out(f"== snapshots [{run.tag}]: {len(chosen)} of {len(meta)} ({how})")
            for m, targets in chosen:
                s = read_snapshot(m["path"])
                if isinstance(s, str):
                    self.rep.note(f"[{run.tag}] snapshot left out: {s}")
                    continue
                s["step"], s["eps_a"], s["time"] = m["step"], m["eps_a"], m["time"]
                t = f"[{run.tag}] snapshot step {m['step']}"
                state = []
                if isinstance(m["time"], float):
                    state.append(f"t = {m['time']:.6g} s")
                if m["stage"]:
                    state.append(f"stage {m['stage']}")
                if m["eps_a"] is not None:
                    state.append(f"eps_a = {pct(m['eps_a'])}")
                if targets:
                    state.append("nearest to " + ", ".join(pct(e) for e in targets))
                s["title"] = f"step {m['step']}"
                if m["eps_a"] is not None:
                    s["title"] += f", ε_a = {100 * m['eps_a']:.3g} %"
                self.rep.out(f"{t} ({'; '.join(state)}): {len(s['id'])} disks, {len(s['fn'])} contacts")
                self._force_chains(run, s, t)
                self._velocity(run, s, t)

    def _snapshot_name(self, base, run, step):
        return f"{base}_{run.tag}_{step:010d}.png" if self.multi else f"{base}_{step:010d}.png"

    def _snapshot_axes(self, ax, s):
        """Faint disks, the walls' box, equal aspect, limits and labels in mm."""
        x, r = s["x"] * 1e3, s["r"] * 1e3
        disks = [Circle((a, b), c) for (a, b), c in zip(x, r)]
        ax.add_collection(PatchCollection(disks, facecolor="none", edgecolor="0.85", linewidth=0.3, zorder=0))
        lo = np.min(x - r[:, None], axis=0) if len(x) else np.zeros(2)
        hi = np.max(x + r[:, None], axis=0) if len(x) else np.ones(2)
        if s["box"] is not None:
            b = s["box"] * 1e3
            ax.add_patch(Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], fill=False, edgecolor="k", lw=1.0,
                                   zorder=1))
            lo, hi = np.minimum(lo, b[:2]), np.maximum(hi, b[2:])
        pad = 0.03 * float(np.max(hi - lo))
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")

    def _points_per_mm(self, fig, ax):
        """Length of one mm of the data in points, once the aspect is applied."""
        ax.apply_aspect()
        width_pt = ax.get_window_extent().width * 72.0 / fig.dpi
        return width_pt / float(np.diff(ax.get_xlim())[0])

    def _chains(self, ax, s, lw_max, faded=False):
        """Contact segments between centres, width proportional to |fn| (the largest lw_max):
        compression (fn > 0) and tension in intact bonds (fn < 0). Returns (n comp, n tension, fmax)."""
        fn, idx = s["fn"], s["index"]
        comp = fn > 0
        tens = (fn < 0) & (s["bonded"] == 1)
        drawn = comp | tens
        fmax = float(np.max(np.abs(fn[drawn]))) if drawn.any() else 0.0
        if fmax > 0:
            seg = s["x"][idx] * 1e3  # M x 2 (ends) x 2 (x, y)
            for sel, col in ((comp, "0.7" if faded else "k"), (tens, "#f2a0a0" if faded else "tab:red")):
                if sel.any():
                    ax.add_collection(LineCollection(seg[sel], linewidths=lw_max * np.abs(fn[sel]) / fmax,
                                                     colors=col, capstyle="round", zorder=2))
        return int(comp.sum()), int(tens.sum()), fmax

    def _force_chains(self, run, s, t):
        has_bonds = "bond_rows" in s
        fig, axes = plt.subplots(1, 2 if has_bonds else 1, figsize=(13 if has_bonds else 6.5, 6.5), squeeze=False)
        axes = axes[0]
        for ax in axes:
            self._snapshot_axes(ax, s)
        d_mm = 2e3 * float(np.mean(s["r"])) if len(s["r"]) else 1.0
        lw_max = float(np.clip(0.6 * d_mm * self._points_per_mm(fig, axes[0]), 0.8, 8.0))
        ncomp, ntens, fmax = self._chains(axes[0], s, lw_max)
        handles = [Line2D([], [], color="k", lw=lw_max, label=f"compression ({ncomp}), width ∝ f_n")]
        if has_bonds or ntens:
            handles.append(Line2D([], [], color="tab:red", lw=lw_max / 2, label=f"tension in bonds ({ntens})"))
        axes[0].legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2,
                       title=f"largest |f_n| = {fmax:.4g} N")
        axes[0].set_title(f"{run.label}\nforce chains, {s['title']}")
        line = (f"{t}: force chains: {ncomp} contacts in compression, {ntens} bonds in tension, "
                f"largest |fn| = {fmax:.6g} N")
        if fmax == 0:
            self.rep.note(f"{t}: no contact carries a normal force")
        if has_bonds:
            ax = axes[1]
            self._chains(ax, s, lw_max, faded=True)
            rows, st = s["bond_rows"], s["bond_state"]
            mid = 0.5 * (s["x"][rows[:, 0]] + s["x"][rows[:, 1]]) * 1e3 if len(rows) else np.zeros((0, 2))
            intact = st == 0
            ax.plot(mid[intact, 0], mid[intact, 1], ".", ms=2, color="0.6", alpha=0.6, ls="none",
                    label=f"intact ({int(intact.sum())})")
            counts = {}
            for mode, (col, mk) in MODE_STYLE.items():
                sel = st == mode
                counts[mode] = int(sel.sum())
                if sel.any():
                    ax.plot(mid[sel, 0], mid[sel, 1], mk, ms=4, color=col, mec="k", mew=0.3, ls="none",
                            label=f"{MODE_NAMES[mode]} ({counts[mode]})")
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=4, title="bonds")
            ax.set_title(f"{run.label}\nbroken bonds over the force chains, {s['title']}")
            line += (f"; bonds: {int(intact.sum())} intact, {int((~intact).sum())} broken ("
                     + ", ".join(f"{MODE_NAMES[k]} {counts[k]}" for k in MODE_STYLE) + ")")
            if s["bonds_unknown"]:
                self.rep.note(f"{t}: {s['bonds_unknown']} bonds name particles not in the snapshot, not drawn")
        self.rep.out(line)
        self.save(fig, self._snapshot_name("force_chains", run, s["step"]))

    def _velocity(self, run, s, t):
        x, v = s["x"], s["v"]
        fit = affine_fit(x, v)
        panels = [("velocity", v)]
        if fit is not None:
            a, L = fit
            vrel = v - (a + x @ L.T)
            panels.append(("velocity relative to the affine fit v = a + L x", vrel))
            self.rep.out(f"{t}: velocity: rms |v| = {rms_speed(v) * 1e3:.4g} mm/s; affine fit L = [[{L[0, 0]:.4g}, "
                         f"{L[0, 1]:.4g}], [{L[1, 0]:.4g}, {L[1, 1]:.4g}]] 1/s (dvx/dx, dvx/dy; dvy/dx, dvy/dy), "
                         f"a = ({a[0] * 1e3:.4g}, {a[1] * 1e3:.4g}) mm/s; "
                         f"rms |v - (a + L x)| = {rms_speed(vrel) * 1e3:.4g} mm/s")
        else:
            self.rep.note(f"{t}: too few disks for an affine fit of the velocity; one panel only")
        fig, axes = plt.subplots(1, len(panels), figsize=(6.8 * len(panels), 6.5), squeeze=False)
        d_mm = 2e3 * float(np.mean(s["r"])) if len(s["r"]) else 1.0
        for ax, (name, u) in zip(axes[0], panels):
            self._snapshot_axes(ax, s)
            mag = np.hypot(u[:, 0], u[:, 1]) * 1e3  # mm/s
            vref = float(np.percentile(mag, 98)) if len(mag) else 0.0
            if vref > 0:
                # An arrow of the 98th-percentile speed is 1.5 mean diameters long.
                q = ax.quiver(x[:, 0] * 1e3, x[:, 1] * 1e3, u[:, 0] * 1e3, u[:, 1] * 1e3, mag, cmap="viridis",
                              angles="xy", scale_units="xy", scale=vref / (1.5 * d_mm), width=0.003, zorder=3)
                key = float(f"{vref:.1g}")
                ax.quiverkey(q, 0.88, 1.015, key, f"{key:g} mm/s", labelpos="W", coordinates="axes",
                             fontproperties={"size": 7})
                fig.colorbar(q, ax=ax, shrink=0.7, label="speed (mm/s)")
            else:
                self.rep.note(f"{t}: {name}: all zero, no arrows")
            ax.set_title(f"{run.label}\n{name}, {s['title']}", fontsize=9, pad=14)
        self.save(fig, self._snapshot_name("velocity", run, s["step"]))


# ----------------------------------------------------------------------------------------------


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
    runs = [Run(p, t) for p, t in zip(a.outdirs, make_tags(a.outdirs))]
    for run in runs:
        have = [n for n in ("history", "stages", "breakage", "final", "specimen") if getattr(run, n) is not None]
        rep.out(f"run {run.tag}: {run.path} ({', '.join(f + '.csv' for f in have) or 'no outputs'})")
        if run.history is None:
            rep.note(f"[{run.tag}] no history.csv")
        elif "q" not in run.history:
            rep.note(f"[{run.tag}] history.csv has no wall-box columns (no box of four walls)")
    figs = Figures(runs, figdir, rep, a.rate_step, a.dpi, strains, a.smooth)
    figs.specimen()
    figs.isotropic()
    figs.biaxial()
    figs.envelope()
    figs.bond_maps()
    figs.snapshot_figures()
    summary = os.path.join(figdir, "summary.txt")
    rep.out(f"wrote {summary}")
    rep.write(summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
