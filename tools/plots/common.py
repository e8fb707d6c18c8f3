"""What the figure modules share: the report every number goes to, the runs as the figures see
them, the figure folder and its settings, number formats and styles."""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import analysis  # noqa: E402
import bdem_data  # noqa: E402

MODE_STYLE = {1: ("tab:red", "o"), 2: ("tab:orange", "^"), 3: ("tab:blue", "s")}  # bdem_data.MODE_NAMES
BRANCH_STYLE = {"loading": ("-", "o"), "unloading": ("--", "v"), "reloading": (":", "^")}


class Report:
    """Every printed line goes to stdout and to summary.txt."""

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


def angle(sin_phi):
    """The mobilised friction angle of q/p = sin_phi, printed ("n/a" outside (-1, 1))."""
    phi = analysis.friction_angle(sin_phi)
    return f"{phi:.4g} deg" if phi is not None else "n/a"


class StudyRun(bdem_data.Run):
    """A run with what the figures derive from it: R_t of its bond stage (N, None without
    stages.csv), its biaxial stages (analysis.extract_biaxial) and its legend label."""

    def __init__(self, path, tag):
        super().__init__(path, tag)
        self.rt = analysis.bond_strength(self.stage_rows())
        self.biaxial = analysis.extract_biaxial(self.history, self.stage_rows(), self.scene_stages())
        self.label = self.tag + self._label_suffix()

    def _label_suffix(self):
        parts = []
        if self.rt is not None:
            parts.append(f"R_t = {self.rt / self.thickness / 1e3:.4g} kN/m")
        if self.biaxial:
            parts.append(f"σ2 = {self.biaxial[0]['confining'] / 1e3:.4g} kPa")
        return " (" + ", ".join(parts) + ")" if parts else ""


class Figures:
    """The runs, the figure folder, the report and the settings of one figures.py call."""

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
