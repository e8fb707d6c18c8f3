#!/usr/bin/python3
"""tools/local_fields.py on synthetic fields with known answers: a uniform affine map of a random
packing (every cell's gradient, area strain and shear strain in closed form, no band), shear bands
of known angle, thickness and position (found within 2 degrees, 25 % and one cell; not found in a
uniform field or under a weak contrast), a rigid rotation (no strain, the imposed rotation), the
void ratio of a square lattice in cells of whole periods, bonds broken in one half of a specimen,
and the command line on the snapshots tests/make_fake_snapshots.py writes (skipped without h5py
or matplotlib). Exits non-zero on a mismatch.

Usage: tests/test_local_fields.py [WORKDIR]   (default: a temporary folder, removed)
"""
import importlib.util
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tools"))
import local_fields as lf  # noqa: E402

fails = []
D = 1e-3  # the disks' largest diameter, m


def check(what, ok, detail=""):
    if not ok:
        fails.append(f"{what}{': ' + detail if detail else ''}")


def packing(seed, n=60):
    """A random packing: a jittered triangular lattice of n columns of polydisperse disks
    (diameters 0.8 to 1 D), ids shuffled; its box."""
    rng = np.random.default_rng(seed)
    rows = int(n / (math.sqrt(3) / 2))
    j, i = np.mgrid[0:rows, 0:n]
    x = np.column_stack([(i + 0.5 * (j % 2) + 0.25).ravel() * D, (j + 0.5).ravel() * D * math.sqrt(3) / 2])
    x += rng.uniform(-0.05 * D, 0.05 * D, x.shape)
    r = 0.5 * D * (1 - rng.uniform(0.0, 0.2, len(x)))
    ids = rng.permutation(len(x)) * 3 + 5
    return ids, x, r, (0.0, 0.0, n * D, rows * D * math.sqrt(3) / 2)


def snap(ids, x, r, box=None, **more):
    return dict(id=ids, x=x, r=r, box=None if box is None else np.asarray(box, dtype=float), **more)


def green_gamma(F):
    """gamma_max of the Green-Lagrange strain of F, written out."""
    C = F.T @ F
    exx, eyy, exy = 0.5 * (C[0, 0] - 1), 0.5 * (C[1, 1] - 1), 0.5 * C[0, 1]
    return math.sqrt((exx - eyy) ** 2 + 4 * exy**2)


# A uniform affine map: every cell's gradient is the imposed one.
ids, X, r, box = packing(1)
H0 = np.array([[0.012, -0.03], [0.021, -0.025]])
F0 = np.eye(2) + H0
x = np.array([2e-4, -1e-4]) + X @ F0.T
f = lf.local_fields(snap(ids, X, r), snap(ids, x, r))
H = f["H"]
ok = np.isfinite(H).all(axis=(2, 3))
check("affine: every cell fitted", ok.all(), f"{(~ok).sum()} of {ok.size} cells without a fit")
err = float(np.nanmax(np.abs(H - H0)))
check("affine: gradient of every cell", err < 1e-12, f"largest |H - H0| = {err:.3g}")
eps_v = 1 - np.linalg.det(F0)
check("affine: area strain", np.nanmax(np.abs(f["eps_v"] - eps_v)) < 1e-12, f"{np.nanmean(f['eps_v'])!r} vs {eps_v!r}")
g0 = green_gamma(F0)
check("affine: gamma_max", np.nanmax(np.abs(f["gamma_max"] - g0)) < 1e-12, f"{np.nanmean(f['gamma_max'])!r} vs {g0!r}")
w0 = math.atan2(F0[1, 0] - F0[0, 1], F0[0, 0] + F0[1, 1])
check("affine: rotation", np.nanmax(np.abs(f["rotation"] - w0)) < 1e-12)
check("affine: fit over all disks", np.max(np.abs(f["H_all"] - H0)) < 1e-12)
check("affine: no band in a uniform field", not f["band"].found, f"band reported: {f['band']}")
g = f["grid"]
check("affine: grid of 4 d_mean cells", g.nx == round(box[2] / (4 * f["d_mean"])) and abs(g.dx / f["d_mean"] - 4) < 0.2,
      f"{g}")
# Small strain: gamma_max is sqrt((Hxx - Hyy)^2 + (Hxy + Hyx)^2) to first order; compression is +.
Hs = 1e-6 * np.array([[1.0, 3.0], [-0.5, -2.0]])
m = lf.strain_measures(Hs)
gs = math.hypot(Hs[0, 0] - Hs[1, 1], Hs[0, 1] + Hs[1, 0])
check("small strain gamma_max", abs(m["gamma_max"] - gs) < 1e-5 * gs, f"{m['gamma_max']!r} vs {gs!r}")
check("small strain eps_v", abs(m["eps_v"] - 1e-6) < 1e-11, f"{m['eps_v']!r}")
check("isotropic compression has eps_v > 0", lf.strain_measures(-0.01 * np.eye(2))["eps_v"] > 0)
# One cell deformed on its own: only its gradient changes (the fit is the cell's, not the
# specimen's).
c = g.cell(x)
k = c == (g.ny // 2) * g.nx + g.nx // 2
X2 = X.copy()
X2[k] -= 0.05 * (X[k] - X[k].mean(axis=0))
f2 = lf.local_fields(snap(ids, X2, r), snap(ids, x, r))
moved = np.abs(f2["H"] - H).max(axis=(2, 3)) > 1e-9
check("affine: a cell deformed alone changes alone", moved.sum() == 1 and moved[g.ny // 2, g.nx // 2],
      f"{moved.sum()} cells changed")


# Shear bands: displacement along the band, a linear ramp across it, rigid blocks outside.
def band_case(seed, angle, thickness, offset, shear=0.2, background=0.0):
    """A band of the given angle (deg), thickness and offset (in d_mean; the offset from the box's
    centre along the normal) through a packing; background: a uniform simple shear along x added
    everywhere. Returns the fields, the band's normal, a point of its centre line, the disks'
    positions in the second snapshot and their signed distances to the centre line."""
    ids, x, r, box = packing(seed)
    d = 2 * float(np.mean(r))
    thickness, offset = thickness * d, offset * d
    t = math.radians(angle)
    tv, nv = np.array([math.cos(t), math.sin(t)]), np.array([-math.sin(t), math.cos(t)])
    p = np.array([box[2], box[3]]) / 2 + offset * nv
    s = (x - p) @ nv
    u = shear * np.clip(s, -thickness / 2, thickness / 2)[:, None] * tv
    u[:, 0] += background * (x[:, 1] - box[3] / 2)
    return lf.local_fields(snap(ids, x - u, r), snap(ids, x, r, box)), nv, p, x, s


for angle in (30.0, 60.0, 120.0, 90.0):
    f, nv, p, xx, s = band_case(2, angle, 6.0, 5.0)
    b, d, cell = f["band"], f["d_mean"], f["grid"].dx
    tag = f"band at {angle:g} deg"
    check(f"{tag}: found", b.found, str(b))
    da = (b.angle - angle + 90) % 180 - 90
    check(f"{tag}: angle within 2 deg", abs(da) <= 2, f"{b.angle:.2f}")
    if angle != 90.0:  # along the columns of cells the profile has a point a cell: thickness to about a cell
        check(f"{tag}: thickness within 25 %", abs(b.thickness - 6.0) <= 0.25 * 6.0,
              f"{b.thickness:.3g} d_mean, want 6")
    off = abs((np.array(b.point) - p) @ nv)
    check(f"{tag}: centre line within one cell", off <= cell, f"{off / d:.3g} d_mean off")
    check(f"{tag}: inclination", abs(b.inclination - min(angle, 180 - angle)) <= 2, f"{b.inclination:.2f}")
    # Cells whose disks are all inside the band are in simple shear, those all outside are rigid.
    cx = f["grid"].cell(xx)
    inside = np.array([np.all(np.abs(s[cx == k]) < 3.0 * d) for k in range(f["grid"].nx * f["grid"].ny)])
    outside = np.array([np.all(np.abs(s[cx == k]) > 3.0 * d) for k in range(f["grid"].nx * f["grid"].ny)])
    gam = f["gamma_max"].ravel()
    gin = green_gamma(np.eye(2) + 0.2 * np.outer([math.cos(math.radians(angle)), math.sin(math.radians(angle))], nv))
    check(f"{tag}: cells inside the band", inside.any() and np.nanmax(np.abs(gam[inside] - gin)) < 1e-9,
          f"{inside.sum()} cells, gamma {gam[inside]} vs {gin}")
    check(f"{tag}: cells outside are rigid", np.nanmax(gam[outside]) < 1e-12)
    check(f"{tag}: area strain zero inside and outside", np.nanmax(np.abs(f["eps_v"].ravel()[inside | outside])) < 1e-9)
    # A wrong angle scores lower: the profile's peak over its median, 10 degrees off.
    ok = np.isfinite(f["gamma_max"])
    cc, gg = f["grid"].centres()[ok], f["gamma_max"][ok]

    def score(a):
        prof = lf.band_profile(cc, gg, a % 180, cell, cell / 8)[1]
        return np.nanmax(prof) - np.nanmedian(prof)

    wrong = [angle - 10, angle + 10] + ([180 - angle] if angle != 90 else [])  # and the mirror image
    check(f"{tag}: wrong angles score lower", score(angle) > max(map(score, wrong)))
    if angle == 30.0:
        fields30 = f
# The detector is not fooled: a band over a uniform shear is found; one too faint (peak less than
# twice the background) is not, nor is the uniform shear alone.
f = band_case(3, 60.0, 6.0, -4.0, shear=0.2, background=0.02)[0]
check("band over a uniform shear found", f["band"].found and abs(f["band"].angle - 60) <= 2, str(f["band"]))
f = band_case(3, 60.0, 6.0, -4.0, shear=0.015, background=0.02)[0]
check("a faint band is no band", not f["band"].found, str(f["band"]))
f = band_case(3, 60.0, 6.0, -4.0, shear=0.0, background=0.02)[0]
check("uniform simple shear: no band", not f["band"].found, str(f["band"]))
g0 = green_gamma(np.array([[1, 0.02], [0, 1]]))
check("uniform simple shear: gamma_max", np.nanmax(np.abs(f["gamma_max"] - g0)) < 1e-12)

# A rigid rotation: no strain, the imposed rotation, the disks' own spin averaged.
ids, X, r, box = packing(4)
a = 0.3
R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
x = X @ R.T + np.array([0.01, -0.02])
th0 = np.random.default_rng(5).normal(0, 1, len(ids))
f = lf.local_fields(snap(ids, X, r, theta=th0), snap(ids, x, r, theta=th0 + 0.7))
check("rotation: no shear", np.nanmax(f["gamma_max"]) < 1e-12, f"{np.nanmax(f['gamma_max'])!r}")
check("rotation: no area strain", np.nanmax(np.abs(f["eps_v"])) < 1e-12, f"{np.nanmax(np.abs(f['eps_v']))!r}")
check("rotation: rotation", np.nanmax(np.abs(f["rotation"] - a)) < 1e-12, f"{np.nanmean(f['rotation'])!r}")
check("rotation: cells fitted", np.isfinite(f["rotation"]).mean() > 0.5)
check("rotation: disk rotation", np.nanmax(np.abs(f["disk_rotation"] - 0.7)) < 1e-12)
check("rotation: no band", not f["band"].found, str(f["band"]))

# Void ratio: a square lattice of diameter D at spacing 1.1 D, in cells of 4 x 4 periods (4.4 D),
# cut anywhere; the box shifted so that disks are cut by the cells' sides in x and y.
sp, n = 1.1 * D, 40
j, i = np.mgrid[-1:n + 1, -1:n + 1]
xl = np.column_stack([(i.ravel() + 0.5) * sp, (j.ravel() + 0.5) * sp])
rl = np.full(len(xl), 0.5 * D)
idl = np.arange(len(xl))
shift = np.array([0.37, 0.61]) * sp
boxl = (shift[0], shift[1], shift[0] + n * sp, shift[1] + n * sp)
f = lf.local_fields(snap(idl, xl, rl), snap(idl, xl, rl), cell=4.4, box=boxl)
e_exact = 4 * 1.21 / math.pi - 1
e = f["void_ratio"]
check("lattice: 10 x 10 cells", e.shape == (10, 10), str(e.shape))
dev = float(np.max(np.abs(e / e_exact - 1)))
check("lattice: void ratio of every cell within 1 %", dev < 0.01, f"largest deviation {100 * dev:.3g} %")
check("lattice: void ratio of every cell within 1e-3", dev < 1e-3, f"largest deviation {100 * dev:.3g} %")
# The same lattice at spacing 1.2 D reads another void ratio (the check sees the packing).
x12, box12 = xl * 1.2 / 1.1, tuple(np.array(boxl) * 1.2 / 1.1)
f = lf.local_fields(snap(idl, x12, rl), snap(idl, x12, rl), cell=4.8, box=box12)
check("lattice: spacing 1.2 D", np.max(np.abs(f["void_ratio"] / (4 * 1.44 / math.pi - 1) - 1)) < 1e-3)

# Breakage: bonds between lattice neighbours, broken between the snapshots in the left half only
# (by their midpoints: a bond across the middle is on the right, its lower-id disk on the left);
# bonds already broken at the first snapshot (right half) count nowhere.
sp, n = 1.0 * D, 40
j, i = np.mgrid[0:n, 0:n]
xb = np.column_stack([(i.ravel() + 0.75) * sp, (j.ravel() + 0.5) * sp])
idb = np.arange(len(xb)) * 2 + 1
rb = np.full(len(xb), 0.5 * D)
k = np.arange(len(xb)).reshape(n, n)
pairs = np.concatenate([np.column_stack([k[:, :-1].ravel(), k[:, 1:].ravel()]),
                        np.column_stack([k[:-1, :].ravel(), k[1:, :].ravel()])])
mid = 0.5 * (xb[pairs[:, 0]] + xb[pairs[:, 1]])
left = mid[:, 0] < 20 * sp  # the middle of the box, a side of cells; bonds across it are on its right
rng = np.random.default_rng(6)
st0 = np.where(~left & (rng.random(len(pairs)) < 0.2), 1, 0)
st1 = np.where(left, rng.integers(1, 4, len(pairs)), st0)
order = np.lexsort((idb[pairs[:, 1]], idb[pairs[:, 0]]))
bp = idb[pairs][order]
boxb = (0.0, 0.0, n * sp, n * sp)
f = lf.local_fields(snap(idb, xb, rb, bond_pairs=bp, bond_state=st0[order]),
                    snap(idb, xb, rb, boxb, bond_pairs=bp, bond_state=st1[order]), cell=4.0)
m = f["breakage"]
half = m.shape[1] // 2
check("breakage: 10 x 10 cells", m.shape == (10, 10), str(m.shape))
check("breakage: 1 in the left half", np.all(m[:, :half] == 1), str(m[:, :half]))
check("breakage: 0 in the right half", np.all(m[:, half:] == 0), str(m[:, half:]))
check("breakage: counts", f["bonds"] == (int((st0 == 0).sum()), int(left.sum())), str(f["bonds"]))
f = lf.local_fields(snap(idb, xb, rb), snap(idb, xb, rb))
check("breakage: NaN without bonds", np.isnan(f["breakage"]).all())

work = sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="local_fields_")
os.makedirs(work, exist_ok=True)
have_mpl = importlib.util.find_spec("matplotlib") is not None
if have_mpl:
    png = os.path.join(work, "band30.png")
    lf.draw_maps(fields30, png, "synthetic band at 30 deg, 6 d_mean thick, 5 d_mean off the centre")
    check("maps: a PNG", open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n")
else:
    print("skip: maps: no matplotlib")

# The command line on fake snapshots: steps 1000 and 2000 at eps_a = 2 and 5 %, the second an
# affine map of the first, with bonds broken in between.
if lf.bdem_data.h5py is None or not have_mpl:
    print("skip: command line: no h5py or matplotlib")
else:
    run = os.path.join(work, "fake")
    subprocess.run([sys.executable, os.path.join(HERE, "make_fake_snapshots.py"), run], check=True,
                   capture_output=True)
    tool = os.path.join(HERE, "..", "tools", "local_fields.py")
    js, png = os.path.join(work, "fake.json"), os.path.join(work, "fake.png")
    p = subprocess.run([sys.executable, tool, run, "--from", "0.02", "--to", "0.05", "--json", js, "--png", png],
                       capture_output=True, text=True)
    check("cli: exit 0", p.returncode == 0, p.stderr)
    if p.returncode == 0:
        out = json.load(open(js))
        check("cli: strains name the snapshots", (out["from"]["step"], out["to"]["step"]) == (1000, 2000))
        Fk = np.diag([(1 - 0.03) / (1 - 0.01), (1 - 0.05) / (1 - 0.02)])  # make_fake_snapshots' EPS_X, EPS_A
        Hs = [np.array(h) for row in out["H"] for h in row if h is not None]
        check("cli: cells fitted", len(Hs) >= 2, str(len(Hs)))
        check("cli: gradient of the affine map", max(np.abs(h - Fk + np.eye(2)).max() for h in Hs) < 1e-9)
        import h5py
        with h5py.File(os.path.join(run, "snapshots", "snap_0000001000.h5")) as a, \
                h5py.File(os.path.join(run, "snapshots", "snap_0000002000.h5")) as b:
            s0, s1 = a["bonds/state"][()], b["bonds/state"][()]
            b0, b1 = a.attrs["box"], b.attrs["box"]
        area = (b1[2] - b1[0]) * (b1[3] - b1[1]) / ((b0[2] - b0[0]) * (b0[3] - b0[1]))
        check("cli: the walls' eps_v", abs(out["box_strain"]["eps_v"] - (1 - area)) < 1e-12,
              f"{out['box_strain']['eps_v']!r} vs {1 - area!r}")
        check("cli: bonds", (out["bonds_intact_at_from"], out["bonds_broken_since"]) ==
              (int((s0 == 0).sum()), int(((s0 == 0) & (s1 != 0)).sum())), f"{out['bonds_intact_at_from']}, "
              f"{out['bonds_broken_since']}")
        check("cli: a PNG", open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n")
    p = subprocess.run([sys.executable, tool, run, "--from", "1000", "--to", "2000"], capture_output=True, text=True)
    check("cli: steps", p.returncode == 0 and "from step 1000" in p.stdout, p.stdout + p.stderr)
    p = subprocess.run([sys.executable, tool, run, "--from", "1500", "--to", "2000"], capture_output=True, text=True)
    check("cli: an unknown step is a usage error", p.returncode == 2, p.stderr)
    subprocess.run([sys.executable, os.path.join(HERE, "make_fake_snapshots.py"), run + "_nobox", "--no-box",
                    "--no-bonds"], check=True, capture_output=True)
    p = subprocess.run([sys.executable, tool, run + "_nobox", "--from", "0.02", "--to", "2000"], capture_output=True,
                       text=True)
    check("cli: a strain without eps_a is a usage error", p.returncode == 2, p.stderr)
    p = subprocess.run([sys.executable, tool, run + "_nobox", "--from", "snap_0000001000.h5", "--to", "2000"],
                       capture_output=True, text=True)
    check("cli: a file name, no box, no bonds", p.returncode == 0 and "bonds" not in p.stdout, p.stdout + p.stderr)
if len(sys.argv) < 2:
    shutil.rmtree(work, ignore_errors=True)

for f in fails:
    print("FAIL", f)
print("ok" if not fails else f"{len(fails)} failures")
sys.exit(1 if fails else 0)
