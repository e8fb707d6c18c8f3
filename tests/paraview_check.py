"""Reads a bdem run's snapshots with ParaView's own XDMF readers and checks what ParaView sees
against the HDF5 files (h5py) and against the run's other outputs (history.csv, final.csv).

Usage: pvpython tests/paraview_check.py OUTDIR EVERY [PNG]

OUTDIR is the output of a fresh run with output.snapshot_every = EVERY (a multiple of
output.every, so that every snapshot step has a history.csv row) and output.final_state; PNG, if
given, is a picture of the last snapshot by tools/paraview_view.py to check as well. Prints one
line per problem and exits 1 if there is any; otherwise prints what was checked and exits 0.

Checked, for each of the three grids and each of two readers (the default for .xdmf, and the
XDMF 3 reader that keeps the collection's structure):
- the time steps: one per snapshot step the run passed (multiples of EVERY up to its last step),
  each at the time history.csv gives for that step, each snap_STEP.h5 named once;
- at every time step a single dataset (not blocks or pieces), of the same structure;
- particles: as many points and cells (one vertex each) as final.csv has disks, the ids of
  final.csv, the radii of final.csv, the positions of the HDF5 file, and the point arrays id,
  radius, velocity (3 components), omega, theta, force (3), torque, bonds;
- contacts: as many line cells as the HDF5 table has rows, each between the centres of its pair;
  the cells with a force as many as history.csv's contacts, the bonded ones as many as its
  bonds_intact; the cell arrays fn, fs, bonded, mode;
- walls: 4 line cells whose rectangle is the HDF5 box attribute and holds every disk's centre;
- the disks drawn as tools/paraview_view.py draws them (circle glyphs scaled by radius): their
  area, over the walls' rectangle, is the solid fraction 1 / (1 + e) of history.csv's void ratio;
- PNG: not blank, with the disks' colours inside the walls' frame covering about the solid fraction.
"""
import csv
import glob
import json
import math
import os
import re
import sys

import h5py
import numpy as np
from paraview import servermanager as sm
from paraview import simple
from vtkmodules.util.numpy_support import vtk_to_numpy

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
import paraview_view  # noqa: E402  (tools/paraview_view.py, the viewer under test)

PARTICLE_ARRAYS = {"id": 1, "radius": 1, "velocity": 3, "omega": 1, "theta": 1, "force": 3, "torque": 1, "bonds": 1}
CONTACT_ARRAYS = {"fn": 1, "fs": 1, "bonded": 1, "mode": 1}
WALL_ARRAYS = {"normal": 3, "velocity": 3, "force": 3, "contacts": 1}
VTK_VERTEX, VTK_POLY_VERTEX, VTK_LINE, VTK_POLY_LINE = 1, 2, 3, 4

problems = []


def problem(where, what):
    """Records a problem; prints the first 40 as they come."""
    problems.append(f"{where}: {what}")
    if len(problems) <= 40:
        print(problems[-1])


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def structure(d):
    """A composite dataset's tree as a string: class names and block names; a plain dataset's
    class name."""
    if d is None:
        return "None"
    if d.IsA("vtkMultiBlockDataSet"):
        names = []
        for i in range(d.GetNumberOfBlocks()):
            meta = d.GetMetaData(i) if d.HasMetaData(i) else None
            name = meta.Get(d.NAME()) if meta is not None and meta.Has(d.NAME()) else None
            names.append(f"{name}={structure(d.GetBlock(i))}")
        return f"{d.GetClassName()}[{', '.join(names)}]"
    if d.IsA("vtkMultiPieceDataSet"):
        return f"{d.GetClassName()}[{', '.join(structure(d.GetPiece(i)) for i in range(d.GetNumberOfPieces()))}]"
    return d.GetClassName()


def arrays(data, want, where, kind):
    """Checks the arrays of a vtkDataSetAttributes: every name of `want` present with its number
    of components. Returns dict name -> numpy array."""
    out = {}
    for name, comps in want.items():
        a = data.GetArray(name)
        if a is None:
            problem(where, f"no {kind} array {name!r} (has {[data.GetArrayName(k) for k in range(data.GetNumberOfArrays())]})")
            continue
        if a.GetNumberOfComponents() != comps:
            problem(where, f"{kind} array {name} has {a.GetNumberOfComponents()} components, not {comps}")
        out[name] = vtk_to_numpy(a)
    return out


def cells_of(d):
    """(cell types, point ids of each cell as a list of arrays) of an unstructured grid."""
    types = vtk_to_numpy(d.GetCellTypesArray()) if d.GetNumberOfCells() else np.zeros(0, dtype=int)
    conn = vtk_to_numpy(d.GetCells().GetConnectivityArray()) if d.GetNumberOfCells() else np.zeros(0, dtype=int)
    offs = vtk_to_numpy(d.GetCells().GetOffsetsArray()) if d.GetNumberOfCells() else np.zeros(1, dtype=int)
    return types, conn, offs


def main(argv):
    if len(argv) not in (3, 4):
        print("usage: pvpython tests/paraview_check.py OUTDIR EVERY [PNG]", file=sys.stderr)
        return 2
    out, every = argv[1], int(argv[2])
    png = argv[3] if len(argv) > 3 else None
    sdir = os.path.join(out, "snapshots")

    # What the run says, apart from the snapshots.
    history = {int(r["step"]): r for r in read_csv(os.path.join(out, "history.csv"))}
    final = read_csv(os.path.join(out, "final.csv"))
    final_ids = np.array(sorted(int(r["id"]) for r in final))
    final_r = {int(r["id"]): float(r["r"]) for r in final}
    with open(os.path.join(out, "summary.json")) as f:
        last_step = max(int(json.load(f)["steps"]), max(history))
    steps = list(range(0, last_step + 1, every))
    files = sorted(glob.glob(os.path.join(sdir, "snap_*.h5")))
    on_disk = [int(re.search(r"snap_(\d+)\.h5$", p).group(1)) for p in files]
    if on_disk != steps:
        problem(sdir, f"snapshot files of steps {on_disk}, not {steps}")
    for s in steps:
        if s not in history:
            problem(out, f"history.csv has no row of step {s} (EVERY must be a multiple of output.every)")
            return 1

    readers = {}
    for grid in paraview_view.GRIDS:
        path = os.path.join(sdir, grid + ".xdmf")
        default = simple.OpenDataFile(path)
        readers[grid] = [("default reader " + default.GetXMLName(), default),
                         ("Xdmf3ReaderT", simple.Xdmf3ReaderT(FileName=[path]))]
    counted = {"particles": 0, "contacts": 0, "walls": 0}
    for grid, pairs in readers.items():
        for rname, r in pairs:
            where = f"{grid}.xdmf ({rname})"
            times = list(r.TimestepValues) if isinstance(r.TimestepValues, (list, tuple)) or hasattr(
                r.TimestepValues, "__len__") else [r.TimestepValues]
            if len(times) != len(steps):
                problem(where, f"{len(times)} time steps, but the run wrote snapshots at the {len(steps)} steps {steps}")
            first = None
            for k, (step, t) in enumerate(zip(steps, times)):
                w = f"{where}, step {step}"
                t_hist = float(history[step]["time"])
                if not math.isclose(t, t_hist, rel_tol=1e-12, abs_tol=1e-300):
                    problem(w, f"time {t!r}, but history.csv has {t_hist!r} at step {step}")
                r.UpdatePipeline(t)
                d = sm.Fetch(r)
                shape = structure(d)
                first = shape if first is None else first
                if shape != first:
                    problem(w, f"structure {shape} differs from the first time step's {first}")
                if d is None or not d.IsA("vtkUnstructuredGrid"):
                    problem(w, f"not one unstructured grid but {shape}")
                    continue
                h5 = os.path.join(sdir, f"snap_{step:010d}.h5")
                with h5py.File(h5, "r") as f:
                    check_step(grid, d, f, history[step], final_ids, final_r, w)
                counted[grid] += 1
    if problems:
        return 1

    # The disks as the viewer draws them: their area against history.csv's void ratio.
    step = steps[-1]
    t = float(history[step]["time"])
    glyphs = paraview_view.disk_glyphs(readers["particles"][0][1])
    area = simple.IntegrateVariables(Input=glyphs)
    area.UpdatePipeline(t)
    a_disks = float(vtk_to_numpy(sm.Fetch(area).GetCellData().GetArray("Area"))[0])
    n_sides = paraview_view.CIRCLE_SIDES
    polygon = n_sides / (2 * math.pi) * math.sin(2 * math.pi / n_sides)  # polygon / circle area
    walls = readers["walls"][0][1]
    walls.UpdatePipeline(t)
    b = walls.GetDataInformation().GetBounds()
    a_box = (b[1] - b[0]) * (b[3] - b[2])
    e = float(history[step]["e"])
    solid = a_disks / polygon / a_box
    if not math.isclose(solid, 1 / (1 + e), rel_tol=1e-3):
        problem(f"glyphs, step {step}", f"the disks cover {solid:.5f} of the walls' rectangle, but history.csv's "
                                        f"void ratio e = {e:.5f} makes the solid fraction {1 / (1 + e):.5f}")
    if png:
        check_png(png, solid)
    if problems:
        return 1
    print(f"ParaView ({sm.vtkSMProxyManager.GetParaViewSourceVersion()}) read {len(steps)} time steps of "
          f"{', '.join(f'{g} ({n} grids)' for g, n in counted.items())} with two readers: as the HDF5 files, "
          f"history.csv and final.csv say; disk glyphs cover {solid:.4f} of the box, 1 / (1 + e) = {1 / (1 + e):.4f}")
    return 0


def check_step(grid, d, f, hist, final_ids, final_r, w):
    """One grid at one time step against its HDF5 file and the run's other outputs."""
    n_pts, n_cells = d.GetNumberOfPoints(), d.GetNumberOfCells()
    pts = vtk_to_numpy(d.GetPoints().GetData()) if n_pts else np.zeros((0, 3))
    types, conn, offs = cells_of(d)
    if grid == "particles":
        n = len(final_ids)
        if n_pts != n or n_cells != n:
            problem(w, f"{n_pts} points and {n_cells} cells, but final.csv has {n} disks")
        if n_cells and not (np.isin(types, (VTK_VERTEX, VTK_POLY_VERTEX)).all() and (np.diff(offs) == 1).all()):
            problem(w, "cells are not single vertices")
        if n_cells == n and n_cells and not np.array_equal(np.sort(conn), np.arange(n)):
            problem(w, "the vertex cells do not hold every point once")
        a = arrays(d.GetPointData(), PARTICLE_ARRAYS, w, "point")
        if "id" in a and len(a["id"]) == n and not np.array_equal(np.sort(a["id"]), final_ids):
            problem(w, "point array id does not hold final.csv's ids")
        elif "id" in a and "radius" in a and len(a["id"]) == n:
            r_final = np.array([final_r[int(i)] for i in a["id"]])
            if not np.array_equal(a["radius"], r_final):
                problem(w, f"radius differs from final.csv's r in {int(np.sum(a['radius'] != r_final))} disks")
        pos = f["particles/position"][()]
        if len(pos) == n_pts and not (np.array_equal(pts[:, :2], pos) and not pts[:, 2].any()):
            problem(w, "point coordinates differ from /particles/position")
    elif grid == "contacts":
        m = len(f["contacts/fn"])
        if n_cells != m:
            problem(w, f"{n_cells} cells, but /contacts has {m} rows")
        if n_cells and not (np.isin(types, (VTK_LINE, VTK_POLY_LINE)).all() and (np.diff(offs) == 2).all()):
            problem(w, "cells are not lines of two points")
        a = arrays(d.GetCellData(), CONTACT_ARRAYS, w, "cell")
        if m and set(a) == set(CONTACT_ARRAYS) and len(a["fn"]) == n_cells:
            forced = int(np.sum((a["fn"] != 0) | (a["fs"] != 0)))
            bonded = int(np.sum(a["bonded"] == 1))
            if forced != int(hist["contacts"]):
                problem(w, f"{forced} cells carry a force, but history.csv counts {hist['contacts']} contacts")
            if bonded != int(hist["bonds_intact"]):
                problem(w, f"{bonded} cells are bonded, but history.csv counts {hist['bonds_intact']} intact bonds")
        # Each line joins the centres of its pair (ids of /contacts/id at /particles/position).
        if n_cells == m and m and (np.diff(offs) == 2).all():
            ids, pos = f["particles/id"][()], f["particles/position"][()]
            rows = np.searchsorted(ids, f["contacts/id"][()])
            ends = pts[conn.reshape(-1, 2), :2]
            if not np.array_equal(ends, pos[rows]):
                problem(w, "the lines do not join the centres of the pairs of /contacts/id")
    else:
        if n_cells != 4 or n_pts != 8:
            problem(w, f"{n_cells} cells and {n_pts} points, not the 4 walls of the box (8 ends)")
        if n_cells and not (np.isin(types, (VTK_LINE, VTK_POLY_LINE)).all() and (np.diff(offs) == 2).all()):
            problem(w, "cells are not lines of two points")
        arrays(d.GetCellData(), WALL_ARRAYS, w, "cell")
        if n_pts:
            rect = [pts[:, 0].min(), pts[:, 1].min(), pts[:, 0].max(), pts[:, 1].max()]
            box = np.ravel(f.attrs["box"]).tolist()
            if rect != box:
                problem(w, f"the walls span {rect}, but the box attribute is {box}")
            x = f["particles/position"][()]
            inside = (x[:, 0] > rect[0]) & (x[:, 0] < rect[2]) & (x[:, 1] > rect[1]) & (x[:, 1] < rect[3])
            if not inside.all():
                problem(w, f"{int((~inside).sum())} disk centres outside the walls")


def check_png(png, solid):
    """The picture: white background, dark grey walls framing the disks, and inside the frame the
    disks' colours covering about the solid fraction (the black contact lines cover a little)."""
    from vtkmodules.vtkIOImage import vtkPNGReader

    rd = vtkPNGReader()
    rd.SetFileName(png)
    rd.Update()
    img = rd.GetOutput()
    nx, ny, _ = img.GetDimensions()
    px = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(ny, nx, -1)[:, :, :3].astype(int)
    colours = len(np.unique(px.reshape(-1, 3), axis=0))
    white = (px == 255).all(axis=2)
    if colours < 50 or white.mean() > 0.9 or white.mean() < 0.05:
        problem(png, f"{colours} colours, {white.mean():.2%} white: not a picture of disks")
        return
    # The walls: rows and columns mostly of their grey (0.2 of full scale).
    grey = (np.abs(px - 51) <= 12).all(axis=2)
    rows = np.nonzero(grey.mean(axis=1) > 0.4)[0]
    cols = np.nonzero(grey.mean(axis=0) > 0.4)[0]
    if len(rows) < 2 or len(cols) < 2:
        problem(png, "no frame of walls found")
        return
    inner = px[rows.min() + 6:rows.max() - 5, cols.min() + 6:cols.max() - 5]
    coloured = ~(inner == 255).all(axis=2) & ~(inner < 40).all(axis=2)
    if not abs(coloured.mean() - solid) < 0.06:
        problem(png, f"the disks' colours cover {coloured.mean():.3f} of the walls' frame, but the disks cover "
                     f"{solid:.3f} of the box")
    else:
        print(f"{png}: {colours} colours; inside the walls' frame, disk colours on {coloured.mean():.3f} "
              f"(solid fraction {solid:.3f})")


if __name__ == "__main__":
    # pvpython ends cleanly only when the script ends on its own (no sys.exit after rendering).
    rc = main(sys.argv)
    if problems:
        print(f"paraview_check.py: {len(problems)} problems")
    if rc:
        sys.exit(rc)
