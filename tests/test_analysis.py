#!/usr/bin/python3
"""tools/analysis.py on synthetic data with known answers: a bilinear e-log p curve with a known
knee, envelope points on a known Coulomb line, load-unload-reload branches, breakage events at
known strains, an exactly affine velocity field, the biaxial rows of a made-up run, and the other
measures the figures print. Exits non-zero on a mismatch."""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
import analysis  # noqa: E402

fails = []


def check(what, ok, detail=""):
    if not ok:
        fails.append(f"{what}{': ' + detail if detail else ''}")


def close(what, got, want, rel=1e-12, abs_=0.0):
    check(what, got is not None and abs(got - want) <= max(rel * abs(want), abs_), f"{got!r}, expected {want!r}")


def stage_row(stage, kind, steps, **cols):
    return dict(stage=float(stage), kind=kind, steps=float(steps), **cols)


# Bilinear e-log p: slopes -0.02 then -0.15 per decade, the knee at the fourth of eight pressures.
p = 25e3 * 2.0 ** np.arange(8)
x = np.log10(p)
x0, e0, b1, b2 = x[3], 0.30, -0.02, -0.15
e = e0 + b1 * np.minimum(x - x0, 0) + b2 * np.maximum(x - x0, 0)
y = analysis.bilinear_yield(p, e)
check("bilinear knee found", y is not None)
if y:
    close("bilinear p_y", y["p_y"], p[3], rel=1e-9)
    close("bilinear e_y", y["e_y"], e0, abs_=1e-12)
    close("bilinear slope before", y["b1"], b1, abs_=1e-10)
    close("bilinear slope after", y["b2"], b2, abs_=1e-10)
    close("bilinear R^2", y["r2"], 1.0, abs_=1e-12)
# A knee between two pressures is found within one step of the hinge grid.
xk = x[4] + 0.37 * (x[5] - x[4])
e = e0 + b1 * np.minimum(x - xk, 0) + b2 * np.maximum(x - xk, 0)
y = analysis.bilinear_yield(p, e)
spacing = (x[-2] - x[1]) / 2000
check("bilinear knee between points", y is not None and abs(math.log10(y["p_y"]) - xk) <= spacing,
      f"{y and math.log10(y['p_y'])!r}, expected {xk!r} within {spacing:.3g}")
# A curve that flattens has no yield; nor have three points, or pressures that do not rise.
check("bilinear: flattening curve", analysis.bilinear_yield(p, e0 - 0.15 * np.minimum(x - x0, 0)) is None)
check("bilinear: three points", analysis.bilinear_yield(p[:3], e[:3]) is None)
check("bilinear: falling p", analysis.bilinear_yield(p[::-1], e) is None)

# A specimen that collapses in its first step: the yield stress is bounded by the first state's p.
s0 = {"p": 12.5e3, "e": 0.40, "eps_v": 0.0}
pc = p[:5]
ec = 0.30 - 0.02 * np.log10(pc / pc[0])  # mild after the first state, steep (-0.33 per decade) before
c = analysis.collapse_before_first(s0, pc, ec, None)
check("collapse before the first stage found", c is not None)
if c:
    bound, first, after = c
    check("collapse bound", bound == {"p_y": pc[0], "e_y": 0.30, "bound": True, "p0": 12.5e3, "e0": 0.40}, str(bound))
    close("collapse first slope", first, (0.30 - 0.40) / math.log10(pc[0] / 12.5e3))
    close("collapse slope after", after, -0.02, rel=1e-9)
check("no collapse from a first step milder than the curve",
      analysis.collapse_before_first({"p": 12.5e3, "e": 0.30 + 0.01 * math.log10(2), "eps_v": 0}, pc, ec, None) is None)

# Strength envelope: points on q = c cos(phi) + p sin(phi), c = 50 kPa, phi = 30 degrees.
pe = np.array([50e3, 100e3, 200e3, 400e3])
qe = 50e3 * math.cos(math.radians(30)) + 0.5 * pe
f = analysis.envelope_fit(pe, qe)
check("envelope fitted", f is not None)
if f:
    close("envelope cohesion", f[0], 50e3, rel=1e-9)
    close("envelope friction angle", f[1], 30.0, rel=1e-9)
    close("envelope R^2", f[2], 1.0, abs_=1e-12)
f = analysis.envelope_fit(pe[:2], qe[:2])
check("envelope through two points", f is not None and abs(f[1] - 30.0) < 1e-9 and abs(f[0] - 50e3) < 1e-6)
check("envelope: slope above 1", analysis.envelope_fit(pe, 2 * pe) is None)
check("envelope: one pressure", analysis.envelope_fit(np.full(3, 1e5), qe[:3]) is None)
close("friction angle of q/p = 0.5", analysis.friction_angle(0.5), 30.0)
check("no friction angle for q/p >= 1 or NaN",
      analysis.friction_angle(1.0) is None and analysis.friction_angle(float("nan")) is None)

# Load, unload, reload: targets 25, 50, 100, 50, 25, 50, 100, 200 kPa.
targets = [25e3, 50e3, 100e3, 50e3, 25e3, 50e3, 100e3, 200e3]
le = {25e3: 0.300, 50e3: 0.295, 100e3: 0.290, 200e3: 0.270}
es = [le[t] for t in targets[:3]] + [0.2905, 0.291] + [0.2907, 0.2902, 0.270]
rows = [stage_row(1, "consolidate", 100, target=12.5e3, p=12.5e3, e=0.31, eps_v=0.0, C=3.0, Cb=0.0, m=0.0),
        stage_row(2, "bond", 100, target=5e3, p=12.5e3, e=0.31, eps_v=0.0, C=3.0, Cb=2.5, m=0.0)]
for k, (t, ei) in enumerate(zip(targets, es)):
    rows.append(stage_row(3, "isotropic", 200 + 100 * k, target=t, p=t, e=ei, eps_v=0.001 * k, C=3.5, Cb=2.5, m=0.0))
pts, br = analysis.isotropic_points(rows)
names = [(n, list(i)) for n, i in br]
check("isotropic branches", names == [("loading", [0, 1, 2]), ("unloading", [2, 3, 4]), ("reloading", [4, 5, 6, 7])],
      str(names))
close("initial void ratio", analysis.initial_void_ratio(rows), 0.31)
check("initial state", analysis.initial_state(rows) == {"p": 12.5e3, "e": 0.31, "eps_v": 0.0})
check("no initial state before a first isotropic row", analysis.initial_state(rows[2:]) is None)
check("no isotropic rows", analysis.isotropic_points(rows[:2]) == (None, []))
rev = analysis.unloading_reversibility(pts, br)
check("one unloading branch", len(rev) == 1, str(rev))
if rev:
    u = rev[0]
    close("irreversible change of e", u["de"], 0.300 - 0.291, abs_=1e-15)
    close("fraction of e recovered", u["fraction"], (0.300 - 0.291) / (0.291 - 0.290), rel=1e-9)
    check("unloading from 100 to 25 kPa", (u["p_top"], u["p_bottom"]) == (100e3, 25e3))
close("bond strength", analysis.bond_strength(rows), 5e3)
check("no stages.csv, no bond strength", analysis.bond_strength([]) is None)
check("bond strength is the last bond stage before the biaxial one",
      analysis.bond_strength(rows + [stage_row(4, "biaxial", 1000, target=1e5), stage_row(5, "bond", 1000, target=9e3)])
      == 5e3)

# A made-up run: consolidation to step 100, bonding, isotropic to 200, biaxial to 300; history
# every 50 steps.
steps = np.arange(0, 301, 50, dtype=float)
history = {"step": steps, "eps_a": steps * 1e-5, "eps_v": steps * 2e-6, "q": steps * 10.0, "p": 1e5 + steps,
           "m": np.where(steps > 200, (steps - 200) / 1000, 0.0), "_n": len(steps)}
run_rows = [stage_row(1, "consolidate", 100, target=1e5), stage_row(2, "bond", 100, target=5e3),
            stage_row(3, "isotropic", 200, target=1e5), stage_row(4, "biaxial", 300, target=1e5)]
scene_stages = [{"kind": "consolidate"}, {"kind": "bond"}, {"kind": "isotropic"}, {"kind": "biaxial", "confining": 1e5}]
bx = analysis.extract_biaxial(history, run_rows, scene_stages)
check("one biaxial stage", len(bx) == 1, str(len(bx)))
if bx:
    b = bx[0]
    check("biaxial rows after the isotropic end", list(b["step"]) == [250.0, 300.0], str(b["step"]))
    check("biaxial start", (b["stage"], b["start_step"], b["end_step"], b["finished"]) == (4, 200, 300, True))
    check("biaxial start state, strains zeroed", b["start"]["eps_a"] == 0.0 and b["start"]["eps_v"] == 0.0
          and b["start"]["q"] == 2000.0, str(b["start"]))
    check("with_start prepends the start state", list(analysis.with_start(b, "q")) == [2000.0, 2500.0, 3000.0])
bx = analysis.extract_biaxial(history, run_rows[:3], scene_stages)
check("an unfinished biaxial stage", len(bx) == 1 and not bx[0]["finished"] and bx[0]["confining"] == 1e5
      and list(bx[0]["step"]) == [250.0, 300.0])
scene_stages[3]["zero_strain"] = False
bx = analysis.extract_biaxial(history, run_rows, scene_stages)
check("strains not zeroed", bx and bx[0]["start"]["eps_a"] == 200 * 1e-5)
check("no history, no biaxial stage", analysis.extract_biaxial(None, run_rows, scene_stages) == [])

# Breakage: 100 bonds, failures at known strains; m resampled every 0.2 % of axial strain, a
# failure at a grid strain counted at it.
eps = np.linspace(0.0005, 0.01, 20)
events = np.array([0.0015, 0.0035, 0.004, 0.0071])  # one on a grid strain: counted there
m_hist = np.searchsorted(events, eps, side="right") / 100
b = {"eps_a": eps, "m": m_hist, "start_step": 0, "end_step": 20, "start": {"eps_a": 0.0, "m": 0.0}}
breakage = {"step": np.array([3.0, 7.0, 7.0, 14.0]), "eps_a": events, "_n": 4}
grid, m, rate, source = analysis.breakage_curve(b, 0.002, 100, breakage)
check("breakage grid", np.allclose(grid, [0, 0.002, 0.004, 0.006, 0.008, 0.010], rtol=0, atol=1e-15), str(grid))
check("breakage from the events", source.startswith("breakage.csv") and list(m) == [0, 0.01, 0.03, 0.03, 0.04, 0.04],
      f"{source}: {m}")
check("breakage rate", np.allclose(rate, [5.0, 10.0, 0.0, 5.0, 0.0], rtol=1e-12), str(rate))
grid, m, rate, source = analysis.breakage_curve(b, 0.002, 200, breakage)  # events disagree with m
check("breakage from history.csv when the events disagree",
      source.startswith("history.csv") and np.allclose(m, np.interp(grid, np.r_[0, eps], np.r_[0, m_hist])))
check("a stage shorter than the step", analysis.breakage_curve(b, 0.02, 100, breakage) is None)
check("bonds formed", analysis.bonds_formed({"bonds_intact": np.array([0, 90, 80.0]),
                                             "bonds_broken": np.array([0, 10, 20.0]), "_n": 3}) == 100)
check("no bonds formed", analysis.bonds_formed({"bonds_intact": np.zeros(3), "bonds_broken": np.zeros(3), "_n": 3})
      is None)

# Running mean: a linear q is its own centred mean away from the ends; the peak of a tent. (Strains
# and window are binary fractions, so that each window holds exactly 11 rows.)
xs = np.arange(101) * 2.0**-10
rm = analysis.running_mean(xs, 3 * xs + 1, 10 * 2.0**-10)
check("running mean of a line", np.allclose(rm[5:-5], 3 * xs[5:-5] + 1, rtol=1e-12), str(rm[:8]))
tent = 1e5 - 1e6 * np.abs(xs - xs[40])
qs, ps, j = analysis.smoothed_peak(xs, tent, np.full_like(xs, 2e5), 10 * 2.0**-10)
check("running-mean peak of a tent", j == 40 and abs(ps[j] - 2e5) < 1e-9, f"row {j}")
check("no running mean for a window of 0", analysis.smoothed_peak(xs, tent, tent, 0) is None)
check("no running mean when eps falls", analysis.smoothed_peak(xs[::-1], tent, tent, 0.01) is None)
close("height-weighted layer mean", analysis.layer_mean(np.array([0.2, 0.3]), np.array([0.0, 1.0]),
                                                        np.array([1.0, 4.0])), 0.275)
close("least-squares slope", analysis.slope(np.array([0.0, 1.0, 2.0]), np.array([1.0, 3.0, 5.0])), 2.0)

# Affine velocity field v = a + L x, recovered exactly; collinear disks have none.
rng = np.random.default_rng(3)
xp = rng.uniform(0, 0.1, size=(50, 2))
a0, L0 = np.array([1e-3, -2e-3]), np.array([[0.01, 0.02], [-0.03, 0.005]])
v = a0 + xp @ L0.T
fit = analysis.affine_fit(xp, v)
check("affine fit", fit is not None and np.allclose(fit[0], a0, rtol=0, atol=1e-15)
      and np.allclose(fit[1], L0, rtol=0, atol=1e-13), str(fit))
check("nothing left after the affine fit", fit is not None and analysis.rms_speed(v - (fit[0] + xp @ fit[1].T)) < 1e-15)
check("no affine fit on a line", analysis.affine_fit(np.column_stack([xs, 2 * xs]), np.zeros((len(xs), 2))) is None)
close("rms speed", analysis.rms_speed(np.array([[3.0, 4.0], [0.0, 0.0]])), math.sqrt(12.5))

# Snapshots nearest to the strains, among the biaxial stage's.
meta = [{"step": 100, "eps_a": 0.0, "stage": "isotropic"}, {"step": 200, "eps_a": 0.021, "stage": "biaxial"},
        {"step": 300, "eps_a": 0.048, "stage": "biaxial"}, {"step": 400, "eps_a": 0.09, "stage": "biaxial"}]
got = [(m["step"], t) for m, t in analysis.choose_snapshots(meta, [0.0, 0.02, 0.05, 0.16])]
check("snapshots nearest to the strains", got == [(200, [0.0, 0.02]), (300, [0.05]), (400, [0.16])], str(got))
got = [(m["step"], t) for m, t in analysis.choose_snapshots(meta[:1] + [dict(meta[1], eps_a=None)], [0.02])]
check("every snapshot when one has no eps_a", got == [(100, []), (200, [])], str(got))

for f in fails:
    print("FAIL", f)
print("ok" if not fails else f"{len(fails)} failures")
sys.exit(1 if fails else 0)
