"""Figure 6: the broken-bond map, every failed bond (breakage.csv) where it failed, over the final
disks (final.csv)."""
import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.patches import Circle

from bdem_data import MODE_NAMES
from plots.common import MODE_STYLE, plt


def draw(figs):
    for run in figs.runs:
        if not run.has("final", "x", "y", "r"):
            figs.rep.skip(f"[{run.tag}] broken-bond map", "no final.csv (output.final_state = false?)")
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
        figs.rep.out(f"[{run.tag}] broken bonds: {total} ("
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
        figs.save(fig, figs.per_run_name("broken_bonds_map", run))
