"""Figures 1 and 2: isotropic compression (stages.csv isotropic rows): e - log p with the primary
yield, C and C_b, and m against p; yield stress and bulk modulus against the initial void ratio."""
import math

import numpy as np

import analysis
from plots.common import BRANCH_STYLE, kpa, plt
from matplotlib.lines import Line2D


def draw(figs):
    data = []
    for run in figs.runs:
        pts, br = analysis.isotropic_points(run.stage_rows())
        if pts is not None:
            data.append((run, pts, br))
    if not data:
        figs.rep.skip("isotropic compression (e-log p, C, C_b, m against p)", "no isotropic rows in stages.csv")
        return
    if max(len(pts["p"]) for _, pts, _ in data) < 2:
        figs.rep.skip("isotropic compression (e-log p, C, C_b, m against p)",
                      "one isotropic state only (a single pressure)")
        return
    figs.rep.out("== isotropic compression")
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    fig2, (a1, a2) = plt.subplots(2, 1, figsize=(6.5, 6.5), sharex=True)
    fig3, a3 = plt.subplots(figsize=(6.5, 4.2))
    fit_labelled = False
    bulk = {}  # run tag -> bulk modulus before yield, Pa
    yields = []  # (run, e0, fit or None)
    for run, pts, br in data:
        col = figs.colors[run.tag]
        _table(figs, run, pts, br)
        y = _yield(figs, run, pts, br, bulk)
        yields.append((run, analysis.initial_void_ratio(run.stage_rows()), y))
        for bi, (name, idx) in enumerate(br):
            ls, mk = BRANCH_STYLE[name.split()[0]]
            if figs.multi:
                lab = run.label if bi == 0 else None
                rel = "<=" if y and y.get("bound") else "="
                elab = lab + (f", p_y {rel} {y['p_y'] / 1e3:.4g} kPa" if y and lab else "") if lab else None
            else:
                lab = elab = name
            x = pts["p"][idx] / 1e3
            ax.semilogx(x, pts["e"][idx], ls=ls, marker=mk, ms=4, color=col, label=elab)
            a1.semilogx(x, pts["C"][idx], ls=ls, marker=mk, ms=4, color=col, label=lab)
            a2.semilogx(x, pts["Cb"][idx], ls=ls, marker=mk, ms=4, color=col, label=lab)
            a3.semilogx(x, pts["m"][idx], ls=ls, marker=mk, ms=4, color=col, label=lab)
        if y and y.get("bound"):  # yielded before the first stage: the step from the start, and p_y <= p[0]
            ax.semilogx([y["p0"] / 1e3, y["p_y"] / 1e3], [y["e0"], y["e_y"]], ls=":", marker="s", ms=4,
                        color=col, label=None if figs.multi else "from the consolidated state")
            ax.plot([y["p_y"] / 1e3], [y["e_y"]], marker="v", ms=10, color=col, mec="k", ls="none", zorder=5,
                    label=None if figs.multi else f"yield before this stage, p_y <= {y['p_y'] / 1e3:.4g} kPa")
        elif y:
            ax.plot([y["p_y"] / 1e3], [y["e_y"]], marker="*", ms=14, color=col, mec="k", ls="none", zorder=5,
                    label=None if figs.multi else f"primary yield p_y = {y['p_y'] / 1e3:.4g} kPa")
            xs = np.log10(pts["p"][br[0][1]])
            x0 = math.log10(y["p_y"])
            xx = np.linspace(xs[0], xs[-1], 100)
            ee = y["e_y"] + y["b1"] * np.minimum(xx - x0, 0) + y["b2"] * np.maximum(xx - x0, 0)
            ax.semilogx(10**xx / 1e3, ee, color="0.3", lw=0.8, ls="-.", zorder=1,
                        label=None if fit_labelled else "bilinear fit (★ yield)")
            fit_labelled = True
    ax.set_xlabel("mean stress p (kPa, log scale)")
    ax.set_ylabel("planar void ratio e (–)")
    ax.set_title("Isotropic compression: e – log p")
    a1.set_ylabel("coordination number C (–)")
    a2.set_ylabel("bonded coordination C_b (–)")
    a2.set_xlabel("mean stress p (kPa, log scale)")
    a1.set_title("Isotropic compression: C and C_b against p")
    a3.set_xlabel("mean stress p (kPa, log scale)")
    a3.set_ylabel("bond breakage ratio m (–)")
    a3.set_title("Isotropic compression: breakage ratio m against p")
    locs = {ax: ("upper right", "lower left"), a1: ("upper left", "lower right"), a2: ("best", None),
            a3: ("upper left", "center left")}
    for a in (ax, a1, a2, a3):
        a.grid(alpha=0.3, which="both")
        leg = a.legend(fontsize=7, loc=locs[a][0] if figs.multi else "best")
        if figs.multi and a is not a2:  # colours name the runs; a second legend the branches
            a.add_artist(leg)
            names = []
            for _, _, br in data:
                names += [n for n, _ in br if n not in names]
            hs = [Line2D([], [], color="k", ls=BRANCH_STYLE[n.split()[0]][0], marker=BRANCH_STYLE[n.split()[0]][1],
                         ms=4, label=n) for n in names]
            a.legend(handles=hs, fontsize=7, loc=locs[a][1])
    figs.save(fig, "isotropic_e_logp.png")
    figs.save(fig2, "isotropic_coordination.png")
    figs.save(fig3, "isotropic_breakage_ratio.png")
    _yield_against_e0(figs, yields, bulk)


def _yield_against_e0(figs, yields, bulk):
    """Primary yield stress, its increase over the unbonded specimen of the same target void
    ratio, and the bulk modulus before yield, against the initial void ratio, one line per R_t."""
    rep = figs.rep
    if len({round(e0, 3) for _, e0, _ in yields}) < 2:
        rep.skip("yield stress and bulk modulus against initial void ratio",
                 "isotropic runs of one initial void ratio only")
        return
    rep.out("== yield stress and bulk modulus against initial void ratio")
    groups = {}
    for run, e0, y in yields:
        rt = (run.rt or 0.0) / run.thickness
        groups.setdefault(rt, []).append((e0, y["p_y"] if y else float("nan"), bulk.get(run.tag, float("nan")),
                                          run.e0, bool(y and y.get("bound"))))
    # Unbonded p_y per target; an upper bound (yield before the first stage) makes the increment a lower bound.
    unbonded = {x[3]: (x[1], x[4]) for x in groups.get(0.0, [])}
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(6.0, 9.0), sharex=True)
    for k, rt in enumerate(sorted(groups)):
        pts = sorted(groups[rt])
        e0 = np.array([x[0] for x in pts])
        py = np.array([x[1] for x in pts])
        K = np.array([x[2] for x in pts])
        ub = [unbonded.get(x[3], (float("nan"), False)) for x in pts]
        # Both only bounded (each yielded before the first stage): no increment to report.
        inc = np.array([float("nan") if x[4] and u[1] else x[1] - u[0] for x, u in zip(pts, ub)])
        bound = np.array([x[4] for x in pts])
        lab = f"R_t = {rt / 1e3:.4g} kN/m"
        col = f"C{k}"
        a1.plot(e0, py / 1e3, "-", color=col)
        a1.plot(e0[~bound], py[~bound] / 1e3, "o", color=col, label=lab)
        if bound.any():
            a1.plot(e0[bound], py[bound] / 1e3, "v", mfc="none", color=col,
                    label=f"{lab}: yield before the first stage (upper bound)")
        if rt > 0:
            lower = np.array([u[1] for u in ub])
            a2.plot(e0, inc / 1e3, "-", color=col)
            a2.plot(e0[~lower], inc[~lower] / 1e3, "o", color=col, label=lab)
            if lower.any():
                a2.plot(e0[lower], inc[lower] / 1e3, "^", mfc="none", color=col,
                        label=f"{lab}: lower bound (unbonded yield bounded)")
        a3.plot(e0, K / 1e6, "o-", color=col, label=lab)
        for x, u, d in zip(pts, ub, inc):
            rep.out(f"  {lab}: e0 = {x[0]:.4f} (target {x[3]}), p_y {'<=' if x[4] else '='} {kpa(x[1])}, "
                    f"p_y - p_y(R_t = 0) {'>=' if u[1] and not x[4] else '='} {kpa(d)}, "
                    f"K = {x[2] / 1e6:.5g} MPa")
    a1.set_yscale("log")
    a1.set_ylabel("primary yield stress p_y (kPa)")
    a2.set_ylabel("p_y − p_y(unbonded) (kPa)")
    a3.set_yscale("log")
    a3.set_ylabel("bulk modulus before yield K (MPa)")
    a3.set_xlabel("initial void ratio e0 (after consolidation, –)")
    a1.set_title("Isotropic yield and stiffness against initial void ratio")
    for a in (a1, a2, a3):
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=7)
    figs.save(fig, "isotropic_yield_e0.png")


def _table(figs, run, pts, br):
    rep = figs.rep
    rep.out(f"[{run.tag}] {len(pts['p'])} isotropic states; branches: "
            + ", ".join(f"{n} ({len(i)} pts)" for n, i in br))
    rep.out(f"[{run.tag}]   {'target':>10} {'p (kPa)':>10} {'e':>8} {'eps_v (%)':>9} "
            f"{'C':>6} {'C_b':>6} {'m':>7}")
    for i in range(len(pts["p"])):
        rep.out(f"[{run.tag}]   {pts['target'][i] / 1e3:10.5g} {pts['p'][i] / 1e3:10.5g} "
                f"{pts['e'][i]:8.5f} {100 * pts['eps_v'][i]:9.4f} {pts['C'][i]:6.3f} "
                f"{pts['Cb'][i]:6.3f} {pts['m'][i]:7.4f}")


def _yield(figs, run, pts, br, bulk):
    """Prints the primary yield stress, the first breakage and K (also into bulk[run.tag]);
    returns the fit or None."""
    rep = figs.rep
    name, idx = br[0]
    if name != "loading":
        rep.note(f"[{run.tag}] isotropic: first branch is not a loading branch; no yield point")
        return None
    p, e, ev, m = pts["p"][idx], pts["e"][idx], pts["eps_v"][idx], pts["m"][idx]
    y = analysis.bilinear_yield(p, e)
    y = _collapse_before_first(figs, run, p, e, y)
    if y is not None and y.get("bound"):
        pre = np.zeros(len(p), dtype=bool)
        what = None
    elif y is None:
        why = "fewer than 4 loading points" if len(p) < 4 else "the e-log p curve does not steepen"
        rep.note(f"[{run.tag}] isotropic: no yield point ({why})")
        pre = np.ones(len(p), dtype=bool)
        what = "all loading points, no yield found"
    else:
        ratio = y["b2"] / y["b1"] if y["b1"] != 0 else float("inf")
        rep.out(f"[{run.tag}] primary yield stress p_y = {kpa(y['p_y'])} ({y['p_y']!r} Pa), e_y = "
                f"{y['e_y']:.5f}; slopes de/dlog10(p) before {y['b1']:.5g}, after {y['b2']:.5g} "
                f"(ratio {ratio:.3g}); bilinear fit R^2 = {y['r2']:.5f}")
        if ratio < 2.0:
            rep.note(f"[{run.tag}] weak knee (slope ratio < 2): the yield point is poorly defined")
        pre = p <= y["p_y"] * (1 + 1e-12)
        what = "loading points with p <= p_y"
        if pre.sum() < 2:
            pre = np.zeros(len(p), dtype=bool)
            pre[:2] = True
            what = "first two loading points (fewer than two below p_y)"
    broke = np.nonzero(m > 0)[0]
    if len(broke):
        k = int(broke[0])
        since = f" (none at {kpa(p[k - 1])})" if k > 0 else " (already at the first state)"
        rep.out(f"[{run.tag}] first bond breakage in loading: m = {m[k]:.4g} at p = {kpa(p[k])}{since}")
    elif np.max(pts["m"]) == 0:
        rep.out(f"[{run.tag}] no bond breaks in isotropic compression")
    else:
        rep.out(f"[{run.tag}] no bond breaks on the loading branch (m = {pts['m'][-1]:.4g} at the end)")
    _reversibility(figs, run, pts, br)
    if len(p) < 2:
        rep.note(f"[{run.tag}] isotropic: one loading state only; no bulk modulus")
        return y
    if what is None:
        rep.out(f"[{run.tag}] bulk modulus before yield: not measured (no loading state before the yield)")
        bulk[run.tag] = float("nan")
        return y
    K = analysis.slope(ev[pre], p[pre])
    rep.out(f"[{run.tag}] bulk modulus before yield K = dp/d eps_v = {K / 1e6:.6g} MPa "
            f"(least squares over {pre.sum()} {what})")
    bulk[run.tag] = K
    return y


def _collapse_before_first(figs, run, p, e, y):
    """The yield bound of a specimen that yields before the first isotropic stage
    (analysis.collapse_before_first), printed with the knee fitted to the states after it as a
    second one; else y unchanged."""
    c = analysis.collapse_before_first(analysis.initial_state(run.stage_rows()), p, e, y)
    if c is None:
        return y
    bound, first, after = c
    if y:
        figs.rep.out(f"[{run.tag}] knee of e-log p after the first stage: p = {kpa(y['p_y'])}, slopes "
                     f"{y['b1']:.5g} / {y['b2']:.5g} (a second knee: the specimen had yielded before)")
    figs.rep.out(f"[{run.tag}] primary yield stress p_y = {kpa(p[0])} at most: yield before the first isotropic "
                 f"stage (e {bound['e0']:.5f} -> {e[0]:.5f} from p = {kpa(bound['p0'])} to {kpa(p[0])}, slope "
                 f"de/dlog10(p) {first:.5g}, steeper than {after:.5g} after it)")
    return bound


def _reversibility(figs, run, pts, br):
    """For each unloading branch, the irreversible change of e (analysis.unloading_reversibility).
    A cycle that comes back onto the loading curve shows the compression up to its top was
    elastic, so a knee of e-log p below that top is contact compliance, not yield of the fabric."""
    for u in analysis.unloading_reversibility(pts, br):
        ptop, frac = u["p_top"], u["fraction"]
        figs.rep.out(f"[{run.tag}] {u['name']} {kpa(ptop)} -> {kpa(u['p_bottom'])}: irreversible change of e = "
                     f"{u['de']:.5g} (loading e {u['e_loading']:.5f}, unloaded e {u['e_unloaded']:.5f}; "
                     f"{100 * frac:.3g} % of the e recovered on unloading)")
        if frac < 0.02:
            figs.rep.note(f"[{run.tag}] the cycle to {kpa(ptop)} is nearly reversible: the compression up to "
                          f"it was elastic (contact compliance), so a knee of e-log p below it is not a yield "
                          f"of the fabric")
