"""The study's measures from bdem outputs (docs/figures.md), as pure functions of numpy arrays
and of the tables tools/bdem_data.py reads: the stages of a run, the isotropic branches and the
primary yield of e-log p, the biaxial peak and its running mean, the breakage ratio and rate,
the strength envelope, and the affine fit of a velocity field. Nothing here reads a file, prints
or draws (tests/test_analysis.py checks them on synthetic data).
"""
import math

import numpy as np

from bdem_data import Stage, has_columns

# ----------------------------------------------------------------------------------------------
# Stages of a run.


def bond_strength(rows):
    """R_t (N) of the bond stage (the last one before the first biaxial stage) from stages.csv
    rows (bdem_data.Run.stage_rows), 0 without bonds, None without rows."""
    if not rows:
        return None
    rt = 0.0
    for r in rows:
        if r["kind"] == Stage.BIAXIAL:
            break
        if r["kind"] == Stage.BOND:
            rt = float(r["target"])
    return rt


def extract_biaxial(history, rows, scene_stages):
    """The biaxial stages of a run, from history.csv (a bdem_data.read_csv table), the stages.csv
    rows and the scene's [[stages]]: for each, the history rows of the stage (previous stage's end
    step < step <= this stage's end step) and the start state (the history row at the previous
    stage's end, with zero strains when the stage zeroes them). A last biaxial stage that did not
    finish (no stages.csv row; bdem exit code 4) is included, marked unfinished."""
    if not has_columns(history, "step", "eps_a", "q", "p"):
        return []
    found = []
    prev_end = 0
    seen = set()
    for r in rows:
        st = int(r["stage"])
        if r["kind"] == Stage.BIAXIAL and st not in seen:
            found.append((st, prev_end, int(r["steps"]), True, float(r["target"])))
        seen.add(st)
        prev_end = int(r["steps"])
    last_stage = int(rows[-1]["stage"]) if rows else 0
    if len(scene_stages) > last_stage:
        nxt = scene_stages[last_stage]
        if nxt.get("kind") == Stage.BIAXIAL:
            end = int(history["step"][-1])
            if end > prev_end:
                found.append((last_stage + 1, prev_end, end, False, float(nxt.get("confining", float("nan")))))
    h = history
    out = []
    for st, start, end, finished, confining in found:
        sel = (h["step"] > start) & (h["step"] <= end)
        if not sel.any():
            continue
        zero = True
        if 0 < st <= len(scene_stages):
            zero = bool(scene_stages[st - 1].get("zero_strain", True))
        cols = ["step", "eps_a", "eps_v", "e", "p", "q", "m", "inertial", "sxx", "syy"]
        b = {c: h[c][sel] for c in cols if c in h}
        at = np.nonzero(h["step"] == start)[0]
        s0 = {c: (h[c][at[-1]] if len(at) else np.nan) for c in cols if c in h}
        if zero:
            s0["eps_a"] = 0.0
            if "eps_v" in s0:
                s0["eps_v"] = 0.0
        b.update(stage=st, start_step=start, end_step=end, finished=finished, confining=confining, start=s0)
        out.append(b)
    return out


def with_start(b, col):
    """Stage series of column col with the start state prepended (eps_a = 0 when zeroed)."""
    v0 = b["start"].get(col, np.nan)
    if not np.isfinite(v0):
        return b[col]
    return np.concatenate([[v0], b[col]])


def bonds_formed(history):
    """N_0: intact plus broken bonds after bonding (history.csv), or None."""
    if not has_columns(history, "bonds_intact", "bonds_broken"):
        return None
    n0 = history["bonds_intact"] + history["bonds_broken"]
    return int(n0.max()) if n0.max() > 0 else None


# ----------------------------------------------------------------------------------------------
# Fits and measures.


def running_mean(x, y, w):
    """Mean of y over the rows with |x_j - x_i| <= w/2, for each row i (a centred window in x)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    c = np.concatenate(([0.0], np.cumsum(y)))
    lo = np.searchsorted(x, x - 0.5 * w, side="left")
    hi = np.searchsorted(x, x + 0.5 * w, side="right")
    return (c[hi] - c[lo]) / (hi - lo)


def smoothed_peak(eps, q, p, w):
    """The running means of q and p over an axial-strain window w and the row of the largest mean
    q: (q_mean, p_mean, row). None when w is not positive, with fewer than three rows, or when eps
    is not monotonic."""
    if not w > 0 or len(q) < 3 or not np.all(np.diff(eps) >= 0):
        return None
    qs = running_mean(eps, q, w)
    ps = running_mean(eps, p, w)
    return qs, ps, int(np.argmax(qs))


def friction_angle(sin_phi):
    """The mobilised friction angle (degrees) of q/p = sin(phi), or None outside (-1, 1)."""
    return math.degrees(math.asin(sin_phi)) if -1 < sin_phi < 1 else None


def layer_mean(e, y_bottom, y_top):
    """The height-weighted mean of layer void ratios."""
    h = y_top - y_bottom
    return float(np.sum(e * h) / np.sum(h))


def slope(x, y):
    """Least-squares slope of y against x."""
    if len(x) < 2 or np.ptp(x) == 0:
        return float("nan")
    return float(np.polyfit(x, y, 1)[0])


def envelope_fit(p, q):
    """Least squares q = a + b p; sin(phi) = b, c = a / cos(phi). Returns (c, phi_deg, r2) or None."""
    if len(p) < 2 or np.ptp(p) == 0:
        return None
    b, a = np.polyfit(p, q, 1)
    if not -1.0 < b < 1.0:
        return None
    phi = math.asin(b)
    res = q - (a + b * p)
    sst = float(np.sum((q - q.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / sst if sst > 0 else 1.0
    return a / math.cos(phi), math.degrees(phi), r2


# ----------------------------------------------------------------------------------------------
# Isotropic compression.


def initial_void_ratio(rows):
    """The void ratio at the start of isotropic compression: that of the last stages.csv row before
    the first isotropic row (the consolidated or bonded state), else that of the first row."""
    prev = None
    for r in rows:
        if r["kind"] == Stage.ISOTROPIC:
            return float((prev or r)["e"])
        prev = r
    return float(rows[0]["e"]) if rows else float("nan")


def initial_state(rows):
    """p, e and eps_v at the start of isotropic compression (the stages.csv row before the first
    isotropic row), or None when the run starts with an isotropic row."""
    prev = None
    for r in rows:
        if r["kind"] == Stage.ISOTROPIC:
            return None if prev is None else {k: float(prev[k]) for k in ("p", "e", "eps_v")}
        prev = r
    return None


def isotropic_points(rows):
    """Isotropic rows of stages.csv in order, split into branches by the direction of the target:
    the first rising run is 'loading', then 'unloading', 'reloading', 'unloading 2', ...
    Each branch includes the turning point it starts from, so the curves join.
    Returns (columns, [(branch name, row indices)]), or (None, []) without isotropic rows."""
    rows = [r for r in rows if r["kind"] == Stage.ISOTROPIC]
    if not rows:
        return None, []
    keys = ["target", "p", "e", "eps_v", "C", "Cb", "m"]
    pts = {k: np.array([float(r[k]) for r in rows]) for k in keys}
    t = pts["target"]
    n = len(t)
    branches = []  # (name, index array)
    if n == 1:
        return pts, [("loading", np.array([0]))]
    counts = {"loading": 0, "unloading": 0}
    start = 0
    cur = None
    for i in range(n - 1):
        d = "loading" if t[i + 1] >= t[i] else "unloading"
        if cur is None:
            cur = d
        elif d != cur:
            branches.append((cur, start, i))
            start, cur = i, d
    branches.append((cur, start, n - 1))
    named = []
    for kind, a, z in branches:
        counts[kind] += 1
        k = counts[kind]
        if kind == "loading":
            name = "loading" if k == 1 else ("reloading" if k == 2 else f"reloading {k - 1}")
        else:
            name = "unloading" if k == 1 else f"unloading {k}"
        named.append((name, np.arange(a, z + 1)))
    return pts, named


def bilinear_yield(p, e):
    """Primary yield from the loading branch: a continuous two-segment line in
    x = log10(p), e = a + b1 min(x - x0, 0) + b2 max(x - x0, 0), fitted by least squares for
    each hinge x0 on a fine grid between the second and the second-to-last point (so each
    segment rests on at least two points); the x0 with the least residual is the yield point.
    Returns dict(p_y, e_y, b1, b2, r2) or None (fewer than 4 points, or the curve does not
    steepen at the hinge)."""
    x = np.log10(p)
    n = len(x)
    if n < 4 or np.any(np.diff(x) <= 0):
        return None
    best = None
    grid = np.unique(np.concatenate([np.linspace(x[1], x[-2], 2001), x[1:-1]]))
    for x0 in grid:
        A = np.column_stack([np.ones(n), np.minimum(x - x0, 0.0), np.maximum(x - x0, 0.0)])
        coef, *_ = np.linalg.lstsq(A, e, rcond=None)
        sse = float(np.sum((A @ coef - e) ** 2))
        if best is None or sse < best[0]:
            best = (sse, x0, coef)
    sse, x0, (a, b1, b2) = best
    if not b2 < b1:  # e falls faster after the hinge than before, or it is no yield
        return None
    sst = float(np.sum((e - e.mean()) ** 2))
    return {"p_y": 10.0**x0, "e_y": a, "b1": b1, "b2": b2, "r2": 1.0 - sse / sst if sst > 0 else 1.0}


def collapse_before_first(s0, p, e, y):
    """A specimen that yields before the first isotropic stage has no initial straight part: its
    first step, from the state the compression starts from (s0 = initial_state: p0, e0) to the
    first stage, is steeper in e-log p than the curve after the fitted knee y (bilinear_yield; or
    than the whole loading branch p, e when there is no knee). Its primary yield stress is then
    only bounded, p_y <= p[0]. Returns (bound, first, after): bound = dict(p_y, e_y, bound=True,
    p0, e0) and the slopes de/dlog10(p) of the first step and after it; or None when the first
    step is not the steeper one."""
    if s0 is None or not (0 < s0["p"] < p[0]):
        return None
    first = (e[0] - s0["e"]) / (math.log10(p[0]) - math.log10(s0["p"]))
    after = y["b2"] if y else slope(np.log10(p), e)
    if not (first < after and first < 0):
        return None
    return {"p_y": float(p[0]), "e_y": float(e[0]), "bound": True, "p0": s0["p"], "e0": s0["e"]}, first, after


def unloading_reversibility(pts, branches):
    """For each unloading branch of isotropic_points (at least two states, its lowest p within the
    loading branch's range): the irreversible change of e, loading-curve e (interpolated in log p)
    minus the e reached on unloading, at the unloading's lowest p. Returns a list of dicts (name,
    p_top, p_bottom, e_loading, e_unloaded, de, fraction: |de| over the e recovered on unloading,
    NaN if none was)."""
    _, lidx = branches[0]
    lp, le = np.log10(pts["p"][lidx]), pts["e"][lidx]
    out = []
    for name, idx in branches[1:]:
        if not name.startswith("unloading") or len(idx) < 2:
            continue
        ptop, pbot = pts["p"][idx[0]], pts["p"][idx[-1]]
        xb = math.log10(pbot)
        if not lp[0] <= xb <= lp[-1]:
            continue
        eb_load = float(np.interp(xb, lp, le))
        de = eb_load - pts["e"][idx[-1]]
        swing = pts["e"][idx[-1]] - pts["e"][idx[0]]
        frac = abs(de) / swing if swing > 0 else float("nan")
        out.append({"name": name, "p_top": ptop, "p_bottom": pbot, "e_loading": eb_load,
                    "e_unloaded": pts["e"][idx[-1]], "de": de, "fraction": frac})
    return out


# ----------------------------------------------------------------------------------------------
# Bond breakage.


def breakage_curve(b, step, n0, breakage):
    """m of a biaxial stage b (extract_biaxial) resampled at eps_a = 0, step, 2 step, ... up to the
    stage's last strain, and the forward rate r_m,i = (m_{i+1} - m_i) / (eps_{i+1} - eps_i). m
    comes from breakage.csv (a bdem_data.read_csv table; each failed bond counted at its own
    eps_a: exact, whatever output.every) when the stage's events agree with history.csv's count
    and n0 = bonds_formed gives the bonds formed, else from history.csv's m interpolated linearly
    in eps_a. Returns (grid, m, rate, source) or None (no m, or a stage shorter than step)."""
    eps = with_start(b, "eps_a")
    m_hist = with_start(b, "m") if "m" in b else None
    if m_hist is None or len(eps) < 2:
        return None
    order = np.argsort(eps, kind="stable")
    eps_s, m_s = eps[order], m_hist[order]
    top = eps_s[-1]
    k = int(math.floor(top / step + 1e-9))
    if k < 1:
        return None
    grid = step * np.arange(k + 1)
    source = "history.csv (linear in eps_a between output rows)"
    m = np.interp(grid, eps_s, m_s)
    if n0 and has_columns(breakage, "step", "eps_a"):
        sel = (breakage["step"] > b["start_step"]) & (breakage["step"] <= b["end_step"])
        ev = np.sort(breakage["eps_a"][sel])
        m0 = b["start"].get("m", np.nan)
        if np.isfinite(m0) and abs(m0 + len(ev) / n0 - m_hist[-1]) < 0.5 / n0:
            m = m0 + np.searchsorted(ev, grid, side="right") / n0
            source = "breakage.csv (event strains)"
    rate = np.diff(m) / np.diff(grid)
    return grid, m, rate, source


# ----------------------------------------------------------------------------------------------
# Snapshots.


def choose_snapshots(meta, strains):
    """The snapshots to draw, from bdem_data.snapshot_meta of each: all of them (strains None, or a
    snapshot without eps_a), else for each strain the one nearest to it in eps_a, among the
    snapshots of biaxial stages if there are any. Returns [(meta, [strains it is nearest to])] in
    step order, each snapshot once."""
    if strains is None or any(m["eps_a"] is None for m in meta):
        return [(m, []) for m in sorted(meta, key=lambda m: m["step"])]
    pool = [m for m in meta if Stage.BIAXIAL in m["stage"].lower()] or meta
    chosen = {}
    for target in strains:
        best = min(pool, key=lambda m: (abs(m["eps_a"] - target), m["step"]))
        chosen.setdefault(best["step"], (best, []))[1].append(target)
    return [chosen[k] for k in sorted(chosen)]


def rms_speed(v):
    """Root mean square of |v| over the rows of v."""
    return float(np.sqrt(np.mean(np.sum(v**2, axis=1)))) if len(v) else 0.0


def affine_fit(x, v):
    """Least-squares affine velocity field v = a + L x over the particles. Returns (a, L) with
    L[i, j] = dv_i/dx_j, or None with fewer than three particles not on one line."""
    A = np.column_stack([np.ones(len(x)), x])
    if len(x) < 3 or np.linalg.matrix_rank(A) < 3:
        return None
    coef, *_ = np.linalg.lstsq(A, v, rcond=None)
    return coef[0], coef[1:].T
