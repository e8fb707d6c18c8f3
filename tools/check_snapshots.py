#!/usr/bin/python3
"""Checks the HDF5 snapshots of a bdem run against their specification (docs/snapshots.md).

Usage: /usr/bin/python3 tools/check_snapshots.py OUTDIR

Reads the XDMF indexes OUTDIR/snapshots/particles.xdmf, contacts.xdmf and walls.xdmf (XDMF 3:
each a temporal collection, named after its grid, of uniform grids of that name, each with a
Time) and checks

- every HDF DataItem: the file exists (relative to the XDMF file's folder), the dataset exists,
  its shape equals Dimensions and its type matches NumberType/Precision;
- the grids: Polyvertex topology (1 node an element) on the connectivity /particles/index and XY
  geometry on /particles/position for `particles`; Polyline topology (2 nodes an element) on
  /contacts/index, the same geometry and cell attributes fn, fs, bonded, mode for `contacts`;
  Polyline topology on /walls/index, geometry /walls/ends and cell attributes normal, velocity,
  force, contacts for `walls`; element counts equal to the table rows;
- Time values strictly increasing, equal to the files' `time` attribute; the three indexes
  naming the same files at the same times;
- every snapshot file (those the indexes name, and any other OUTDIR/snapshots/*.h5): root
  attributes, the `sizes` attribute against the tables, datasets with their types and shapes
  (N rows for particle tables, M for contact tables, B for bond tables, W for wall tables), ids
  strictly increasing, pairs with id1 < id2 in increasing order, /particles/index 0..N-1,
  /contacts/index pointing at the rows of id1 and id2, bonded in {0, 1}, mode and state in 0..3,
  bonded coordination and bond states consistent with the contact table, wall normals of unit
  length, each wall's segment on its line, the walls' segments spanning the box attribute;
- against the run's other outputs, where OUTDIR has them: at a snapshot step with a row in
  history.csv, its time, the contacts carrying a force (`contacts`), the bonded ones
  (`bonds_intact`, except where stages.csv shows a stage of no steps ending at that step: a
  bonding stage forms its bonds after the step's history row) and the box attributes eps_a,
  eps_v, e, p, q; the number of disks against summary.json's `particles`.

Prints one line per problem and exits 1 if there is any; otherwise prints a one-line summary and
exits 0. Exits 2 on a usage error and 77 (a skipped test) when h5py cannot be imported.
"""
import glob
import json
import math
import os
import re
import sys
import xml.etree.ElementTree as ET

try:
    import numpy as np
    import h5py
except ImportError as err:
    print(f"check_snapshots.py: skipped: {err} (Debian: apt-get install python3-h5py)")
    sys.exit(77)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bdem_data import attr_scalar, read_rows  # noqa: E402

SCHEMA = "bdem-snapshot"
SCHEMA_VERSION = 2
GRIDS = ("particles", "contacts", "walls")
FILE_NAME = re.compile(r"^snap_(\d{10})\.h5$")

# Datasets of a snapshot: name -> (kind, item size, columns or None for a 1-D table).
# kind is numpy's dtype kind: 'i' signed integer, 'f' floating point.
PARTICLES = {
    "id": ("i", 8, None),
    "index": ("i", 8, None),
    "position": ("f", 8, 2),
    "radius": ("f", 8, None),
    "velocity": ("f", 8, 3),
    "omega": ("f", 8, None),
    "theta": ("f", 8, None),
    "force": ("f", 8, 3),
    "torque": ("f", 8, None),
    "bonds": ("i", 4, None),
}
CONTACTS = {
    "id": ("i", 8, 2),
    "index": ("i", 8, 2),
    "fn": ("f", 8, None),
    "fs": ("f", 8, None),
    "bonded": ("i", 1, None),
    "mode": ("i", 1, None),
}
BONDS = {
    "id": ("i", 8, 2),
    "state": ("i", 1, None),
}
WALLS = {
    "point": ("f", 8, 2),
    "normal": ("f", 8, 3),
    "velocity": ("f", 8, 3),
    "force": ("f", 8, 3),
    "contacts": ("i", 8, None),
    "index": ("i", 8, 2),
}
# Root attributes present when the scene has a box of walls (all or none).
BOX_ATTRS = ("eps_a", "eps_v", "e", "p", "q", "box")
CELL_ATTRS = {"contacts": ("fn", "fs", "bonded", "mode"), "walls": ("normal", "velocity", "force", "contacts")}
# Per grid: topology, nodes per element, connectivity dataset, geometry dataset, rows of the
# geometry per element row (None: the particle table).
TOPOLOGY = {"particles": ("Polyvertex", 1, "/particles/index", "/particles/position"),
            "contacts": ("Polyline", 2, "/contacts/index", "/particles/position"),
            "walls": ("Polyline", 2, "/walls/index", "/walls/ends")}

# XDMF NumberType/Precision -> the (kind, item size) of the datasets it may describe. An int8
# dataset may be declared Char or UChar.
XDMF_TYPES = {
    ("int", 1): {("i", 1)}, ("int", 2): {("i", 2)}, ("int", 4): {("i", 4)}, ("int", 8): {("i", 8)},
    ("uint", 1): {("u", 1)}, ("uint", 2): {("u", 2)}, ("uint", 4): {("u", 4)}, ("uint", 8): {("u", 8)},
    ("float", 4): {("f", 4)}, ("float", 8): {("f", 8)},
    ("char", 1): {("i", 1)}, ("uchar", 1): {("u", 1), ("i", 1)},
}


class Problems:
    """Collects problems; each is printed at once as one line."""

    def __init__(self):
        self.count = 0

    def __call__(self, where, what):
        self.count += 1
        print(f"{where}: {what}")


def dtype_name(kind, size):
    return {"i": "int", "u": "uint", "f": "float"}.get(kind, kind) + str(8 * size)


# ----------------------------------------------------------------------------------------------
# One snapshot file against the specification.


class Snapshot:
    """What the checks of one file found: step, time, N, M (None where unknown)."""

    def __init__(self, path):
        self.path = path
        self.step = None
        self.time = None
        self.n = None
        self.m = None
        self.w = None
        self.attrs = {}
        self.forced = None  # contacts carrying a force
        self.bonded = None  # contacts with an intact bond
        self.datasets = 0


def check_attrs(f, where, snap, problem):
    a = f.attrs
    snap.attrs = {k: attr_scalar(a[k]) for k in a if k != "box"}
    for name in ("schema", "schema_version", "bdem_version", "step", "time", "ranks", "stage"):
        if name not in a:
            problem(where, f"root attribute '{name}' missing")
    if "schema" in a:
        v = attr_scalar(a["schema"])
        if v != SCHEMA:
            problem(where, f"root attribute schema is {v!r}, not {SCHEMA!r}")
    if "schema_version" in a:
        v = a["schema_version"]
        if np.asarray(v).dtype.kind not in "iu" or attr_scalar(v) != SCHEMA_VERSION:
            problem(where, f"root attribute schema_version is {attr_scalar(v)!r}, not the integer {SCHEMA_VERSION}")
    for name in ("bdem_version", "stage"):
        if name in a and not isinstance(attr_scalar(a[name]), str):
            problem(where, f"root attribute {name} is not a string")
    if "step" in a:
        v = a["step"]
        if np.asarray(v).dtype.kind not in "iu" or attr_scalar(v) is None:
            problem(where, "root attribute step is not an integer")
        else:
            snap.step = int(attr_scalar(v))
            if np.asarray(v).dtype.itemsize != 8:
                problem(where, f"root attribute step is {np.asarray(v).dtype}, not int64")
    if "time" in a:
        v = attr_scalar(a["time"])
        if not isinstance(v, float) or not math.isfinite(v):
            problem(where, f"root attribute time is {v!r}, not a finite float")
        else:
            snap.time = v
    if "ranks" in a:
        v = a["ranks"]
        if np.asarray(v).dtype.kind not in "iu" or attr_scalar(v) is None or attr_scalar(v) < 1:
            problem(where, f"root attribute ranks is {attr_scalar(v)!r}, not an integer >= 1")
    present = [k for k in BOX_ATTRS if k in a]
    if present and len(present) != len(BOX_ATTRS):
        missing = [k for k in BOX_ATTRS if k not in a]
        problem(where, f"box attributes incomplete: has {', '.join(present)} but not {', '.join(missing)}")
    for name in BOX_ATTRS[:-1]:
        if name in a:
            v = attr_scalar(a[name])
            if not isinstance(v, float) or not math.isfinite(v):
                problem(where, f"root attribute {name} is {v!r}, not a finite float")
    if "box" in a:
        b = np.asarray(a["box"])
        if b.shape != (4,) or b.dtype.kind != "f":
            problem(where, f"root attribute box has shape {b.shape} and type {b.dtype}, not 4 doubles")
        elif not (np.all(np.isfinite(b)) and b[0] < b[2] and b[1] < b[3]):
            problem(where, f"root attribute box {b.tolist()} is not xmin, ymin, xmax, ymax with xmin < xmax, "
                           f"ymin < ymax")
    m = FILE_NAME.match(os.path.basename(snap.path))
    if not m:
        problem(where, "file name is not snap_STEP.h5 with STEP of 10 digits")
    elif snap.step is not None and int(m.group(1)) != snap.step:
        problem(where, f"root attribute step = {snap.step} but the file name says {int(m.group(1))}")


def first_bad(mask):
    """Index of the first True of a boolean array."""
    return int(np.nonzero(mask)[0][0])


def read_table(f, group, spec, rows, where, snap, problem):
    """Reads the datasets of a group, checking type and shape. rows is the expected number of
    rows (None: taken from the first dataset, which the others must then match). Returns
    (dict name -> array of the valid datasets, rows)."""
    out = {}
    if group not in f or not isinstance(f[group], h5py.Group):
        problem(where, f"group /{group} missing")
        return out, rows
    for name, (kind, size, cols) in spec.items():
        path = f"/{group}/{name}"
        if path not in f or not isinstance(f[path], h5py.Dataset):
            problem(where, f"dataset {path} missing")
            continue
        snap.datasets += 1
        ds = f[path]
        ok = True
        if ds.dtype.kind != kind or ds.dtype.itemsize != size:
            problem(where, f"{path} is {ds.dtype}, not {dtype_name(kind, size)}")
            ok = False
        want_ndim = 1 if cols is None else 2
        if len(ds.shape) != want_ndim or (cols is not None and ds.shape[1] != cols):
            shape = "(rows,)" if cols is None else f"(rows, {cols})"
            problem(where, f"{path} has shape {ds.shape}, not {shape}")
            continue
        if rows is None:
            rows = ds.shape[0]
        elif ds.shape[0] != rows:
            problem(where, f"{path} has {ds.shape[0]} rows, not {rows} like the other /{group} tables")
            ok = False
        if ok:
            out[name] = ds[()]
            if kind == "f" and not np.all(np.isfinite(out[name])):
                bad = ~np.isfinite(out[name]).reshape(len(out[name]), -1).all(axis=1)
                problem(where, f"{path} has non-finite values (first at row {first_bad(bad)})")
    return out, rows


def check_pairs(ids, path, where, problem):
    """id1 < id2 in every row, rows strictly increasing in (id1, id2). True if both hold."""
    if len(ids) == 0:
        return True
    ok = True
    bad = ids[:, 0] >= ids[:, 1]
    if bad.any():
        k = first_bad(bad)
        problem(where, f"{path}: {int(bad.sum())} rows without id1 < id2 (first row {k}: {ids[k].tolist()})")
        ok = False
    a, b = ids[:-1], ids[1:]
    order = (a[:, 0] < b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] < b[:, 1]))
    if not order.all():
        k = first_bad(~order)
        problem(where, f"{path}: rows not strictly increasing in (id1, id2) (row {k + 1}: {b[k].tolist()} "
                       f"after {a[k].tolist()})")
        ok = False
    return ok


def check_file(path, problem):
    """Checks one snapshot file against docs/snapshots.md. Returns a Snapshot."""
    snap = Snapshot(path)
    where = path
    try:
        f = h5py.File(path, "r")
    except OSError as err:
        problem(where, f"not a readable HDF5 file ({err})")
        return snap
    with f:
        check_attrs(f, where, snap, problem)
        p, n = read_table(f, "particles", PARTICLES, None, where, snap, problem)
        c, m = read_table(f, "contacts", CONTACTS, None, where, snap, problem)
        w, nw = read_table(f, "walls", WALLS, None, where, snap, problem)
        snap.n, snap.m, snap.w = n, m, nw
        if "bonds" in f:
            b, nb = read_table(f, "bonds", BONDS, None, where, snap, problem)
        else:
            b, nb = None, 0
        check_sizes(f, (n, m, nb, nw), where, problem)
        if "index" in p and not np.array_equal(p["index"], np.arange(len(p["index"]))):
            problem(where, "/particles/index is not 0, 1, ..., N-1")
        check_walls(f, w, nw, where, problem)
        if "fn" in c and "fs" in c and "bonded" in c:
            snap.forced = int(np.sum((c["fn"] != 0) | (c["fs"] != 0)))
            snap.bonded = int(np.sum(c["bonded"] == 1))
        pid = p.get("id")
        if pid is not None and len(pid) > 1 and not np.all(np.diff(pid) > 0):
            k = first_bad(np.diff(pid) <= 0)
            problem(where, f"/particles/id not strictly increasing (row {k + 1}: {pid[k + 1]} after {pid[k]})")
            pid = None
        if "radius" in p and np.any(p["radius"] <= 0):
            problem(where, f"/particles/radius: {int(np.sum(p['radius'] <= 0))} radii <= 0")
        for name in ("velocity", "force"):
            if name in p and len(p[name]) and np.any(p[name][:, 2] != 0):
                problem(where, f"/particles/{name}: third component not 0 in {int(np.sum(p[name][:, 2] != 0))} rows")
        if "bonds" in p and np.any(p["bonds"] < 0):
            problem(where, "/particles/bonds has negative counts")
        check_contacts(p, pid, c, b, n, m, where, problem)
        if b is not None:
            check_bonds(p, pid, c, b, where, problem)
    return snap


def check_sizes(f, rows, where, problem):
    """The root attribute sizes: N, M, B, W as the tables have them (B = 0 without /bonds)."""
    if "sizes" not in f.attrs:
        problem(where, "root attribute 'sizes' missing")
        return
    sizes = np.ravel(f.attrs["sizes"]).tolist()
    if None not in rows and sizes != list(rows):
        problem(where, f"root attribute sizes is {sizes}, but the tables have N, M, B, W = {list(rows)} rows")


def check_walls(f, w, nw, where, problem):
    """Wall normals of unit length; /walls/index the pairs (2k, 2k+1) of /walls/ends, each a
    segment on its wall's line; with a box of four walls, the segments span the box."""
    if "/walls/ends" not in f or not isinstance(f["/walls/ends"], h5py.Dataset):
        problem(where, "dataset /walls/ends missing")
        return
    ends = f["/walls/ends"][()]
    if nw is None or ends.shape != (2 * nw, 2) or ends.dtype.kind != "f":
        problem(where, f"/walls/ends has shape {ends.shape} and type {ends.dtype}, not ({2 * (nw or 0)}, 2) float64 "
                       "(two ends a wall)")
        return
    if "index" in w and not np.array_equal(w["index"], np.arange(2 * nw).reshape(-1, 2)):
        problem(where, "/walls/index is not the pairs of ends (0, 1), (2, 3), ...")
    if "normal" not in w or "point" not in w or nw == 0:
        return
    nrm = w["normal"]
    if np.any(np.abs(np.hypot(nrm[:, 0], nrm[:, 1]) - 1) > 1e-12) or np.any(nrm[:, 2] != 0):
        problem(where, "/walls/normal: not unit vectors in the plane")
        return
    scale = max(float(np.abs(ends).max()), 1e-300)
    for k in range(nw):
        off = (ends[2 * k:2 * k + 2] - w["point"][k]) @ nrm[k, :2]
        if np.any(np.abs(off) > 1e-12 * scale):
            problem(where, f"wall {k}: its segment's ends lie {off.tolist()} m off its line")
    if "box" in f.attrs:
        box = np.ravel(f.attrs["box"]).tolist()
        axis = [tuple(v) for v in nrm[:, :2].tolist()]
        if all(a in axis for a in ((1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0))):
            span = [ends[:, 0].min(), ends[:, 1].min(), ends[:, 0].max(), ends[:, 1].max()]
            if span != box:
                problem(where, f"the walls' segments span {span}, not the box attribute {box}")


def check_contacts(p, pid, c, b, n, m, where, problem):
    cid = c.get("id")
    if cid is not None and not check_pairs(cid, "/contacts/id", where, problem):
        cid = None
    for name, allowed in (("bonded", (0, 1)), ("mode", (0, 1, 2, 3))):
        if name in c:
            bad = ~np.isin(c[name], allowed)
            if bad.any():
                k = first_bad(bad)
                problem(where, f"/contacts/{name}: {int(bad.sum())} values outside {set(allowed)} "
                               f"(row {k}: {c[name][k]})")
    if "bonded" in c and "mode" in c:
        bad = (c["bonded"] == 1) & (c["mode"] != 0)
        if bad.any():
            problem(where, f"/contacts: {int(bad.sum())} pairs with an intact bond have mode != 0 "
                           f"(first row {first_bad(bad)})")
    idx = c.get("index")
    if idx is not None and n is not None and len(idx):
        bad = (idx < 0) | (idx >= n)
        if bad.any():
            problem(where, f"/contacts/index: {int(bad.any(axis=1).sum())} rows outside 0..{n - 1} "
                           f"(first row {first_bad(bad.any(axis=1))})")
        elif pid is not None and cid is not None:
            bad = (pid[idx] != cid).any(axis=1)
            if bad.any():
                k = first_bad(bad)
                problem(where, f"/contacts/index: {int(bad.sum())} rows do not point at the rows of id1, id2 "
                               f"(first row {k}: index {idx[k].tolist()} holds ids {pid[idx[k]].tolist()}, "
                               f"/contacts/id {cid[k].tolist()})")
            elif "bonds" in p and "bonded" in c:
                # Bonded coordination: the intact bonds of each particle, from the contact table.
                inb = c["bonded"] == 1
                count = np.bincount(idx[inb].reshape(-1), minlength=n) if n else np.zeros(0, dtype=int)
                bad = count != p["bonds"]
                if bad.any():
                    k = first_bad(bad)
                    problem(where, f"/particles/bonds disagrees with the intact bonds of /contacts in {int(bad.sum())} "
                                   f"rows (first row {k}, id {pid[k]}: {p['bonds'][k]}, /contacts has {count[k]})")
    if b is None and "bonded" in c and "mode" in c and ((c["bonded"] != 0).any() or (c["mode"] != 0).any()):
        problem(where, "no /bonds group, but /contacts has bonded or broken pairs")


def check_bonds(p, pid, c, b, where, problem):
    bid = b.get("id")
    if bid is None or not check_pairs(bid, "/bonds/id", where, problem):
        return
    st = b.get("state")
    if st is not None:
        bad = ~np.isin(st, (0, 1, 2, 3))
        if bad.any():
            problem(where, f"/bonds/state: {int(bad.sum())} values outside 0..3 (first row {first_bad(bad)})")
            return
    if pid is not None and len(bid):
        bad = ~np.isin(bid, pid).all(axis=1)
        if bad.any():
            k = first_bad(bad)
            problem(where, f"/bonds/id: {int(bad.sum())} bonds name ids that are not particles (first row {k}: "
                           f"{bid[k].tolist()})")
    cid = c.get("id")
    if st is None or cid is None or "bonded" not in c or "mode" not in c:
        return
    state = {(int(i), int(j)): int(s) for (i, j), s in zip(bid, st)}
    bad = []
    for k, (i, j) in enumerate(cid):
        s = state.get((int(i), int(j)))
        want_bonded, want_mode = (0, 0) if s is None else (int(s == 0), s)
        if int(c["bonded"][k]) != want_bonded or int(c["mode"][k]) != want_mode:
            bad.append((k, s))
    if bad:
        k, s = bad[0]
        what = "not in /bonds" if s is None else f"/bonds/state {s}"
        problem(where, f"/contacts: {len(bad)} pairs whose bonded/mode disagree with /bonds (first row {k}, "
                       f"{cid[k].tolist()}: bonded {c['bonded'][k]}, mode {c['mode'][k]}, {what})")
    in_contacts = {(int(i), int(j)) for (i, j), bd in zip(cid, c["bonded"]) if bd == 1}
    missing = [ij for ij, s in state.items() if s == 0 and ij not in in_contacts]
    if missing:
        problem(where, f"/bonds: {len(missing)} intact bonds are not bonded pairs of /contacts "
                       f"(first {list(missing[0])})")


# ----------------------------------------------------------------------------------------------
# The XDMF indexes.


def local(tag):
    """Element name without an XML namespace."""
    return tag.rsplit("}", 1)[-1]


def children(el, name):
    return [c for c in el if local(c.tag) == name]


class XdmfCheck:
    """The XDMF index of one grid, `kind`, and the HDF5 data it names."""

    def __init__(self, xdmf, kind, problem, open_files):
        self.xdmf = xdmf
        self.kind = kind
        self.base = os.path.dirname(os.path.abspath(xdmf))
        self.problem = problem
        self.items = 0  # HDF data items checked
        self.open = open_files  # path -> h5py.File or None, shared by the indexes
        self.reported = set()  # files already reported missing or unreadable

    def h5(self, path):
        if path not in self.open:
            try:
                self.open[path] = h5py.File(path, "r")
            except OSError:
                self.open[path] = None
        return self.open[path]

    def steps(self):
        """Parses the file; returns its time steps, a list of (time string, uniform grid) in file
        order, or None."""
        where = self.xdmf
        try:
            root = ET.parse(self.xdmf).getroot()
        except (ET.ParseError, OSError) as err:
            self.problem(where, f"not readable XML ({err})")
            return None
        if local(root.tag) != "Xdmf":
            self.problem(where, f"root element is <{local(root.tag)}>, not <Xdmf>")
            return None
        if not str(root.get("Version", "")).startswith("3"):
            self.problem(where, f"Xdmf Version is {root.get('Version')!r}, not 3.x")
        tops = [g for d in children(root, "Domain") for g in children(d, "Grid")]
        if len(tops) != 1:
            self.problem(where, f"expected one Grid in Xdmf/Domain, found {len(tops)}")
            if not tops:
                return None
        top = tops[0]
        if top.get("GridType") != "Collection" or top.get("CollectionType") != "Temporal":
            self.problem(where, "Xdmf/Domain/Grid is not GridType=\"Collection\" CollectionType=\"Temporal\"")
        if top.get("Name") != self.kind:
            self.problem(where, f"the temporal collection is named {top.get('Name')!r}, not {self.kind!r}")
        out = []
        for k, g in enumerate(children(top, "Grid")):
            # One uniform grid a time step, named as the series: ParaView then gives the same
            # dataset at every step (a collection inside would be merged or renamed).
            if g.get("GridType", "Uniform") != "Uniform":
                self.problem(where, f"time step {k}: Grid GridType {g.get('GridType')!r}, not Uniform")
            if g.get("Name") != self.kind:
                self.problem(where, f"time step {k}: Grid named {g.get('Name')!r}, not {self.kind!r}")
            times = [t.get("Value") for t in children(g, "Time")]
            if len(times) != 1 or times[0] is None:
                self.problem(where, f"time step {k}: not one Time with a Value")
            out.append((times[0] if times else None, g))
        return out

    def data_item(self, item, where, step_files):
        """Checks one DataItem, adding the file it names to step_files. Returns (h5 file path,
        dataset path, shape) for an HDF item that names an existing dataset, else None."""
        if item.get("Reference") is not None:
            return None
        fmt = item.get("Format", "XML")
        if fmt != "HDF":
            return None
        self.items += 1
        text = (item.text or "").strip()
        file_part, sep, ds_path = text.partition(":")
        if not sep or not file_part or not ds_path.startswith("/"):
            self.problem(where, f"DataItem text {text!r} is not FILE.h5:/PATH")
            return None
        try:
            dims = tuple(int(x) for x in item.get("Dimensions", "").split())
        except ValueError:
            dims = ()
        if not dims:
            self.problem(where, f"DataItem {text}: Dimensions {item.get('Dimensions')!r} is not a list of integers")
        ntype = (item.get("NumberType") or item.get("DataType") or "Float").lower()
        try:
            prec = int(item.get("Precision", "4"))
        except ValueError:
            prec = None
        path = os.path.normpath(os.path.join(self.base, file_part))
        step_files.add(path)
        if not os.path.isfile(path):
            if path not in self.reported:
                self.problem(where, f"DataItem {text}: file {path} missing")
                self.reported.add(path)
            return None
        f = self.h5(path)
        if f is None:
            if path not in self.reported:
                self.problem(where, f"DataItem {text}: {path} is not a readable HDF5 file")
                self.reported.add(path)
            return None
        if ds_path not in f or not isinstance(f[ds_path], h5py.Dataset):
            self.problem(where, f"DataItem {text}: no dataset {ds_path} in {path}")
            return None
        ds = f[ds_path]
        if dims and tuple(ds.shape) != dims:
            self.problem(where, f"DataItem {text}: Dimensions \"{' '.join(map(str, dims))}\" but the dataset has "
                                f"shape {' x '.join(map(str, ds.shape)) or 'scalar'}")
        allowed = XDMF_TYPES.get((ntype, prec))
        if allowed is None:
            self.problem(where, f"DataItem {text}: unknown NumberType/Precision {ntype}/{prec}")
        elif (ds.dtype.kind, ds.dtype.itemsize) not in allowed:
            declared = item.get("NumberType") or item.get("DataType") or "Float"
            self.problem(where, f"DataItem {text}: NumberType {declared} "
                                f"Precision {prec} but the dataset is {ds.dtype}")
        return path, ds_path, tuple(ds.shape)

    def grid(self, g, where, step_files):
        """Checks the DataItems of one uniform grid. Returns dict dataset path -> shape."""
        found = {}
        for item in g.iter():
            if local(item.tag) != "DataItem":
                continue
            r = self.data_item(item, where, step_files)
            if r is not None:
                found[r[1]] = r[2]
        return found

    def structure(self, g, where, found):
        """Topology (with its connectivity), geometry and attributes of one grid."""
        kind = self.kind
        want, nodes, conn, geometry = TOPOLOGY[kind]
        topo = children(g, "Topology")
        geo = children(g, "Geometry")
        ttype = topo[0].get("TopologyType", topo[0].get("Type", "")) if topo else ""
        if not topo or ttype.lower() != want.lower():
            self.problem(where, f"grid {kind}: Topology is {ttype or 'missing'}, not {want}")
        if not geo:
            self.problem(where, f"grid {kind}: no Geometry")
        elif geo[0].get("GeometryType", geo[0].get("Type", "")).upper() != "XY":
            self.problem(where, f"grid {kind}: Geometry is not GeometryType XY")
        elif not any(local(d.tag) == "DataItem" and (d.text or "").strip().endswith(":" + geometry)
                     for d in geo[0].iter()):
            self.problem(where, f"grid {kind}: Geometry is not {geometry}")
        rows = found.get(conn, (None,))[0]
        if topo:
            t = topo[0]
            ne = t.get("NumberOfElements", t.get("Dimensions"))
            if ne is not None and rows is not None and (not re.fullmatch(r"\s*\d+\s*", ne) or int(ne) != rows):
                self.problem(where, f"grid {kind}: Topology NumberOfElements {ne!r} but {conn} has {rows} rows")
            if t.get("NodesPerElement") != str(nodes):
                self.problem(where, f"grid {kind}: NodesPerElement is {t.get('NodesPerElement')!r}, not {nodes}")
            # Without its connectivity ParaView gives a Polyvertex grid no cells.
            if not any(local(d.tag) == "DataItem" and (d.text or "").strip().endswith(":" + conn) for d in t.iter()):
                self.problem(where, f"grid {kind}: the {want} connectivity is not {conn}")
        attrs = {a.get("Name"): a for a in children(g, "Attribute")}
        center = "Node" if kind == "particles" else "Cell"
        for name in CELL_ATTRS.get(kind, ()):
            if name not in attrs:
                self.problem(where, f"grid {kind}: no cell attribute {name}")
        table = "/" + conn.split("/")[1] + "/"
        for name, a in attrs.items():
            if a.get("Center", "Node") != center:
                self.problem(where, f"grid {kind}: attribute {name} has Center {a.get('Center', 'Node')}, not {center}")
            paths = [(d.text or "").strip().partition(":")[2] for d in a.iter() if local(d.tag) == "DataItem"]
            for ds in paths:
                if not ds.startswith(table):
                    self.problem(where, f"grid {kind}: attribute {name} reads {ds}, not a {table} dataset")
                elif ds in found and rows is not None and found[ds][0] != rows:
                    self.problem(where, f"grid {kind}: attribute {name} has {found[ds][0]} rows, not {rows}")


def read_history(outdir, problem):
    """history.csv of OUTDIR as dict step -> row (dict column -> string), or {} without one."""
    path = os.path.join(outdir, "history.csv")
    rows = read_rows(path)
    if rows is None:
        return {}
    try:
        return {int(r["step"]): r for r in rows}
    except (KeyError, ValueError):
        problem(path, "no integer step column")
        return {}


def instant_stage_ends(outdir):
    """Steps at which a stage of no steps (a bonding stage) ended, from stages.csv's cumulative
    `steps` column: there the state changed after history.csv's row of the step was written."""
    rows = read_rows(os.path.join(outdir, "stages.csv"))
    if rows is None:
        return set()
    try:
        ends = [int(r["steps"]) for r in rows]
    except (KeyError, ValueError):
        return set()
    return {e for k, e in enumerate(ends) if e == (ends[k - 1] if k else 0)}


def check_outputs(outdir, checked, problem):
    """Each snapshot against history.csv's row of its step and summary.json's particle count.
    Returns the number of snapshots compared with a history.csv row."""
    history = read_history(outdir, problem)
    instant = instant_stage_ends(outdir)
    total = None
    summary = os.path.join(outdir, "summary.json")
    if os.path.isfile(summary):
        try:
            with open(summary) as f:
                total = int(json.load(f)["particles"])
        except (OSError, ValueError, KeyError, TypeError):
            problem(summary, "no particles count")
    compared = 0
    for path, s in checked.items():
        if total is not None and s.n is not None and s.n != total:
            problem(path, f"{s.n} particles, but summary.json says the run has {total}")
        row = history.get(s.step)
        if row is None:
            continue
        compared += 1
        where = f"{path} against history.csv (step {s.step})"
        for name, mine in (("contacts", s.forced), ("bonds_intact", s.bonded)):
            if name == "bonds_intact" and s.step in instant:
                continue  # bonds formed at this step after its history.csv row
            if mine is not None and name in row and int(row[name]) != mine:
                what = "contacts carrying a force" if name == "contacts" else "bonded contacts"
                problem(where, f"{mine} {what}, but history.csv's {name} is {row[name]}")
        for name in ("time", "eps_a", "eps_v", "e", "p", "q"):
            mine = s.attrs.get(name)
            if name == "time":
                mine = s.time
            if mine is None or row.get(name) in (None, ""):
                continue
            if not math.isclose(float(row[name]), mine, rel_tol=1e-12, abs_tol=1e-300):
                problem(where, f"attribute {name} = {mine!r}, but history.csv has {row[name]}")
    return compared


def main(argv):
    if len(argv) != 2 or argv[1].startswith("-"):
        print("usage: check_snapshots.py OUTDIR", file=sys.stderr)
        return 2
    outdir = argv[1]
    if not os.path.isdir(outdir):
        print(f"check_snapshots.py: {outdir}: not a folder", file=sys.stderr)
        return 2
    problem = Problems()
    sdir = os.path.join(outdir, "snapshots")
    open_files = {}
    listings = {}  # grid -> [(time, h5 path)] in XDMF order
    items = 0
    try:
        for kind in GRIDS:
            xdmf = os.path.join(sdir, kind + ".xdmf")
            listings[kind] = []
            if not os.path.isfile(xdmf):
                problem(xdmf, "missing")
                continue
            xc = XdmfCheck(xdmf, kind, problem, open_files)
            for k, (t, g) in enumerate(xc.steps() or []):
                where = f"{xdmf}: time step {k} (Time {t})"
                files = set()
                xc.structure(g, where, xc.grid(g, where, files))
                if len(files) != 1:
                    problem(where, f"data items name {len(files)} HDF5 files, not one")
                try:
                    tv = float(t) if t is not None else None
                except ValueError:
                    problem(where, f"Time Value {t!r} is not a number")
                    tv = None
                for path in sorted(files):
                    listings[kind].append((tv, path))
            items += xc.items
    finally:
        for f in open_files.values():
            if f is not None:
                f.close()

    # Times strictly increasing; each file named once; the three indexes alike.
    listed = listings["particles"]
    for kind in GRIDS:
        xdmf = os.path.join(sdir, kind + ".xdmf")
        times = [t for t, _ in listings[kind]]
        for k in range(1, len(times)):
            if times[k] is not None and times[k - 1] is not None and not times[k] > times[k - 1]:
                problem(xdmf, f"Time values not increasing: {times[k]!r} after {times[k - 1]!r}")
        paths = [p for _, p in listings[kind]]
        for p in sorted(set(paths)):
            if paths.count(p) > 1:
                problem(xdmf, f"{p} is named by {paths.count(p)} time steps")
        if kind != "particles" and os.path.isfile(xdmf) and listings[kind] != listed:
            mine = ", ".join(os.path.basename(p) for _, p in listings[kind])
            theirs = ", ".join(os.path.basename(p) for _, p in listed)
            problem(xdmf, f"names {len(listings[kind])} time steps ({mine}) unlike particles.xdmf's {len(listed)} "
                          f"({theirs}), or at other times")
    paths = [p for _, p in listed]

    # Every snapshot file against the specification.
    on_disk = sorted(os.path.normpath(os.path.abspath(p)) for p in glob.glob(os.path.join(sdir, "*.h5")))
    for p in on_disk:
        if p not in paths:
            problem(p, "not named in particles.xdmf")
    datasets = 0
    checked = {}
    for p in list(dict.fromkeys(paths + on_disk)):
        if os.path.isfile(p):
            checked[p] = check_file(p, problem)
            datasets += checked[p].datasets
    for t, p in listed:
        s = checked.get(p)
        if s is not None and s.time is not None and t is not None and not math.isclose(t, s.time, rel_tol=1e-6,
                                                                                          abs_tol=1e-300):
            problem(os.path.join(sdir, "particles.xdmf"), f"Time {t!r} of {p} differs from its time attribute {s.time!r}")
    steps_in_order = [checked[p].step for _, p in listed if p in checked and checked[p].step is not None]
    for k in range(1, len(steps_in_order)):
        if not steps_in_order[k] > steps_in_order[k - 1]:
            problem(sdir, f"snapshot steps not increasing: {steps_in_order[k]} after {steps_in_order[k - 1]}")
    compared = check_outputs(outdir, checked, problem)

    if not listed and os.path.isfile(os.path.join(sdir, "particles.xdmf")):
        problem(os.path.join(sdir, "particles.xdmf"), "names no snapshot")
    if problem.count:
        print(f"check_snapshots.py: {problem.count} problem{'s' if problem.count > 1 else ''} in {outdir}")
        return 1
    span = ""
    if steps_in_order:
        span = f" (steps {steps_in_order[0]}..{steps_in_order[-1]})"
    print(f"{len(listed)} snapshots{span}, {len(checked)} files, {items} XDMF data items and {datasets} datasets "
          f"checked, {compared} against history.csv: no problems")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
