"""Figures 3 and 4: biaxial compression (history.csv rows of the biaxial stages): q, eps_v and e
against eps_a with the peak q and its running mean; the breakage ratio m and its rate r_m."""
import numpy as np

import analysis
from analysis import with_start
from plots.common import angle, kpa, pct, plt


def draw(figs):
    data = [(run, b) for run in figs.runs for b in run.biaxial]
    if not data:
        figs.rep.skip("biaxial curves, breakage rate", "no biaxial stage in history.csv/stages.csv")
        return
    figs.rep.out("== biaxial compression")
    fig, (aq, av, ae) = plt.subplots(3, 1, figsize=(6.5, 9), sharex=True)
    k_sm = False  # the running-mean curve is named once in the legend
    for run, b in data:
        col = figs.colors[run.tag]
        lab = run.label if len(run.biaxial) == 1 else f"{run.label} stage {b['stage']}"
        eps = with_start(b, "eps_a") * 100
        aq.plot(eps, with_start(b, "q") / 1e3, color=col, label=lab if figs.multi else lab + " (walls)")
        if not figs.multi and "sxx" in b and "syy" in b:
            qlw = 0.5 * (with_start(b, "syy") - with_start(b, "sxx"))
            aq.plot(eps, qlw / 1e3, color=col, lw=0.7, ls="--", alpha=0.7, label=lab + " (contacts, Love–Weber)")
        if "eps_v" in b:
            av.plot(eps, with_start(b, "eps_v") * 100, color=col, label=lab)
        if "e" in b:
            ae.plot(eps, with_start(b, "e"), color=col, label=lab)
        i = int(np.argmax(b["q"]))
        aq.plot([b["eps_a"][i] * 100], [b["q"][i] / 1e3], "*", ms=12, color=col, mec="k")
        _numbers(figs, run, b, i)
        sm = _smoothed_peak(figs, run, b)
        if sm is not None:
            qs, j = sm
            aq.plot(b["eps_a"] * 100, qs / 1e3, color=col, lw=2.2, alpha=0.55,
                    label=None if figs.multi and k_sm else f"running mean over {pct(figs.smooth)} (◆ its peak)")
            aq.plot([b["eps_a"][j] * 100], [qs[j] / 1e3], "D", ms=7, color=col, mec="k")
            k_sm = True
    aq.set_ylabel("q = (σ1 − σ2)/2 (kPa)")
    av.set_ylabel("volumetric strain ε_v (%)\n(+ contraction)")
    ae.set_ylabel("planar void ratio e (–)")
    ae.set_xlabel("axial strain ε_a (%)")
    aq.set_title("Biaxial compression (★ peak q)")
    for a in (aq, av, ae):
        a.grid(alpha=0.3)
    aq.legend(fontsize=7)
    figs.save(fig, "biaxial_curves.png")
    for run in figs.runs:
        for b in run.biaxial:
            _breakage_rate(figs, run, b)


def _smoothed_peak(figs, run, b):
    """The running mean of q over figs.smooth of axial strain and the row of its peak, printed;
    None without smoothing or with fewer than three rows in a window."""
    eps, q, p = b["eps_a"], b["q"], b["p"]
    sm = analysis.smoothed_peak(eps, q, p, figs.smooth)
    if sm is None:
        if figs.smooth > 0 and len(q) >= 3:
            figs.rep.note(f"[{run.tag}] biaxial (stage {b['stage']}): axial strain not monotonic; no running mean")
        return None
    qs, ps, j = sm
    sphi = qs[j] / ps[j] if ps[j] > 0 else float("nan")
    figs.rep.out(f"[{run.tag}] biaxial (stage {b['stage']}): peak of the running mean of q over {pct(figs.smooth)} "
                 f"of axial strain = {kpa(qs[j])} at eps_a = {pct(eps[j])}, p = {kpa(ps[j])}; q/p = {sphi:.4g} "
                 f"(mobilised friction angle {angle(sphi)}); at the last strain {kpa(qs[-1])}")
    return qs, j


def _numbers(figs, run, b, i):
    rep = figs.rep
    t = f"[{run.tag}] biaxial (stage {b['stage']}{'' if b['finished'] else ', unfinished'})"
    rep.out(f"{t}: confining σ2 = {kpa(b['confining'])}, {len(b['q'])} history rows, steps "
            f"{b['start_step']}..{b['end_step']}")
    q, p, eps = b["q"], b["p"], b["eps_a"]
    sphi = q[i] / p[i] if p[i] > 0 else float("nan")
    rep.out(f"{t}: peak q = {kpa(q[i])} ({q[i]!r} Pa) at eps_a = {pct(eps[i])}, p = {kpa(p[i])}; "
            f"q/p = {sphi:.4g} (mobilised friction angle {angle(sphi)})")
    ev = b.get("eps_v")
    last = f"{t}: at the last strain eps_a = {pct(eps[-1])}: q = {kpa(q[-1])} ({q[-1]!r} Pa), p = {kpa(p[-1])}"
    if ev is not None:
        last += f", eps_v = {pct(ev[-1])}"
    if "e" in b:
        last += f", e = {b['e'][-1]:.5f}"
    if "m" in b:
        last += f", m = {b['m'][-1]:.5g}"
    rep.out(last)
    if ev is not None:
        j = int(np.argmax(ev))
        rep.out(f"{t}: largest contraction eps_v = {pct(max(ev[j], 0.0))} at eps_a = {pct(eps[j])}; "
                f"dilation at the end {pct(-ev[-1])}")
    if "inertial" in b and len(b["inertial"]):
        imax = float(np.max(b["inertial"]))
        rep.out(f"{t}: inertial number mean {float(np.mean(b['inertial'])):.3g}, max {imax:.3g}")
        if imax > 1e-3:
            rep.note(f"{t}: inertial number above 1e-3 (not quasi-static by the study's criterion)")
    if len(eps) > 1:
        de = float(np.max(np.diff(with_start(b, "eps_a"))))
        if de > figs.rate_step:
            rep.note(f"{t}: history.csv rows are up to {pct(de)} of axial strain apart, coarser than "
                     f"the {pct(figs.rate_step)} rate increment (curves are sampled coarsely)")


def _breakage_rate(figs, run, b):
    rep = figs.rep
    t = f"[{run.tag}] biaxial (stage {b['stage']})"
    n0 = analysis.bonds_formed(run.history)
    res = analysis.breakage_curve(b, figs.rate_step, n0, run.breakage)
    if res is None:
        rep.skip(f"{t} breakage rate", f"no m column or the stage is shorter than {pct(figs.rate_step)}")
        return
    grid, m, rate, source = res
    k = int(np.argmax(rate))
    ip = int(np.argmax(b["q"]))
    rep.out(f"{t}: breakage ratio m from {source}; m at the last grid strain {pct(grid[-1])} = {m[-1]:.5g}")
    rep.out(f"{t}: largest breakage rate r_m = {rate[k]:.5g} over eps_a {pct(grid[k])}..{pct(grid[k + 1])} "
            f"(increment {pct(figs.rate_step)}); peak q at eps_a = {pct(b['eps_a'][ip])}")
    if n0:
        quantum = 1.0 / (n0 * figs.rate_step)
        rep.out(f"{t}: N_0 = {n0} bonds formed: one bond per increment is r_m = {quantum:.4g}")
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.5, 7), sharex=True)
    eps = with_start(b, "eps_a") * 100
    q = with_start(b, "q") / 1e3
    for a in (a1, a2):
        a.plot(eps, q, color="k", label="q")
        a.set_ylabel("deviator q (kPa)")
        a.grid(alpha=0.3)
    r1 = a1.twinx()
    r1.plot(grid * 100, m, color="tab:red", marker=".", label="m")
    r1.set_ylabel("bond breakage ratio m (–)", color="tab:red")
    r2 = a2.twinx()
    r2.step(grid * 100, np.append(rate, rate[-1]), where="post", color="tab:blue", label="r_m")
    r2.set_ylabel("breakage rate r_m = Δm/Δε_a (–)", color="tab:blue")
    a2.set_xlabel("axial strain ε_a (%)")
    a1.set_title(f"{run.label}\nbreakage ratio m and rate r_m (Δε_a = {100 * figs.rate_step:g} %) with q")
    for a, r in ((a1, r1), (a2, r2)):
        h1, l1 = a.get_legend_handles_labels()
        h2, l2 = r.get_legend_handles_labels()
        a.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower right")
    name = figs.per_run_name("biaxial_breakage_rate", run)
    if len(run.biaxial) > 1:
        name = name[:-4] + f"_stage{b['stage']}.png"
    figs.save(fig, name)
