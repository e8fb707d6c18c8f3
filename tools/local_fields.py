#!/usr/bin/python3
"""Local fields of a bdem run between two snapshots, and the shear band they show.

    /usr/bin/python3 tools/local_fields.py RUN_DIR --from A --to B [--cell 4] [--png P] [--json J]

A and B name snapshots of RUN_DIR/snapshots (docs/snapshots.md): a step (an integer, `12400`),
an axial strain (a number with a point, `0.02`: the snapshot nearest to it in eps_a, among those
of biaxial stages if there are any) or a file. The fields are measured on a regular grid of
cells over the second snapshot's box of walls (root attribute `box`; without one, the extent of
its disks): the box is cut into round(width / (cell d_mean)) by round(height / (cell d_mean))
equal cells, d_mean the mean diameter of the first snapshot's disks. A disk belongs to the cell
holding its centre in the second snapshot, so the fields are drawn where the material is at B.

Fields (each an array ny x nx, row k the k-th row of cells from the bottom, NaN where undefined):

- Deformation. The disks present in both snapshots are matched by id, X their centres at A, x at
  B, u = x - X. In each cell holding at least `min_disks` (6) disks not on one line, the affine
  map x = c + F X is fitted by least squares over the cell's disks; H = F - I (H[i, j] =
  du_i/dX_j) is the displacement gradient. From F, exactly for any size of strain:
  `eps_v = 1 - det F` (area strain, positive in contraction, as bdem's eps_v = (A0 - A)/A0 in
  history.csv), `gamma_max = sqrt((Exx - Eyy)^2 + (2 Exy)^2)` of the Green-Lagrange strain
  E = (F^T F - I)/2 (the engineering maximum shear strain: to first order in H it is the small
  strain sqrt((Hxx - Hyy)^2 + (Hxy + Hyx)^2), and it is zero under any rigid rotation), and
  `rotation = atan2(F21 - F12, F11 + F22)`, the rotation of F's polar decomposition (rad,
  counter-clockwise positive). Strains are dimensionless (drawn in %).
- `disk_rotation`: the mean change of the disks' accumulated rotation `/particles/theta` from A
  to B over the cell's matched disks (rad, counter-clockwise positive); NaN without theta.
- `void_ratio`: planar e = (A_cell - A_s)/A_s at B, A_s the disks' area inside the cell (the
  disks cut by the cell's sides by tools/bands.py's disk_in_box: exact circle segments in y,
  64 exact chords in x; better than 1e-3 of a disk's area). NaN for an empty cell.
- `breakage`: the bonds intact at A (`/bonds/state` 0) that are broken at B, over the bonds
  intact at A, each bond placed at the midpoint of its two disks' centres at B; NaN in a cell
  without such bonds or in a run without bonds.

Shear band (detect_band): for each angle theta from 0 to 180 degrees in steps of 0.5, the cell
centres are projected onto the band's normal n = (-sin theta, cos theta), and the profile of
gamma_max across the band is the running mean of the cells' gamma_max over a window one cell
wide, at offsets an eighth of a cell apart (leaving out the windows that hold fewer than half the
most cells a window holds at that angle: short chords across the specimen's corners). The score
of an angle is the profile's peak less its median (the background); the band's angle is the
middle of the run of angles scoring within 1 % of the best (a band along the grid's rows scores
the same over a few degrees), its offset that of the peak. For the scan gamma_max is capped at its
90th percentile, so that a few extreme cells in a line make no band. The band is reported
(`found`) when the peak is at least `min_contrast` (2) times the background (`contrast`, of the
capped values; backgrounds below 1e-6 count as 1e-6) and exceeds it by more than 1e-6. At that
angle a finer profile of gamma_max as it is (window half a cell, offsets a sixteenth apart)
gives the thickness: the width of the zone around the peak where the profile exceeds the
background by more than half the peak's height above it (the crossings interpolated linearly),
in d_mean and in m; the band's centre line is the line at the middle of that zone (`point`: the
point of it nearest to the centroid of the cells). `angle` is theta, the band's direction from
the horizontal (+x), counter-clockwise, in [0, 180); `inclination` = min(theta, 180 - theta) is
its angle to the horizontal, which in a biaxial test (sigma_1 vertical, platens top and bottom)
is the angle to the minor principal stress direction, to compare with 45 + phi/2 (Coulomb) or
45 + psi/2 (Roscoe). One band is reported, the strongest (of two conjugate bands, one).

The functions are pure (numpy arrays in, arrays out; tests/test_local_fields.py checks them on
synthetic fields with known answers); read_snapshot, draw_maps and main read and write files.
"""
import argparse
import glob
import json
import math
import os
import sys
from dataclasses import asdict, dataclass

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import analysis  # noqa: E402
import bands  # noqa: E402
import bdem_data  # noqa: E402

# ----------------------------------------------------------------------------------------------
# The grid.


@dataclass
class Grid:
    """nx x ny equal cells of size dx x dy (m) from the corner (x0, y0)."""

    x0: float
    y0: float
    dx: float
    dy: float
    nx: int
    ny: int

    def cell(self, x):
        """Flat cell index (row * nx + column) of each point of x (n x 2), -1 outside the grid."""
        i = np.floor((x[:, 0] - self.x0) / self.dx).astype(int)
        j = np.floor((x[:, 1] - self.y0) / self.dy).astype(int)
        # A point on the far sides belongs to the last cell.
        i[np.isclose(x[:, 0], self.x0 + self.nx * self.dx, rtol=0, atol=1e-12 * self.dx)] = self.nx - 1
        j[np.isclose(x[:, 1], self.y0 + self.ny * self.dy, rtol=0, atol=1e-12 * self.dy)] = self.ny - 1
        inside = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
        return np.where(inside, j * self.nx + i, -1)

    def centres(self):
        """Cell centres, ny x nx x 2."""
        xs = self.x0 + (np.arange(self.nx) + 0.5) * self.dx
        ys = self.y0 + (np.arange(self.ny) + 0.5) * self.dy
        return np.stack(np.meshgrid(xs, ys), axis=-1)

    def edges(self):
        """Cell edges in x (nx + 1) and y (ny + 1)."""
        return self.x0 + self.dx * np.arange(self.nx + 1), self.y0 + self.dy * np.arange(self.ny + 1)


def make_grid(box, cell):
    """The grid of nearly square cells of about `cell` metres tiling box (xmin, ymin, xmax, ymax)."""
    w, h = box[2] - box[0], box[3] - box[1]
    nx, ny = max(1, int(round(w / cell))), max(1, int(round(h / cell)))
    return Grid(float(box[0]), float(box[1]), w / nx, h / ny, nx, ny)


def mean_per_cell(grid, x, values):
    """Mean of values (n) over the points x (n x 2) in each cell, NaN in an empty cell."""
    c = grid.cell(x)
    m = c >= 0
    n = grid.nx * grid.ny
    sums = np.bincount(c[m], weights=np.asarray(values, dtype=float)[m], minlength=n)
    counts = np.bincount(c[m], minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan).reshape(grid.ny, grid.nx)


# ----------------------------------------------------------------------------------------------
# Deformation.


def match_ids(id0, id1):
    """Rows (r0, r1) of the ids present in both id arrays, id0[r0] == id1[r1], in increasing id."""
    _, r0, r1 = np.intersect1d(id0, id1, assume_unique=True, return_indices=True)
    return r0, r1


def affine_per_cell(grid, X, x, min_disks=6):
    """The least-squares affine map x = c + F X over the points of each cell (binned by x, the
    positions at the second state; X those at the first), about the cell's mean. Returns (H =
    F - I, ny x nx x 2 x 2 with H[..., i, j] = du_i/dX_j, NaN in cells with fewer than min_disks
    points or points about on a line; the points of each cell, ny x nx)."""
    cells = grid.cell(x)
    n = grid.nx * grid.ny
    counts = np.bincount(cells[cells >= 0], minlength=n)
    order = np.argsort(cells, kind="stable")
    start = np.searchsorted(cells[order], np.arange(n + 1))
    H = np.full((n, 2, 2), np.nan)
    for k in np.nonzero(counts >= min_disks)[0]:
        rows = order[start[k]:start[k + 1]]
        dX = X[rows] - X[rows].mean(axis=0)
        du = (x[rows] - X[rows]) - (x[rows] - X[rows]).mean(axis=0)
        if np.linalg.svd(dX, compute_uv=False)[1] < 1e-2 * min(grid.dx, grid.dy) * math.sqrt(len(rows)):
            continue  # the points lie about on a line
        H[k] = np.linalg.lstsq(dX, du, rcond=None)[0].T  # dX H^T = du
    return H.reshape(grid.ny, grid.nx, 2, 2), counts.reshape(grid.ny, grid.nx)


def strain_measures(H):
    """eps_v, gamma_max and rotation (rad) of displacement gradients H (... x 2 x 2; module
    docstring): exact functions of F = I + H, zero strain under a rigid rotation."""
    F = H + np.eye(2)
    det = F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]
    E = 0.5 * (np.swapaxes(F, -1, -2) @ F - np.eye(2))
    gamma = np.hypot(E[..., 0, 0] - E[..., 1, 1], 2.0 * E[..., 0, 1])
    rot = np.arctan2(F[..., 1, 0] - F[..., 0, 1], F[..., 0, 0] + F[..., 1, 1])
    return {"eps_v": 1.0 - det, "gamma_max": gamma, "rotation": rot}


# ----------------------------------------------------------------------------------------------
# Void ratio and breakage.


def void_ratio_per_cell(grid, x, r):
    """Planar void ratio (A_cell - A_s)/A_s of each cell, A_s the area of the disks (x, r) inside
    it (a disk inside one cell whole, else bands.disk_in_box for each cell it meets)."""
    solid = np.zeros(grid.ny * grid.nx)
    lo = grid.cell(np.column_stack([x[:, 0] - r, x[:, 1] - r]))
    hi = grid.cell(np.column_stack([x[:, 0] + r, x[:, 1] + r]))
    whole = (lo == hi) & (lo >= 0)
    np.add.at(solid, lo[whole], np.pi * r[whole] ** 2)
    xe, ye = grid.edges()
    for k in np.nonzero(~whole)[0]:
        (px, py), pr = x[k], r[k]
        i0, i1 = np.clip(np.floor((np.array([px - pr, px + pr]) - grid.x0) / grid.dx).astype(int), 0, grid.nx - 1)
        j0, j1 = np.clip(np.floor((np.array([py - pr, py + pr]) - grid.y0) / grid.dy).astype(int), 0, grid.ny - 1)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                solid[j * grid.nx + i] += bands.disk_in_box(px, py, pr, xe[i], xe[i + 1], ye[j], ye[j + 1])
    solid = solid.reshape(grid.ny, grid.nx)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(solid > 0, grid.dx * grid.dy / solid - 1.0, np.nan)


def bonds_broken_between(pairs0, state0, pairs1, state1):
    """The bonds intact at the first state (pairs of ids id1 < id2, state 0) that the second also
    lists: (their pairs, whether each is broken at the second)."""
    intact = pairs0[np.asarray(state0) == 0]
    if len(intact) == 0 or len(pairs1) == 0:
        return intact[:0], np.zeros(0, dtype=bool)
    base = int(max(intact.max(), pairs1.max())) + 1
    _, a, b = np.intersect1d(intact[:, 0] * base + intact[:, 1], pairs1[:, 0] * base + pairs1[:, 1],
                             assume_unique=True, return_indices=True)
    return intact[a], np.asarray(state1)[b] != 0


# ----------------------------------------------------------------------------------------------
# The shear band.


@dataclass
class Band:
    """What detect_band finds (module docstring); the numbers are those of the best candidate also
    when `found` is False. angle and inclination in degrees, thickness in d_mean (thickness_m in
    m), point (m) on the centre line, peak and background of the gamma_max profile."""

    found: bool
    angle: float
    inclination: float
    thickness: float
    thickness_m: float
    point: tuple
    contrast: float
    peak: float
    background: float


def band_profile(c, g, angle, width, step):
    """Profile of the values g at points c (n x 2) across a band of direction `angle` (degrees from
    +x): offsets s along the normal (-sin, cos) every `step`, the mean of g over the points with
    |c.n - s| <= width/2 (NaN where a window holds fewer than half the most any holds: a band
    crosses at least half the specimen's longest chord at that angle), and the normal."""
    t = math.radians(angle)
    nrm = np.array([-math.sin(t), math.cos(t)])
    s = c @ nrm
    o = np.argsort(s)
    s, gs = s[o], g[o]
    cum = np.concatenate(([0.0], np.cumsum(gs)))
    off = np.arange(s[0], s[-1] + 0.5 * step, step)
    lo = np.searchsorted(s, off - 0.5 * width, side="left")
    hi = np.searchsorted(s, off + 0.5 * width, side="right")
    cnt = hi - lo
    with np.errstate(invalid="ignore", divide="ignore"):
        prof = np.where(cnt >= max(1, cnt.max() / 2.0), (cum[hi] - cum[lo]) / np.maximum(cnt, 1), np.nan)
    return off, prof, nrm


def _half_width(off, prof, peak_at, level):
    """Offsets where the profile falls below level on either side of index peak_at (linear)."""
    ends = []
    for d in (-1, 1):
        k, last = peak_at, peak_at
        while 0 <= k + d < len(prof):
            k += d
            if np.isnan(prof[k]):
                continue
            if prof[k] < level:
                f = (prof[last] - level) / (prof[last] - prof[k])
                ends.append(off[last] + f * (off[k] - off[last]))
                break
            last = k
        else:
            ends.append(off[last])
    return ends


def detect_band(centres, gamma, cell, d_mean, step_deg=0.5, min_contrast=2.0, clip=90.0):
    """The strongest shear band of a gamma_max field (module docstring): centres (n x 2) and gamma
    (n) of the cells, cell the cells' size (m), d_mean (m). The angle scan and the contrast take
    gamma capped at its `clip` percentile, so that a few extreme cells in a line make no band;
    the thickness and the peak and background reported take it as it is. Returns a Band."""
    keep = np.isfinite(gamma)
    c, g = centres[keep], gamma[keep]
    nan = float("nan")
    if len(g) < 3:
        return Band(False, nan, nan, nan, nan, (nan, nan), nan, nan, nan)
    gc = np.minimum(g, np.percentile(g, clip))
    angles = np.arange(0.0, 180.0, step_deg)
    score = np.full(len(angles), -np.inf)
    for k, a in enumerate(angles):
        prof = band_profile(c, gc, a, cell, cell / 8)[1]
        if np.isfinite(prof).any():
            score[k] = np.nanmax(prof) - np.nanmedian(prof)
    # The middle of the run of angles (on the circle) whose score is within 1 % of the best.
    k = int(np.argmax(score))
    near = score >= score[k] - 0.01 * abs(score[k])
    lo = hi = k
    while near[(lo - 1) % len(angles)] and hi - lo < len(angles) - 1:
        lo -= 1
    while near[(hi + 1) % len(angles)] and hi - lo < len(angles) - 1:
        hi += 1
    a = (0.5 * (lo + hi) * step_deg) % 180.0
    off, prof, nrm = band_profile(c, gc, a, cell, cell / 8)
    at = int(np.nanargmax(prof))
    contrast = prof[at] / max(float(np.nanmedian(prof)), 1e-6)  # strains below 1e-6 are round-off
    found = prof[at] - np.nanmedian(prof) > 1e-6 and contrast >= min_contrast
    # The thickness: the raw profile, finer, about the peak found (within a cell of it).
    s_peak = off[at]
    off, prof, nrm = band_profile(c, g, a, cell / 2, cell / 16)
    bg = float(np.nanmedian(prof))
    at = int(np.nanargmax(np.where(np.abs(off - s_peak) <= cell, prof, np.nan)))
    peak = float(prof[at])
    lo, hi = _half_width(off, prof, at, bg + 0.5 * (peak - bg))
    mid = 0.5 * (lo + hi)
    centre = c.mean(axis=0)
    point = centre + (mid - centre @ nrm) * nrm
    return Band(bool(found), float(a), float(min(a, 180.0 - a)), float((hi - lo) / d_mean), float(hi - lo),
                (float(point[0]), float(point[1])), float(contrast), peak, bg)


# ----------------------------------------------------------------------------------------------
# All fields of two snapshots.


def local_fields(s0, s1, cell=4.0, box=None, min_disks=6):
    """The fields of the module docstring between two snapshots s0, s1 (dicts as read_snapshot
    gives them: id, x, r, and optionally theta, bond_pairs, bond_state, box). cell: the cells'
    size in d_mean of s0's disks; box: the grid's box (default s1's box attribute, else its disks'
    extent). Returns a dict of the grid, d_mean, the matched disks, the fields (ny x nx), H, the
    disks of each cell, the fit over all disks (H_all and its measures) and the band."""
    r0, r1 = match_ids(s0["id"], s1["id"])
    X, x, r = s0["x"][r0], s1["x"][r1], s1["r"][r1]
    d_mean = 2.0 * float(np.mean(s0["r"]))
    if box is None:
        box = s1.get("box")
    if box is None:
        box = (np.min(x[:, 0] - r), np.min(x[:, 1] - r), np.max(x[:, 0] + r), np.max(x[:, 1] + r))
    grid = make_grid(box, cell * d_mean)
    H, counts = affine_per_cell(grid, X, x, min_disks)
    out = {"grid": grid, "d_mean": d_mean, "matched": len(r0), "H": H, "disks": counts}
    out.update(strain_measures(H))
    A = np.column_stack([np.ones(len(X)), X - X.mean(axis=0)])
    out["H_all"] = np.linalg.lstsq(A, x - X, rcond=None)[0][1:].T
    out["all"] = {k: float(v) for k, v in strain_measures(out["H_all"]).items()}
    b0, b1 = s0.get("box"), s1.get("box")
    if b0 is not None and b1 is not None:  # the walls' strains, as bdem's eps_a and eps_v
        out["box_strain"] = {"eps_a": 1.0 - (b1[3] - b1[1]) / (b0[3] - b0[1]),
                             "eps_v": 1.0 - (b1[2] - b1[0]) * (b1[3] - b1[1]) / ((b0[2] - b0[0]) * (b0[3] - b0[1]))}
    out["void_ratio"] = void_ratio_per_cell(grid, s1["x"], s1["r"])
    out["disk_rotation"] = np.full((grid.ny, grid.nx), np.nan)
    if s0.get("theta") is not None and s1.get("theta") is not None:
        out["disk_rotation"] = mean_per_cell(grid, x, s1["theta"][r1] - s0["theta"][r0])
    out["breakage"] = np.full((grid.ny, grid.nx), np.nan)
    out["bonds"] = (0, 0)
    if s0.get("bond_pairs") is not None and s1.get("bond_pairs") is not None:
        pairs, broken = bonds_broken_between(s0["bond_pairs"], s0["bond_state"], s1["bond_pairs"], s1["bond_state"])
        order = np.argsort(s1["id"])
        rows = order[np.searchsorted(s1["id"], pairs, sorter=order)]
        mid = 0.5 * (s1["x"][rows[:, 0]] + s1["x"][rows[:, 1]])
        out["breakage"] = mean_per_cell(grid, mid, broken.astype(float))
        out["bonds"] = (len(pairs), int(broken.sum()))
    ok = np.isfinite(out["gamma_max"])
    out["band"] = detect_band(grid.centres()[ok], out["gamma_max"][ok], min(grid.dx, grid.dy), d_mean)
    return out


# ----------------------------------------------------------------------------------------------
# Files: snapshots in, maps and JSON out.


def read_snapshot(path):
    """One snapshot as local_fields takes it (bdem_data.read_snapshot, with /particles/theta and
    the bonds as id pairs), or a string saying why it could not be read."""
    s = bdem_data.read_snapshot(path)
    if isinstance(s, str):
        return s
    with bdem_data.h5py.File(path, "r") as f:
        s["theta"] = f["particles/theta"][()] if "particles/theta" in f else None
    if "bond_rows" in s:
        s["bond_pairs"] = s["id"][s["bond_rows"]].reshape(-1, 2)
    return s


def draw_maps(fields, path, title="", dpi=150):
    """The six fields as maps (2 x 3, axes in mm, equal aspect, NaN cells gray), the band's centre
    line and half-height edges over gamma_max when one was found; a PNG at path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = fields["grid"]
    xe, ye = (e * 1e3 for e in g.edges())
    deg = 180.0 / math.pi
    panels = [("gamma_max", 100.0, "γ_max, maximum shear strain (%)", "magma", None),
              ("eps_v", 100.0, "ε_v, area strain (%, + contraction)", "RdBu_r", 0),
              ("void_ratio", 1.0, "e, void ratio at B", "cividis", None),
              ("rotation", deg, "ω, rotation of the affine fit (°, + ccw)", "PuOr_r", 0),
              ("disk_rotation", deg, "Δθ, mean disk rotation (°, + ccw)", "PuOr_r", 0),
              ("breakage", 1.0, "bonds intact at A broken at B (fraction)", "Reds", None)]
    fig, axes = plt.subplots(2, 3, figsize=(15, 9.5), constrained_layout=True)
    for ax, (key, scale, label, cmap, centre) in zip(axes.ravel(), panels):
        v = fields[key] * scale
        cm = plt.get_cmap(cmap).copy()
        cm.set_bad("0.85")
        lim = {}
        if centre is not None and np.isfinite(v).any():
            m = max(float(np.nanmax(np.abs(v))), 1e-6 * scale)  # round-off is white
            lim = {"vmin": -m, "vmax": m}
        if key == "breakage":
            lim = {"vmin": 0.0, "vmax": 1.0}
        im = ax.pcolormesh(xe, ye, np.ma.masked_invalid(v), cmap=cm, **lim)
        if np.isfinite(v).any():
            fig.colorbar(im, ax=ax, shrink=0.85)
        ax.set_title(label, fontsize=10)
        ax.set_aspect("equal")
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        if not np.isfinite(v).any():
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center")
    b = fields["band"]
    if b.found:
        t = math.radians(b.angle)
        tv, nv = np.array([math.cos(t), math.sin(t)]), np.array([-math.sin(t), math.cos(t)])
        span = 2.0 * math.hypot(xe[-1] - xe[0], ye[-1] - ye[0])
        for off, style in ((0.0, "-"), (-0.5, "--"), (0.5, "--")):
            p = np.array(b.point) * 1e3 + off * b.thickness_m * 1e3 * nv
            ends = np.array([p - span * tv, p + span * tv])
            axes[0, 0].plot(ends[:, 0], ends[:, 1], style, color="c", lw=1.2)
        axes[0, 0].set_title(f"γ_max, maximum shear strain (%)\nband: {b.inclination:.1f}° to the horizontal, "
                             f"{b.thickness:.1f} d_mean thick", fontsize=10)
    fig.suptitle(title)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def _plain(v):
    """v with numpy arrays as lists and non-finite numbers as None (JSON has no NaN)."""
    if isinstance(v, dict):
        return {k: _plain(w) for k, w in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_plain(w) for w in v]
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v.item() if isinstance(v, np.generic) else v


def to_json(fields, meta):
    """The fields as a JSON-ready dict: the snapshots (meta: two dicts), the grid, the fields
    (rows of cells from the bottom), H of each cell (null where not fitted), the band."""
    keys = ("d_mean", "matched", "all", "H_all", "box_strain", "disks", "gamma_max", "eps_v", "rotation",
            "disk_rotation", "void_ratio", "breakage")
    out = {"from": meta[0], "to": meta[1], "grid": asdict(fields["grid"]), "band": asdict(fields["band"]),
           "bonds_intact_at_from": fields["bonds"][0], "bonds_broken_since": fields["bonds"][1]}
    out.update({k: fields.get(k) for k in keys})
    out["H"] = [[h if np.isfinite(h).all() else None for h in row] for row in fields["H"]]
    return _plain(out)


def find_snapshot(run_dir, spec, metas):
    """The snapshot meta (bdem_data.snapshot_meta) that spec names: a file, a step, or a strain."""
    for p in (spec, os.path.join(run_dir, "snapshots", spec)):
        if os.path.isfile(p):
            return bdem_data.snapshot_meta(p)
    if spec.lstrip("-").isdigit():
        return next((m for m in metas if m["step"] == int(spec)), None)
    try:
        eps = float(spec)
    except ValueError:
        return None
    if not metas or any(m["eps_a"] is None for m in metas):
        return None
    return analysis.choose_snapshots(metas, [eps])[0][0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run_dir", metavar="RUN_DIR", help="bdem output folder with snapshots/")
    ap.add_argument("--from", dest="a", required=True, metavar="A", help="first snapshot: step, strain (0.02) or file")
    ap.add_argument("--to", dest="b", required=True, metavar="B", help="second snapshot: step, strain or file")
    ap.add_argument("--cell", type=float, default=4.0, help="cell size in mean diameters (default 4)")
    ap.add_argument("--png", help="maps of the fields")
    ap.add_argument("--json", help="the fields and the band as JSON")
    a = ap.parse_args(argv)
    if bdem_data.h5py is None:
        print("local_fields.py: h5py is not installed (Debian: apt-get install python3-h5py)", file=sys.stderr)
        return 2
    if not a.cell > 0:
        print("local_fields.py: --cell must be positive", file=sys.stderr)
        return 2
    if not os.path.isdir(a.run_dir):
        print(f"local_fields.py: {a.run_dir} is not a folder", file=sys.stderr)
        return 2
    paths = sorted(glob.glob(os.path.join(a.run_dir, "snapshots", "*.h5")))
    metas = [m for m in map(bdem_data.snapshot_meta, paths) if m is not None]
    chosen, snaps = [], []
    for spec in (a.a, a.b):
        m = find_snapshot(a.run_dir, spec, metas)
        s = read_snapshot(m["path"]) if m else (f"no snapshot {spec!r} in {a.run_dir}/snapshots (a step, an "
                                                 "axial strain of snapshots that have eps_a, or a file)")
        if isinstance(s, str):
            print(f"local_fields.py: {s}", file=sys.stderr)
            return 2
        chosen.append(m)
        snaps.append(s)
    f = local_fields(snaps[0], snaps[1], a.cell)
    g, b = f["grid"], f["band"]

    def state(m):
        return f"step {m['step']}" + (f" (eps_a = {100 * m['eps_a']:.4g} %)" if m["eps_a"] is not None else "")

    print(f"from {state(chosen[0])} to {state(chosen[1])}: {f['matched']} disks matched, d_mean = "
          f"{f['d_mean'] * 1e3:.4g} mm, {g.nx} x {g.ny} cells of {g.dx * 1e3:.4g} x {g.dy * 1e3:.4g} mm")
    w = f["all"]
    print(f"affine fit over all disks: eps_v = {100 * w['eps_v']:.4g} %, gamma_max = {100 * w['gamma_max']:.4g} %, "
          f"rotation = {math.degrees(w['rotation']):.4g} deg")
    if "box_strain" in f:
        print(f"the walls' box: eps_a = {100 * f['box_strain']['eps_a']:.4g} %, eps_v = "
              f"{100 * f['box_strain']['eps_v']:.4g} %")
    if f["bonds"][0]:
        print(f"bonds: {f['bonds'][0]} intact at A, {f['bonds'][1]} of them broken at B")
    if b.found:
        print(f"shear band: {b.angle:.1f} deg from +x ({b.inclination:.1f} deg to the horizontal), "
              f"{b.thickness:.3g} d_mean = {b.thickness_m * 1e3:.4g} mm thick, through ({b.point[0] * 1e3:.4g}, "
              f"{b.point[1] * 1e3:.4g}) mm, gamma_max {100 * b.peak:.4g} % over {100 * b.background:.4g} %")
    else:
        print(f"no shear band (peak over background {b.contrast:.3g})")
    if a.png:
        run = os.path.basename(os.path.normpath(a.run_dir))
        draw_maps(f, a.png, f"{run}: {state(chosen[0])} to {state(chosen[1])}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(to_json(f, [{k: m[k] for k in ("path", "step", "time", "eps_a", "stage")} for m in chosen]), fh,
                      indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
