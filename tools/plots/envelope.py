"""Figure 5: the strength envelopes q = c cos(phi) + p sin(phi) of the biaxial runs: peak,
last-strain and running-mean peak states, one group per R_t (and target void ratio)."""
import math

import numpy as np

import analysis
from plots.common import kpa, pct, plt


def _states(figs):
    """Per biaxial stage of every run: (run, stage, peak p, peak q, last p, last q, last eps_a,
    p and q at the peak of q's running mean (NaN without one))."""
    pts = []
    for run in figs.runs:
        for b in run.biaxial:
            i = int(np.argmax(b["q"]))
            sp = sq = float("nan")
            sm = analysis.smoothed_peak(b["eps_a"], b["q"], b["p"], figs.smooth)
            if sm is not None:
                qs, ps, j = sm
                sp, sq = ps[j], qs[j]
            pts.append((run, b, b["p"][i], b["q"][i], b["p"][-1], b["q"][-1], b["eps_a"][-1], sp, sq))
    return pts


def draw(figs):
    rep = figs.rep
    pts = _states(figs)
    if len(pts) < 2:
        rep.skip("strength envelope", f"needs >= 2 biaxial runs, have {len(pts)}")
        return
    rep.out("== strength envelopes q = c cos(phi) + p sin(phi)")
    groups = {}  # by R_t and, when the runs differ in it, the specimen's target void ratio
    e0s = {x[0].e0 for x in pts}
    for x in pts:
        rt = x[0].rt if x[0].rt is not None else float("nan")
        groups.setdefault((rt, x[0].e0 if len(e0s) > 1 else None), []).append(x)
    fig, ax = plt.subplots(figsize=(6.5, 5))
    pmax = 0.0
    fitted = 0
    for gi, ((rt, e0), g) in enumerate(sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1] or 0))):
        col = f"C{gi % 10}"
        th = g[0][0].thickness
        name = f"R_t = {rt / th / 1e3:.4g} kN/m" if np.isfinite(rt) else "R_t unknown"
        if e0 is not None:
            name += f", e0 = {e0:.4g}"
        pp, pq, rp, rq, ends, sp, sq = (np.array([x[k] for x in g]) for k in (2, 3, 4, 5, 6, 7, 8))
        pmax = max(pmax, pp.max(), rp.max())
        ax.plot(pp / 1e3, pq / 1e3, "o", color=col, label=f"{name}: peak")
        ax.plot(rp / 1e3, rq / 1e3, "s", mfc="none", color=col, label=f"{name}: last strain")
        smoothed = bool(np.all(np.isfinite(sq)))
        if smoothed:
            ax.plot(sp / 1e3, sq / 1e3, "D", ms=4, mfc="none", color=col,
                    label=f"{name}: peak of q's running mean over {pct(figs.smooth)}")
        for x in g:
            rep.out(f"[{x[0].tag}] {name}, σ2 = {kpa(x[1]['confining'])}: peak (p, q) = "
                    f"({kpa(x[2])}, {kpa(x[3])}); last strain {pct(x[6])}: ({kpa(x[4])}, {kpa(x[5])})")
        if np.ptp(ends) > 1e-3:
            rep.note(f"{name}: the runs end at different axial strains ({pct(ends.min())} to "
                     f"{pct(ends.max())}); the 'residual' states are not at one strain")
        if len(g) < 2:
            rep.skip(f"{name} envelope fit", "one run only")
            continue
        confs = {round(x[1]["confining"]) for x in g}
        if len(confs) < 2:
            rep.note(f"{name}: all runs at one confining stress; the fit is ill-conditioned")
        fits = [("peak", pp, pq, "-"), ("last-strain", rp, rq, "--")]
        if smoothed:
            fits.append(("running-mean peak", sp, sq, ":"))
        for what, p, q, ls in fits:
            f = analysis.envelope_fit(p, q)
            if f is None:
                rep.skip(f"{name} {what} envelope", "no fit (p all equal or slope outside (-1, 1))")
                continue
            c, phi, r2 = f
            fitted += 1
            if phi < 0 or c < 0:
                rep.note(f"{name} {what}: negative c or phi: these states do not lie on a Coulomb line")
            rep.out(f"{name} {what} envelope: cohesion c = {kpa(c)}, friction angle phi = {phi:.4g} deg "
                    f"({len(p)} runs{f', R^2 = {r2:.4f}' if len(p) > 2 else ', exact through 2 points'})")
            xx = np.linspace(0, 1.1 * p.max(), 50)
            s = math.sin(math.radians(phi))
            ax.plot(xx / 1e3, (c * math.cos(math.radians(phi)) + s * xx) / 1e3, ls=ls, color=col, lw=1,
                    label=f"{name} {what}: c = {c / 1e3:.3g} kPa, φ = {phi:.3g}°")
    ax.set_xlim(0, 1.1 * pmax / 1e3)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("mean stress p = (σ1 + σ2)/2 (kPa)")
    ax.set_ylabel("deviator q = (σ1 − σ2)/2 (kPa)")
    ax.set_title("Strength envelopes: q = c cos φ + p sin φ")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    figs.save(fig, "envelope_pq.png")
    if not fitted:
        rep.note("no envelope could be fitted (each R_t needs >= 2 runs)")
