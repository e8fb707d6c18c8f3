"""Figure 0: the void ratios of the specimen's horizontal layers (specimen.csv)."""
import numpy as np

import analysis
from plots.common import plt


def draw(figs):
    runs = [r for r in figs.runs if r.has("specimen", "layer", "y_bottom", "y_top", "e")]
    if not runs:
        figs.rep.skip("specimen layers", "no specimen.csv")
        return
    figs.rep.out("== specimen (void ratios of the horizontal bands of specimen.csv)")
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    for run in runs:
        s = run.specimen
        ym = 0.5 * (s["y_bottom"] + s["y_top"]) * 1e3
        ax.plot(s["e"], ym, "o-", color=figs.colors[run.tag], label=run.label)
        vals = ", ".join(f"{v:.4f}" for v in s["e"])
        mean = analysis.layer_mean(s["e"], s["y_bottom"], s["y_top"])
        figs.rep.out(f"[{run.tag}] layer void ratios (bottom to top): {vals}; "
                     f"height-weighted mean {mean:.4f}, spread {np.ptp(s['e']):.4f}")
        # Empty fields (a box without an interior, a band without a disk) read as text: skipped.
        if run.has("specimen", "y_bottom_interior", "y_top_interior", "e_interior") and all(
                isinstance(s[c], np.ndarray) for c in ("y_bottom_interior", "y_top_interior", "e_interior")):
            # The layers' interior, away from the walls (the box shrunk by two largest diameters).
            yi = 0.5 * (s["y_bottom_interior"] + s["y_top_interior"]) * 1e3
            ax.plot(s["e_interior"], yi, "s--", color=figs.colors[run.tag], mfc="none",
                    label=f"{run.label}, away from the walls")
            vals = ", ".join(f"{v:.4f}" for v in s["e_interior"])
            figs.rep.out(f"[{run.tag}] away from the walls: {vals}; spread {np.ptp(s['e_interior']):.4f}")
    ax.set_xlabel("planar void ratio e of the layer (–)")
    ax.set_ylabel("layer mid-height y (mm)")
    ax.set_title("Specimen: void ratio by layer")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    figs.save(fig, "specimen_layers.png")
