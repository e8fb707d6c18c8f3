"""Figures 7 and 8, from the HDF5 snapshots (docs/snapshots.md): force chains with the broken-bond
map over them, and the particle velocity field, whole and relative to the best affine field."""
import os

import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle

import analysis
import bdem_data
from bdem_data import MODE_NAMES
from plots.common import MODE_STYLE, pct, plt


def draw(figs):
    rep = figs.rep
    what = "force chains, particle velocity field"
    if bdem_data.h5py is None:
        rep.skip(what, "h5py is not installed (Debian: apt-get install python3-h5py)")
        return
    for run in figs.runs:
        if not run.snapshots:
            rep.skip(f"{what} [{run.tag}]", f"no snapshots ({os.path.join(run.path, 'snapshots', '*.h5')})")
            continue
        meta = []
        for path in run.snapshots:
            m = bdem_data.snapshot_meta(path)
            if m is None:
                rep.note(f"[{run.tag}] {path}: not a readable HDF5 file, left out")
            else:
                meta.append(m)
        if not meta:
            rep.skip(f"{what} [{run.tag}]", "no readable snapshot")
            continue
        chosen = analysis.choose_snapshots(meta, figs.snapshot_strains)
        if chosen[0][1]:
            how = "nearest in eps_a to " + ", ".join(pct(e) for e in figs.snapshot_strains)
        else:
            how = "all files" + ("" if figs.snapshot_strains is None else ", which have no eps_a")
        rep.out(f"== snapshots [{run.tag}]: {len(chosen)} of {len(meta)} ({how})")
        for m, targets in chosen:
            s = bdem_data.read_snapshot(m["path"])
            if isinstance(s, str):
                rep.note(f"[{run.tag}] snapshot left out: {s}")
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
            rep.out(f"{t} ({'; '.join(state)}): {len(s['id'])} disks, {len(s['fn'])} contacts")
            _force_chains(figs, run, s, t)
            _velocity(figs, run, s, t)


def _name(figs, base, run, step):
    return f"{base}_{run.tag}_{step:010d}.png" if figs.multi else f"{base}_{step:010d}.png"


def _axes(ax, s):
    """Faint disks, the walls' box, equal aspect, limits and labels in mm."""
    x, r = s["x"] * 1e3, s["r"] * 1e3
    disks = [Circle((a, b), c) for (a, b), c in zip(x, r)]
    ax.add_collection(PatchCollection(disks, facecolor="none", edgecolor="0.85", linewidth=0.3, zorder=0))
    lo = np.min(x - r[:, None], axis=0) if len(x) else np.zeros(2)
    hi = np.max(x + r[:, None], axis=0) if len(x) else np.ones(2)
    if s["box"] is not None:
        b = s["box"] * 1e3
        ax.add_patch(Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], fill=False, edgecolor="k", lw=1.0, zorder=1))
        lo, hi = np.minimum(lo, b[:2]), np.maximum(hi, b[2:])
    pad = 0.03 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")


def _points_per_mm(fig, ax):
    """Length of one mm of the data in points, once the aspect is applied."""
    ax.apply_aspect()
    width_pt = ax.get_window_extent().width * 72.0 / fig.dpi
    return width_pt / float(np.diff(ax.get_xlim())[0])


def _chains(ax, s, lw_max, faded=False):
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


def _force_chains(figs, run, s, t):
    has_bonds = "bond_rows" in s
    fig, axes = plt.subplots(1, 2 if has_bonds else 1, figsize=(13 if has_bonds else 6.5, 6.5), squeeze=False)
    axes = axes[0]
    for ax in axes:
        _axes(ax, s)
    d_mm = 2e3 * float(np.mean(s["r"])) if len(s["r"]) else 1.0
    lw_max = float(np.clip(0.6 * d_mm * _points_per_mm(fig, axes[0]), 0.8, 8.0))
    ncomp, ntens, fmax = _chains(axes[0], s, lw_max)
    handles = [Line2D([], [], color="k", lw=lw_max, label=f"compression ({ncomp}), width ∝ f_n")]
    if has_bonds or ntens:
        handles.append(Line2D([], [], color="tab:red", lw=lw_max / 2, label=f"tension in bonds ({ntens})"))
    axes[0].legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2,
                   title=f"largest |f_n| = {fmax:.4g} N")
    axes[0].set_title(f"{run.label}\nforce chains, {s['title']}")
    line = (f"{t}: force chains: {ncomp} contacts in compression, {ntens} bonds in tension, "
            f"largest |fn| = {fmax:.6g} N")
    if fmax == 0:
        figs.rep.note(f"{t}: no contact carries a normal force")
    if has_bonds:
        ax = axes[1]
        _chains(ax, s, lw_max, faded=True)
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
            figs.rep.note(f"{t}: {s['bonds_unknown']} bonds name particles not in the snapshot, not drawn")
    figs.rep.out(line)
    figs.save(fig, _name(figs, "force_chains", run, s["step"]))


def _velocity(figs, run, s, t):
    x, v = s["x"], s["v"]
    fit = analysis.affine_fit(x, v)
    panels = [("velocity", v)]
    if fit is not None:
        a, L = fit
        vrel = v - (a + x @ L.T)
        panels.append(("velocity relative to the affine fit v = a + L x", vrel))
        figs.rep.out(f"{t}: velocity: rms |v| = {analysis.rms_speed(v) * 1e3:.4g} mm/s; affine fit L = "
                     f"[[{L[0, 0]:.4g}, {L[0, 1]:.4g}], [{L[1, 0]:.4g}, {L[1, 1]:.4g}]] 1/s (dvx/dx, dvx/dy; "
                     f"dvy/dx, dvy/dy), a = ({a[0] * 1e3:.4g}, {a[1] * 1e3:.4g}) mm/s; "
                     f"rms |v - (a + L x)| = {analysis.rms_speed(vrel) * 1e3:.4g} mm/s")
    else:
        figs.rep.note(f"{t}: too few disks for an affine fit of the velocity; one panel only")
    fig, axes = plt.subplots(1, len(panels), figsize=(6.8 * len(panels), 6.5), squeeze=False)
    d_mm = 2e3 * float(np.mean(s["r"])) if len(s["r"]) else 1.0
    for ax, (name, u) in zip(axes[0], panels):
        _axes(ax, s)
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
            figs.rep.note(f"{t}: {name}: all zero, no arrows")
        ax.set_title(f"{run.label}\n{name}, {s['title']}", fontsize=9, pad=14)
    figs.save(fig, _name(figs, "velocity", run, s["step"]))
