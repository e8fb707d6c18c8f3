#!/usr/bin/python3
"""Writes a small bdem-like output folder with HDF5 snapshots laid out as docs/snapshots.md
specifies, for testing tools/check_snapshots.py and the snapshot figures of tools/figures.py
without running bdem.

Usage: /usr/bin/python3 tests/make_fake_snapshots.py OUTDIR [--seed S] [--no-box] [--no-bonds]
       [--history]

The specimen is a jittered triangular lattice of about 120 polydisperse disks (ids shuffled and
with gaps, so that table rows and ids differ), bonded at its neighbour pairs, deformed in two
steps of a biaxial compression (eps_a = 2 % and 5 %) between a box of four walls. Each snapshot
has its contacts (every overlapping pair and every intact bond, with linear-spring forces, so
bonds in tension have fn < 0), bonds broken in all three modes (more in the second), and a
velocity field that is an affine field plus a shear band along a diagonal plus noise.
OUTDIR/snapshots/particles.xdmf, contacts.xdmf and walls.xdmf index both.
--no-box leaves out the box attributes and the walls (a scene without walls); --no-bonds writes
no /bonds group and no bonded contacts (a scene without bonds); --history also writes a
history.csv with a row at each snapshot step (time, contacts carrying a force, intact bonds and,
with the box, eps_a, eps_v, e, p, q, as bdem would) and a summary.json with the disk count.
"""
import argparse
import math
import os

import numpy as np
import h5py

STEPS = (1000, 2000)
DT = 1e-6
EPS_A = (0.02, 0.05)  # axial (vertical) strain, compression positive
EPS_X = (-0.01, -0.03)  # horizontal strain (extension)
BROKEN = (0.08, 0.25)  # fraction of the bonds broken at each snapshot
KN = 1e7  # N/m, contact and bond stiffness


def specimen(rng, nx=12, ny=10, spacing=0.97e-3):
    """Positions (n x 2) and radii of a jittered triangular lattice, centred on the origin."""
    pts = []
    for j in range(ny):
        for i in range(nx):
            pts.append(((i + 0.5 * (j % 2)) * spacing, j * spacing * math.sqrt(3) / 2))
    x = np.array(pts)
    x -= x.mean(axis=0)
    x += rng.uniform(-0.02e-3, 0.02e-3, x.shape)
    r = 0.5e-3 * (1 - rng.uniform(0.0, 0.08, len(x)))
    return x, r


def pairs_within(x, r, gap):
    """Pairs (i, j), i < j, of particle rows whose surfaces are closer than gap."""
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    i, j = np.nonzero(np.triu(d < r[:, None] + r[None, :] + gap, k=1))
    return list(zip(i.tolist(), j.tolist()))


def write_snapshot(path, k, ids, x0, r, bonds, modes, a, rng):
    """Snapshot k: the specimen x0 deformed to EPS_A[k], bonds broken up to BROKEN[k]."""
    n = len(ids)
    order = np.argsort(ids)  # rows in increasing id
    ids, x0, r = ids[order], x0[order], r[order]
    row_of = np.empty(n, dtype=int)
    row_of[order] = np.arange(n)  # lattice index -> row
    F = np.diag([1.0 + EPS_X[k], 1.0 - EPS_A[k]])
    x = x0 @ F.T
    # Bonds: as pairs of ids (id1 < id2), broken ones with their mode.
    state = {}
    for b, ((i, j), mode) in enumerate(zip(bonds, modes)):
        p, q = sorted((int(ids[row_of[i]]), int(ids[row_of[j]])))
        state[(p, q)] = mode if b < BROKEN[k] * len(bonds) else 0
    # Contacts: overlapping pairs and intact bonds.
    row = {int(v): t for t, v in enumerate(ids)}
    keys = set()
    for i, j in pairs_within(x, r, 0.0):
        keys.add(tuple(sorted((int(ids[i]), int(ids[j])))))
    keys |= {ij for ij, s in state.items() if s == 0}
    cid = np.array(sorted(keys), dtype=np.int64).reshape(-1, 2)
    index = np.array([[row[i], row[j]] for i, j in cid], dtype=np.int64).reshape(-1, 2)
    m = len(cid)
    dist = np.linalg.norm(x[index[:, 1]] - x[index[:, 0]], axis=1) if m else np.zeros(0)
    un = (r[index[:, 0]] + r[index[:, 1]] - dist) if m else np.zeros(0)
    bonded = np.array([int(state.get((int(i), int(j))) == 0) for i, j in cid], dtype=np.int8)
    mode = np.array([state.get((int(i), int(j))) or 0 for i, j in cid], dtype=np.int8)
    fn = KN * un
    fn[(bonded == 0) & (fn < 0)] = 0.0
    fs = 0.3 * np.abs(fn) * rng.uniform(-1, 1, m)
    pbonds = np.bincount(index[bonded == 1].reshape(-1), minlength=n).astype(np.int32)
    box = np.array([(x[:, 0] - r).min(), (x[:, 1] - r).min(), (x[:, 0] + r).max(), (x[:, 1] + r).max()])
    # Velocity: the affine field of the walls, a shear band along the diagonal, noise.
    rate = 10.0  # 1/s
    L = rate * np.diag([-EPS_X[k] / EPS_A[k] * 0.5, -1.0])
    v = x @ L.T
    t = np.array([1.0, 1.0]) / math.sqrt(2)
    s = x @ np.array([-1.0, 1.0]) / math.sqrt(2)  # signed distance to the band
    v += 0.3 * rate * 1e-3 * np.tanh(s / 1.0e-3)[:, None] * t
    v += 0.02 * rate * 1e-3 * rng.standard_normal(v.shape)
    vel = np.column_stack([v, np.zeros(n)])
    force = np.column_stack([rng.normal(0, 1e-3, (n, 2)), np.zeros(n)])
    step = STEPS[k]
    with h5py.File(path, "w") as f:
        f.attrs["schema"] = np.bytes_("bdem-snapshot")
        f.attrs["schema_version"] = np.int32(2)
        f.attrs["bdem_version"] = np.bytes_("0.1.0")
        f.attrs["step"] = np.int64(step)
        f.attrs["time"] = np.float64(step * DT)
        f.attrs["ranks"] = np.int32(1)
        f.attrs["stage"] = np.bytes_("biaxial")
        attrs = {}
        if a.box:
            area = (box[2] - box[0]) * (box[3] - box[1])
            solid = float(np.sum(math.pi * r**2))
            attrs = {"eps_a": EPS_A[k], "eps_v": EPS_A[k] + EPS_X[k], "e": (area - solid) / solid,
                     "p": 120e3 + 10e3 * k, "q": 40e3 + 20e3 * k}
            for name, v in attrs.items():
                f.attrs[name] = np.float64(v)
            f.attrs["box"] = box
        g = f.create_group("particles")
        g["id"] = ids.astype(np.int64)
        g["index"] = np.arange(n, dtype=np.int64)
        g["position"] = x
        g["radius"] = r
        g["velocity"] = vel
        g["omega"] = rng.normal(0, 1.0, n)
        g["theta"] = rng.normal(0, 0.1, n)
        g["force"] = force
        g["torque"] = rng.normal(0, 1e-7, n)
        g["bonds"] = pbonds
        g = f.create_group("contacts")
        g["id"] = cid
        g["index"] = index
        g["fn"] = fn
        g["fs"] = fs
        g["bonded"] = bonded
        g["mode"] = mode
        # The box of four walls (bottom, top, left, right), pushed by the disks.
        walls = box_walls(box) if a.box else []
        nw = len(walls)
        g = f.create_group("walls")
        g["point"] = np.array([w[0] for w in walls], dtype=float).reshape(-1, 2)
        g["normal"] = np.array([w[1] + (0.0,) for w in walls], dtype=float).reshape(-1, 3)
        g["velocity"] = np.array([(-0.5 * w[1][0] * rate * 1e-3, -w[1][1] * rate * 1e-3, 0.0) for w in walls],
                                 dtype=float).reshape(-1, 3)
        g["force"] = np.array([(-w[1][0] * 50.0, -w[1][1] * 80.0, 0.0) for w in walls], dtype=float).reshape(-1, 3)
        g["contacts"] = np.full(nw, 9, dtype=np.int64)
        g["ends"] = np.array([e for w in walls for e in w[2]], dtype=float).reshape(-1, 2)
        g["index"] = np.arange(2 * nw, dtype=np.int64).reshape(-1, 2)
        nb = 0
        if a.bonds:
            g = f.create_group("bonds")
            keys = sorted(state)
            g["id"] = np.array(keys, dtype=np.int64).reshape(-1, 2)
            g["state"] = np.array([state[ij] for ij in keys], dtype=np.int8)
            nb = len(keys)
        f.attrs["sizes"] = np.array([n, m, nb, nw], dtype=np.int64)
    forced = int(np.sum((fn != 0) | (fs != 0)))
    hist = {"step": step, "time": step * DT, "contacts": forced, "bonds_intact": int(np.sum(bonded == 1)), **attrs}
    return step * DT, n, m, nw, hist


def box_walls(box):
    """The walls of a box xmin, ymin, xmax, ymax: (point, inward normal, (end, end)) each, the
    segments running along (-ny, nx)."""
    x0, y0, x1, y1 = box
    return [((x0, y0), (0.0, 1.0), ((x1, y0), (x0, y0))),
            ((x0, y1), (0.0, -1.0), ((x0, y1), (x1, y1))),
            ((x0, y0), (1.0, 0.0), ((x0, y0), (x0, y1))),
            ((x1, y0), (-1.0, 0.0), ((x1, y1), (x1, y0)))]


def item(file, path, dims, ntype, prec):
    d = " ".join(str(v) for v in dims)
    return (f'<DataItem Format="HDF" NumberType="{ntype}" Precision="{prec}" Dimensions="{d}">'
            f"{file}:{path}</DataItem>")


def xdmf_step(grid, file, time, n, m, nw):
    """The XDMF of one snapshot in the index of one grid: a uniform grid named as the series."""
    if grid == "particles":
        topo = ("Polyvertex", 1, n, "/particles/index")
        geo = ("/particles/position", n)
        attrs = [("id", "Scalar", (n,), "Int", 8), ("radius", "Scalar", (n,), "Float", 8),
                 ("velocity", "Vector", (n, 3), "Float", 8), ("omega", "Scalar", (n,), "Float", 8),
                 ("theta", "Scalar", (n,), "Float", 8), ("force", "Vector", (n, 3), "Float", 8),
                 ("torque", "Scalar", (n,), "Float", 8), ("bonds", "Scalar", (n,), "Int", 4)]
    elif grid == "contacts":
        topo = ("Polyline", 2, m, "/contacts/index")
        geo = ("/particles/position", n)
        attrs = [("fn", "Scalar", (m,), "Float", 8), ("fs", "Scalar", (m,), "Float", 8),
                 ("bonded", "Scalar", (m,), "Char", 1), ("mode", "Scalar", (m,), "Char", 1)]
    else:
        topo = ("Polyline", 2, nw, "/walls/index")
        geo = ("/walls/ends", 2 * nw)
        attrs = [("normal", "Vector", (nw, 3), "Float", 8), ("velocity", "Vector", (nw, 3), "Float", 8),
                 ("force", "Vector", (nw, 3), "Float", 8), ("contacts", "Scalar", (nw,), "Int", 8)]
    center = "Node" if grid == "particles" else "Cell"
    kind, nodes, cells, conn = topo
    dims = (cells,) if nodes == 1 else (cells, nodes)
    out = [f'    <Grid Name="{grid}" GridType="Uniform">',
           f'      <Time Value="{time!r}"/>',
           f'      <Topology TopologyType="{kind}" NodesPerElement="{nodes}" NumberOfElements="{cells}">'
           f'{item(file, conn, dims, "Int", 8)}</Topology>',
           f'      <Geometry GeometryType="XY">{item(file, geo[0], (geo[1], 2), "Float", 8)}</Geometry>']
    table = conn.rsplit("/", 1)[0]
    for name, akind, adims, ntype, prec in attrs:
        out.append(f'      <Attribute Name="{name}" AttributeType="{akind}" Center="{center}">'
                   f'{item(file, table + "/" + name, adims, ntype, prec)}</Attribute>')
    out.append('    </Grid>')
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("outdir")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--no-box", dest="box", action="store_false", help="no box attributes")
    ap.add_argument("--no-bonds", dest="bonds", action="store_false", help="no /bonds group, no bonded contacts")
    ap.add_argument("--history", action="store_true", help="also history.csv and summary.json")
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    x0, r = specimen(rng)
    n = len(r)
    ids = np.sort(rng.choice(np.arange(1, 4 * n), size=n, replace=False))
    ids = rng.permutation(ids).astype(np.int64)  # id of each lattice disk, not in lattice order
    bonds = pairs_within(x0, r, 0.03e-3) if a.bonds else []
    bonds = [bonds[t] for t in rng.permutation(len(bonds))]  # the first ones break first
    modes = [int(v) for v in rng.choice([1, 2, 3], size=len(bonds), p=[0.5, 0.2, 0.3])]
    sdir = os.path.join(a.outdir, "snapshots")
    os.makedirs(sdir, exist_ok=True)
    written, history = [], []
    for k, step in enumerate(STEPS):
        name = f"snap_{step:010d}.h5"
        time, n_rows, m, nw, hist = write_snapshot(os.path.join(sdir, name), k, ids, x0, r, bonds, modes, a, rng)
        written.append((name, time, n_rows, m, nw))
        history.append(hist)
    for grid in ("particles", "contacts", "walls"):
        lines = ['<?xml version="1.0" ?>', '<Xdmf Version="3.0">', "  <Domain>",
                 f'  <Grid Name="{grid}" GridType="Collection" CollectionType="Temporal">']
        for name, time, n_rows, m, nw in written:
            lines += xdmf_step(grid, name, time, n_rows, m, nw)
        lines += ["  </Grid>", "  </Domain>", "</Xdmf>"]
        tmp = os.path.join(sdir, grid + ".xdmf.tmp")
        with open(tmp, "w") as f:
            f.write("\n".join(lines) + "\n")
        os.replace(tmp, os.path.join(sdir, grid + ".xdmf"))
    if a.history:
        cols = list(history[0])
        with open(os.path.join(a.outdir, "history.csv"), "w") as f:
            f.write(",".join(cols) + "\n")
            for h in history:
                f.write(",".join(repr(h[c]) for c in cols) + "\n")
        with open(os.path.join(a.outdir, "summary.json"), "w") as f:
            f.write(f'{{\n  "particles": {n}\n}}\n')
    print(f"wrote {len(STEPS)} snapshots of {n} disks and {len(bonds)} bonds to {a.outdir}")


if __name__ == "__main__":
    main()
