"""The figure of the flow-rule report (scripts/flow_rule_report.py): (a) the flow rule Fr
against h/h_stop of the DEM runs and the models, (b) h_stop(theta) of the DEM, the paper and
each model's thinnest steady layer."""
import math

import numpy as np

from flow_rule import LINE_THETAS, PROBE_HOLD_UP, hstop_paper


def label_groups(points, dx=0.35, dy=0.2):
    """Labels of scatter points, those closer than (dx, dy) joined into one: [(x, y, text)]."""
    groups = []
    for x, y, v in sorted(points, key=lambda p: (p[1], p[0])):
        for g in groups:
            if abs(g[0] - x) < dx and abs(g[1] - y) < dy:
                g[2].append(v)
                break
        else:
            groups.append([x, y, [v]])
    return [(x, y, ", ".join(f"{v:.2f}" for v in sorted(vs))) for x, y, vs in groups]


def make_figure(path, runs, hstop_runs, sweeps, hs_model, windows, hp, beta):
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from matplotlib.lines import Line2D  # noqa: PLC0415

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.6), gridspec_kw={"width_ratios": [1.25, 1]})
    thetas_all = sorted(set([r["theta_deg"] for r in runs] + list(LINE_THETAS)))
    cmap = plt.get_cmap("viridis")
    tmin, tmax = 22.5, 27.5

    def colour(th):
        return cmap(0.9 * (th - tmin) / (tmax - tmin))

    # (a) flow rule
    style = {("nonlocal", 0.25): dict(ls="-", lw=1.2), ("nonlocal", 0.75): dict(ls="-", lw=2.6),
             ("column", 0.25): dict(ls="--", lw=1.2), ("column", 0.75): dict(ls="--", lw=2.6)}
    xmax = 0.0
    for (m, ra), t in sweeps.items():
        th_arr = np.asarray(t["theta_deg"], dtype=float)
        ok = np.asarray(t["status"]) == "converged"
        for th in LINE_THETAS:
            sel = ok & (th_arr == th)
            if not sel.any():
                continue
            h = np.asarray(t["h_over_d"], dtype=float)[sel]
            u = np.asarray(t["u_mean"], dtype=float)[sel]
            o = np.argsort(h)
            fr = u[o] / np.sqrt(h[o] * math.cos(math.radians(th)))
            x = h[o] / hstop_paper(th, hp)
            ax.plot(x, fr, color=colour(th), alpha=0.85, **style[(m, ra)])
            xmax = max(xmax, float(x.max()))
    markers = {"lattice": "o", "random": "^", "flat": "s"}
    pts = []
    for r in runs:
        x = r["h_over_d"] / hstop_paper(r["theta_deg"], hp)
        ax.scatter([x], [r["Fr"]], s=60, marker=markers[r["base"]], color=colour(r["theta_deg"]),
                   edgecolor="k", linewidth=0.8, zorder=5)
        pts.append((x, r["Fr"], r["R_a"]))
    for x, fr, text in label_groups(pts):
        ax.annotate(text, (x, fr), xytext=(6, -3), textcoords="offset points", fontsize=7, zorder=6)
    xdem = max(p[0] for p in pts)
    xlim = min(xmax, 1.4 * xdem)
    if beta is not None:
        xx = np.linspace(0, xlim, 50)
        ax.plot(xx, beta * xx, ":", color="0.3", lw=1.5)
    ax.set_xlim(0, xlim)
    ax.set_ylim(0, 1.5 * max(p[1] for p in pts))
    ax.set_xlabel(r"$h/h_{stop}(\theta)$, $h_{stop}$ of the paper's eq. 2.2")
    ax.set_ylabel(r"$Fr = \bar u/\sqrt{g h \cos\theta}$")
    ax.set_title("(a) flow rule: DEM runs (points, labelled with $R_a$) and models (lines)", fontsize=10)
    h1 = [Line2D([], [], color=colour(th), lw=2, label=f"θ = {th:g}°") for th in thetas_all]
    h2 = [Line2D([], [], color="k", marker="o", ls="", label="DEM, lattice base"),
          Line2D([], [], color="k", marker="^", ls="", label="DEM, random base"),
          Line2D([], [], color="k", marker="s", ls="", label="DEM, flat base"),
          Line2D([], [], color="k", ls="-", lw=1.2, label="nonlocal, $R_a$ = 0.25"),
          Line2D([], [], color="k", ls="-", lw=2.6, label="nonlocal, $R_a$ = 0.75"),
          Line2D([], [], color="k", ls="--", lw=1.2, label="column, $R_a$ = 0.25"),
          Line2D([], [], color="k", ls="--", lw=2.6, label="column, $R_a$ = 0.75")]
    if beta is not None:
        h2.append(Line2D([], [], color="0.3", ls=":", lw=1.5, label=f"Pouliquen (1999): Fr = {beta:g} h/h_stop"))
    leg = ax.legend(handles=h1, loc="upper left", fontsize=7.5, title="slope", title_fontsize=8)
    ax.add_artist(leg)
    ax.legend(handles=h2, loc="upper right", fontsize=7.5, ncol=2)

    # (b) h_stop(theta)
    th = np.linspace(hp["theta1_deg"] + 0.25, 30.0, 300)
    bx.plot(th, [hstop_paper(x, hp) for x in th], "k-", lw=1.5, label="paper's eq. 2.2 (rough-base master curve)")
    mk = {("nonlocal", 0.25): dict(marker="o", ms=9, mfc="none", mec="C0", ls=""),
          ("nonlocal", 0.75): dict(marker="x", ms=7, color="C0", ls="")}
    for key, kw in mk.items():
        pts = sorted((t, r["h"]) for (m, ra, t), r in hs_model.items() if (m, ra) == key and r["kind"] == "bracketed")
        if pts:
            bx.plot(*zip(*pts), label=f"nonlocal, $R_a$ = {key[1]:g}: thinnest steady h", **kw)
    for ra, col, (y0, y1) in ((0.25, "C1", (0.55, 0.66)), (0.75, "C3", (0.70, 0.84))):
        w = windows.get(("column", ra))
        if w and w[0] is not None:
            hi = w[1] if w[1] is not None else 30.0
            bx.fill_between([w[0], hi], y0, y1, color=col, alpha=0.7, lw=0,
                            label=f"column, $R_a$ = {ra:g}: steady at every thickness\n"
                                  f"(no h_stop) for {w[0]:.2f}° < θ < {hi:.2f}°")
            bx.axvline(w[0], color=col, ls=":", lw=1)
    bx.annotate("column: no thickness limit\n(steady down to hold-up "
                f"{PROBE_HOLD_UP:g} d)", (24.5, 0.9), fontsize=7.5, ha="center", va="bottom")
    # one marker per size spread and hold time (a legend entry each), one colour per spread
    styles = {}
    for r in hstop_runs:
        key = (r["spread"], r["hold_time"], r["R_a"])
        if key not in styles:
            styles[key] = ("s", "D", "P", "v", "^", "o")[len(styles) % 6]
    spreads = sorted({r["spread"] for r in hstop_runs if r["spread"] is not None})
    labelled = set()
    for r in hstop_runs:
        key = (r["spread"], r["hold_time"], r["R_a"])
        sp = f"±{100 * r['spread']:.0f} % sizes" if r["spread"] is not None else "size spread not stated"
        ht = f", {r['hold_time']:g} s holds" if r["hold_time"] is not None else ""
        ra = f"$R_a$ = {r['R_a']:g}, " if r["R_a"] is not None else ""
        col = ("C2", "C4", "C5", "C6")[spreads.index(r["spread"]) % 4] if r["spread"] in spreads else "C2"
        bx.plot([r["theta_stop_deg"]], [r["h_stop_over_d"]], styles[key], color=col, ms=8, mec="k",
                label=None if key in labelled else f"DEM h_stop ({ra}{sp}{ht})")
        labelled.add(key)
    bx.set_yscale("log")
    bx.set_ylim(0.5, 100)
    lowest = min((r["theta_stop_deg"] for r in hstop_runs), default=19.5)
    bx.set_xlim(min(19.5, np.floor(lowest) - 0.5), 30)
    bx.set_xlabel("θ (°)")
    bx.set_ylabel(r"$h_{stop}/d$")
    bx.set_title("(b) h_stop(θ): DEM, paper, and each model's thinnest steady layer", fontsize=10)
    bx.legend(fontsize=7, loc="upper right")
    bx.grid(alpha=0.3, which="both")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)

