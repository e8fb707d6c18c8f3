"""Readers of a bdem output folder (README.md, "Outputs"), shared by tools/figures.py and
tools/check_snapshots.py: the CSV files as numpy columns, scene.resolved.toml, the HDF5 snapshots
(docs/snapshots.md) and their attributes, and the names bdem gives stage kinds and bond failure
modes.

Needs numpy; tomllib (Python >= 3.11) for the scene, and h5py for the snapshots: without either,
what needs it is reported as absent (read_scene returns None; `h5py` is None here).
"""
import csv
import glob
import os
import re

import numpy as np

try:
    import tomllib
except ImportError:  # Python < 3.11: scene metadata is optional
    tomllib = None

try:
    import h5py
except ImportError:  # the snapshots cannot be read
    h5py = None


class Stage:
    """The kinds of stage, as stages.csv's `kind` column and the scene's [[stages]] `kind` name
    them (docs/scene-format.md); a snapshot's `stage` attribute names the kind running, or RUN."""

    CONSOLIDATE = "consolidate"
    BOND = "bond"
    ISOTROPIC = "isotropic"
    BIAXIAL = "biaxial"
    RUN = "run"


# Bond failure modes, as breakage.csv's `mode` and a snapshot's /bonds/state give them (0: intact).
MODE_NAMES = {1: "tension", 2: "tension-shear", 3: "compression-shear"}


# ----------------------------------------------------------------------------------------------
# CSV files and the scene.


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


def read_rows(path):
    """The rows of a CSV file as dicts of column name -> text as written, or None if the file is
    missing."""
    if not os.path.isfile(path):
        return None
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def has_columns(table, *cols):
    """Whether a read_csv table exists, has rows and has every column of cols."""
    return table is not None and table["_n"] > 0 and all(c in table for c in cols)


def read_scene(path):
    """scene.resolved.toml as a dict, or None (no file, not TOML, or no tomllib)."""
    if tomllib is None or not os.path.isfile(path):
        return None
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except (tomllib.TOMLDecodeError, OSError):
        return None


class Run:
    """The outputs of one bdem run folder: each CSV file as read_csv gives it (None if absent),
    the snapshot files, the resolved scene (a dict, empty if absent), the disks' thickness and the
    target void ratio of a generated specimen."""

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

    def has(self, table, *cols):
        return has_columns(getattr(self, table), *cols)

    def stage_rows(self):
        """stages.csv as a list of dicts, in file order."""
        if not self.has("stages", "stage", "kind", "steps"):
            return []
        s = self.stages
        names = [k for k in s if k != "_n"]
        return [{k: s[k][i] for k in names} for i in range(s["_n"])]

    def scene_stages(self):
        """The scene's [[stages]] tables, in order."""
        return self.scene.get("stages", [])


# ----------------------------------------------------------------------------------------------
# Snapshots (HDF5, docs/snapshots.md).


def attr_scalar(value):
    """An attribute value as a Python scalar or string (None if it is not a single value).
    Scalar and one-element attributes are both accepted; strings may be fixed or variable length."""
    if isinstance(value, np.ndarray):
        if value.size != 1:
            return None
        value = value.reshape(-1)[0]
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.generic):
        return value.item()
    return value


def attr_value(value):
    """An attribute value as a Python value: a single value as attr_scalar gives it, an array of
    several values (or none) as it is."""
    if isinstance(value, np.ndarray) and value.size != 1:
        return value
    return attr_scalar(value)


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
