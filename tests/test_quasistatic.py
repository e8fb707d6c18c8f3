#!/usr/bin/python3
"""history.csv's kinetic energies about the box's affine field (ke_affine, ke_mean, ke_fluct,
ke_ratio; docs/model.md, "Quasi-static measures") against a computation of their own from the
snapshots of the same steps: the disks' positions, velocities, spins and radii, and the walls'
positions and velocities, with the definitions written out here.

Two runs: the miniature study programme sheared in biaxial compression (side walls servoed as a
pair), and free disks in a box whose four walls move at prescribed, unequal speeds (so that the
affine field has a velocity of its own at the box centre).

Usage: test_quasistatic.py BDEM WORKDIR
"""
import math
import os
import subprocess
import sys

import h5py
import numpy as np

BDEM, WORK = sys.argv[1], sys.argv[2]
RHO, T = 2650.0, 1.0  # the scenes' density (the default) and thickness


def run(name, scene):
    d = os.path.join(WORK, name)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "scene.toml"), "w") as f:
        f.write(scene)
    r = subprocess.run([BDEM, "run", "scene.toml", "--out", "out", "--overwrite", "-q"], cwd=d, capture_output=True,
                       text=True, env=dict(os.environ, OMPI_MCA_ess_singleton_isolated="1", OMPI_MCA_btl="self",
                                           OMPI_MCA_pml="ob1"))
    if r.returncode != 0:
        sys.exit(f"{name}: bdem exited {r.returncode}: {r.stderr}")
    return os.path.join(d, "out")


def by_hand(snap):
    with h5py.File(snap, "r") as f:
        x = f["particles/position"][:, :2]
        v = f["particles/velocity"][:, :2]
        w = f["particles/omega"][:]
        r = f["particles/radius"][:]
        pt = f["walls/point"][:]
        nrm = f["walls/normal"][:, :2]
        wv = f["walls/velocity"][:, :2]
        step = int(f.attrs["step"])
    side = {}
    for k in range(len(pt)):
        side[{(1.0, 0.0): "l", (-1.0, 0.0): "r", (0.0, 1.0): "b", (0.0, -1.0): "t"}[tuple(nrm[k])]] = k
    xl, xr, yb, yt = pt[side["l"], 0], pt[side["r"], 0], pt[side["b"], 1], pt[side["t"], 1]
    vxl, vxr, vyb, vyt = wv[side["l"], 0], wv[side["r"], 0], wv[side["b"], 1], wv[side["t"], 1]
    x0, y0 = 0.5 * (xl + xr), 0.5 * (yb + yt)
    exx, eyy = (vxr - vxl) / (xr - xl), (vyt - vyb) / (yt - yb)
    va = np.column_stack([0.5 * (vxl + vxr) + exx * (x[:, 0] - x0), 0.5 * (vyb + vyt) + eyy * (x[:, 1] - y0)])
    m = RHO * math.pi * r**2 * T
    rel = v - va
    V = (m[:, None] * rel).sum(0) / m.sum()
    dv = rel - V
    ke_affine = 0.5 * (m * (va**2).sum(1)).sum()
    ke_mean = 0.5 * m.sum() * (V**2).sum()
    ke_fluct = 0.5 * (m * (dv**2).sum(1)).sum() + 0.25 * (m * r**2 * w**2).sum()
    return step, ke_affine, ke_mean, ke_fluct


def compare(out, what):
    h = np.genfromtxt(os.path.join(out, "history.csv"), delimiter=",", names=True)
    snaps = sorted(os.listdir(os.path.join(out, "snapshots")))
    snaps = [s for s in snaps if s.endswith(".h5")]
    checked = 0
    worst = 0.0
    for s in snaps:
        step, ka, km, kf = by_hand(os.path.join(out, "snapshots", s))
        row = h[h["step"] == step]
        if len(row) != 1:
            continue
        row = row[0]
        if ka == 0:
            if not math.isnan(row["ke_ratio"]):
                sys.exit(f"{what} step {step}: walls at rest, yet ke_ratio = {row['ke_ratio']} (expected empty)")
            continue
        # The total, as the split adds up with the cross term, is history's own ke.
        for name, mine in (("ke_affine", ka), ("ke_mean", km), ("ke_fluct", kf), ("ke_ratio", (km + kf) / ka)):
            theirs = row[name]
            # ke_mean is a difference of two large numbers in bdem's sums: compare it with the
            # scale of the motion about the field, not with itself.
            scale = abs(mine) if name != "ke_mean" else km + kf
            err = abs(theirs - mine) / max(scale, 1e-300)
            worst = max(worst, err)
            if err > 1e-9:
                sys.exit(f"{what} step {step}: {name} {theirs!r} in history.csv, {mine!r} by hand (rel. error {err:.2e})")
        checked += 1
    if checked < 3:
        sys.exit(f"{what}: only {checked} snapshot steps with a history row and a deforming box")
    print(f"{what}: {checked} steps agree (largest relative difference {worst:.2e})")


# 1. The miniature study programme, snapshots through its biaxial stage.
ucm = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "scenes", "ucm_biaxial.toml")).read()
ucm = ucm.replace("every = 500", "every = 500\nsnapshot_every = 1500")
compare(run("ucm", ucm), "biaxial")

# 2. Free disks in a box whose walls move at unequal prescribed speeds (no servo).
rng = np.random.default_rng(7)
rows = []
k = 0
for i in range(8):
    for j in range(6):
        k += 1
        rows.append(f"{{id = {k}, x = {0.02 + 0.02 * i:.6g}, y = {0.02 + 0.02 * j:.6g}, r = {0.004 + 0.003 * rng.random():.6g}, "
                    f"vx = {rng.normal(0.05, 0.1):.6g}, vy = {rng.normal(-0.02, 0.1):.6g}, omega = {rng.normal(0, 20):.6g}}}")
free = "particles = [\n  " + ",\n  ".join(rows) + "\n]\n" + """
[[walls]]
name = "left"
point = [0.0, 0.0]
normal = [1.0, 0.0]
velocity = [0.02, 0.0]

[[walls]]
name = "right"
point = [0.17, 0.0]
normal = [-1.0, 0.0]
velocity = [-0.05, 0.0]

[[walls]]
name = "bottom"
point = [0.0, 0.0]
normal = [0.0, 1.0]

[[walls]]
name = "top"
point = [0.0, 0.13]
normal = [0.0, -1.0]
velocity = [0.0, -0.03]

[run]
steps = 3000
dt_factor = 0.2

[output]
every = 500
snapshot_every = 500
"""
compare(run("free", free), "prescribed walls")
