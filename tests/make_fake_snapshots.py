#!/usr/bin/python3
"""Writes a small bdem-like output folder with HDF5 snapshots laid out as docs/snapshots.md
specifies, for testing tools/check_snapshots.py and the snapshot figures of tools/figures.py
without running bdem.

Usage: /usr/bin/python3 tests/make_fake_snapshots.py OUTDIR [--seed S] [--no-box] [--no-bonds]

The specimen is a jittered triangular lattice of about 120 polydisperse disks (ids shuffled and
with gaps, so that table rows and ids differ), bonded at its neighbour pairs, deformed in two
steps of a biaxial compression (eps_a = 2 % and 5 %). Each snapshot has its contacts (every
overlapping pair and every intact bond, with linear-spring forces, so bonds in tension have
fn < 0), bonds broken in all three modes (more in the second), and a velocity field that is an
affine field plus a shear band along a diagonal plus noise. OUTDIR/snapshots.xdmf names both.
--no-box leaves out the box attributes (a scene without walls); --no-bonds writes no /bonds group
and no bonded contacts (a scene without bonds).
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
        f.attrs["schema_version"] = np.int32(1)
        f.attrs["bdem_version"] = np.bytes_("0.1.0")
        f.attrs["step"] = np.int64(step)
        f.attrs["time"] = np.float64(step * DT)
        f.attrs["ranks"] = np.int32(1)
        f.attrs["stage"] = np.bytes_("biaxial")
        if a.box:
            box = np.array([(x[:, 0] - r).min(), (x[:, 1] - r).min(), (x[:, 0] + r).max(), (x[:, 1] + r).max()])
            area = (box[2] - box[0]) * (box[3] - box[1])
            solid = float(np.sum(math.pi * r**2))
            f.attrs["eps_a"] = np.float64(EPS_A[k])
            f.attrs["eps_v"] = np.float64(EPS_A[k] + EPS_X[k])
            f.attrs["e"] = np.float64((area - solid) / solid)
            f.attrs["p"] = np.float64(120e3 + 10e3 * k)
            f.attrs["q"] = np.float64(40e3 + 20e3 * k)
            f.attrs["box"] = box
        g = f.create_group("particles")
        g["id"] = ids.astype(np.int64)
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
        if a.bonds:
            g = f.create_group("bonds")
            keys = sorted(state)
            g["id"] = np.array(keys, dtype=np.int64).reshape(-1, 2)
            g["state"] = np.array([state[ij] for ij in keys], dtype=np.int8)
    return step * DT, n, m


def item(file, path, dims, ntype, prec):
    d = " ".join(str(v) for v in dims)
    return (f'<DataItem Format="HDF" NumberType="{ntype}" Precision="{prec}" Dimensions="{d}">'
            f"{file}:{path}</DataItem>")


def xdmf_step(file, time, n, m):
    """The XDMF of one snapshot: a spatial collection of the grids particles and contacts."""
    pos = item(file, "/particles/position", (n, 2), "Float", 8)
    node = [("id", "Scalar", (n,), "Int", 8), ("radius", "Scalar", (n,), "Float", 8),
            ("velocity", "Vector", (n, 3), "Float", 8), ("omega", "Scalar", (n,), "Float", 8),
            ("theta", "Scalar", (n,), "Float", 8), ("force", "Vector", (n, 3), "Float", 8),
            ("torque", "Scalar", (n,), "Float", 8), ("bonds", "Scalar", (n,), "Int", 4)]
    cell = [("fn", "Scalar", (m,), "Float", 8), ("fs", "Scalar", (m,), "Float", 8),
            ("bonded", "Scalar", (m,), "Char", 1), ("mode", "Scalar", (m,), "Char", 1)]
    out = [f'      <Grid Name="{os.path.basename(file)[:-3]}" GridType="Collection" CollectionType="Spatial">',
           f'        <Time Value="{time!r}"/>',
           '        <Grid Name="particles" GridType="Uniform">',
           f'          <Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1"/>',
           f'          <Geometry GeometryType="XY">{pos}</Geometry>']
    for name, kind, dims, ntype, prec in node:
        out.append(f'          <Attribute Name="{name}" AttributeType="{kind}" Center="Node">'
                   f'{item(file, "/particles/" + name, dims, ntype, prec)}</Attribute>')
    out += ['        </Grid>',
            '        <Grid Name="contacts" GridType="Uniform">',
            f'          <Topology TopologyType="Polyline" NodesPerElement="2" NumberOfElements="{m}">'
            f'{item(file, "/contacts/index", (m, 2), "Int", 8)}</Topology>',
            f'          <Geometry GeometryType="XY">{pos}</Geometry>']
    for name, kind, dims, ntype, prec in cell:
        out.append(f'          <Attribute Name="{name}" AttributeType="{kind}" Center="Cell">'
                   f'{item(file, "/contacts/" + name, dims, ntype, prec)}</Attribute>')
    out += ['        </Grid>', '      </Grid>']
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("outdir")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--no-box", dest="box", action="store_false", help="no box attributes")
    ap.add_argument("--no-bonds", dest="bonds", action="store_false", help="no /bonds group, no bonded contacts")
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    x0, r = specimen(rng)
    n = len(r)
    ids = np.sort(rng.choice(np.arange(1, 4 * n), size=n, replace=False))
    ids = rng.permutation(ids).astype(np.int64)  # id of each lattice disk, not in lattice order
    bonds = pairs_within(x0, r, 0.03e-3) if a.bonds else []
    bonds = [bonds[t] for t in rng.permutation(len(bonds))]  # the first ones break first
    modes = [int(v) for v in rng.choice([1, 2, 3], size=len(bonds), p=[0.5, 0.2, 0.3])]
    os.makedirs(os.path.join(a.outdir, "snapshots"), exist_ok=True)
    lines = ['<?xml version="1.0" ?>', '<Xdmf Version="3.0">', "  <Domain>",
             '    <Grid Name="snapshots" GridType="Collection" CollectionType="Temporal">']
    for k, step in enumerate(STEPS):
        rel = f"snapshots/snap_{step:010d}.h5"
        time, n_rows, m = write_snapshot(os.path.join(a.outdir, rel), k, ids, x0, r, bonds, modes, a, rng)
        lines += xdmf_step(rel, time, n_rows, m)
    lines += ["    </Grid>", "  </Domain>", "</Xdmf>"]
    tmp = os.path.join(a.outdir, "snapshots.xdmf.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, os.path.join(a.outdir, "snapshots.xdmf"))
    print(f"wrote {len(STEPS)} snapshots of {n} disks and {len(bonds)} bonds to {a.outdir}")


if __name__ == "__main__":
    main()
