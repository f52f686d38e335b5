#!/usr/bin/env python3
"""Figures of a `basalt sweep` table.csv, one set per model (docs/user-guide.md, `basalt sweep`):

  <model>_ub_us.png      u_b/u_s along the first axis, one panel per thickness
  <model>_regimes.png    slip regime on the (R_a, theta) plane, one panel per thickness
  <model>_flow_rule.png  the flow rule in Pouliquen's scaling, Fr = u_mean/sqrt(g h) against h/h_stop
  <model>_hstop.png      the h_stop(theta) the model implies (<model>_hstop.csv, written by basalt)

basalt passes --paper-hstop (the paper's eq. 2.2 at each theta of the sweep), --pouliquen-beta
and --regime-bounds; run by hand without them, the flow rule uses the model's own h_stop only
and the figures leave out the reference lines.
"""
import argparse
import csv
import math
import os
import tempfile
import textwrap
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

THICKNESS = ("hold_up_over_d", "H_over_d")
DPI = 120
CAPTION_PT = 7.5
MAX_PANELS = 30
MAX_STYLES = 4
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
LINESTYLES = ("-", "--", ":", "-.")

AXIS_LABEL = {
    "R_a": r"base roughness $R_a$",
    "theta_deg": r"slope $\theta$ (deg)",
    "hold_up_over_d": r"hold-up $M/d$ (particle volume per base area)",
    "H_over_d": r"fill thickness $H/d$",
    "e_n": r"restitution $e_n$",
    "mu_p": r"particle friction $\mu_p$",
    "e_n_base": r"base restitution $e_{n,\mathrm{base}}$",
}

SHORT = {"R_a": "base roughness $R_a$", "theta_deg": r"slope $\theta$", "hold_up_over_d": "hold-up $M/d$",
         "H_over_d": "fill thickness $H/d$", "e_n": "$e_n$", "mu_p": r"$\mu_p$",
         "e_n_base": r"$e_{n,\mathrm{base}}$"}

REGIMES = ("slip", "transition", "no-slip", "no steady flow", "failed", "u_b/u_s undefined")
REGIME_COLOUR = {"slip": "#d62728", "transition": "#ff9f1c", "no-slip": "#1f77b4",
                 "no steady flow": "#c8c8c8", "failed": "#222222", "u_b/u_s undefined": "#f2e6ff"}

plt.rcParams.update({"savefig.dpi": DPI, "font.size": 9, "axes.titlesize": 9.5, "legend.fontsize": 8,
                     "figure.titlesize": 10.5, "axes.grid": True, "grid.alpha": 0.3})


def f(x):
    return float(x) if x not in ("", None) else float("nan")


def value_text(name, v):
    """One axis value as a reader writes it: theta = 25 deg, H = 20 d."""
    g = f"{v:g}"
    return {"R_a": f"$R_a$ = {g}", "theta_deg": rf"$\theta$ = {g}°", "hold_up_over_d": f"$M$ = {g} d",
            "H_over_d": f"$H$ = {g} d", "e_n": f"$e_n$ = {g}", "mu_p": rf"$\mu_p$ = {g}",
            "e_n_base": rf"$e_{{n,\mathrm{{base}}}}$ = {g}"}.get(name, f"{name} = {g}")


def key_text(names, key):
    return ", ".join(value_text(n, v) for n, v in zip(names, key))


# ---- reading ----------------------------------------------------------------------------------

def read_table(path):
    """(meta from the # lines, axis names, rows): axis values as floats under row['axes']."""
    meta, lines = {}, []
    for line in open(path):
        if line.startswith("#"):
            k, _, v = line[1:].partition(":")
            meta[k.strip()] = v.strip()
        elif line.strip():
            lines.append(line)
    if not lines:
        return meta, [], []
    header = next(csv.reader(lines[:1]))
    axes = header[: header.index("model")]
    rows = []
    for cells in csv.reader(lines[1:]):
        r = dict(zip(header[len(axes):], cells[len(axes):]))
        r["axes"] = tuple(f(c) for c in cells[: len(axes)])
        rows.append(r)
    return meta, axes, rows


def read_hstop(path):
    """<model>_hstop.csv as {values of the non-thickness axes: h_stop_upper}, and its rows."""
    if not os.path.exists(path):
        return {}, [], []
    lines = [l for l in open(path) if not l.startswith("#") and l.strip()]
    if not lines:
        return {}, [], []
    rows = list(csv.DictReader(lines))
    header = lines[0].strip().split(",")
    names = [n for n in header if not n.endswith(("_lower", "_upper"))]
    table = {tuple(f(r[n]) for n in names): f(r["h_stop_upper"]) for r in rows}
    return table, names, rows


def parse_pairs(text):
    """'23=7.07,24=5.63' -> {23.0: 7.07, 24.0: 5.63}."""
    out = {}
    for item in (text or "").split(","):
        if "=" in item:
            k, v = item.split("=")
            out[float(k)] = float(v)
    return out


# ---- the flow rule in Pouliquen's scaling -----------------------------------------------------

def flow_rule_series(axes, rows, model_hstop, paper_hstop):
    """Series of one model's flow rule: one per setting of the non-thickness axes, in thickness
    order, x = h/h_stop and y = Fr = u_mean/sqrt(g h) (u in sqrt(g d), h in d).

    h_stop is the model's own (the thinnest steady layer of the thickness axis) where the sweep
    found it, else the paper's eq. 2.2 at the series' theta (or the case's single theta). Series
    with neither are returned with h_stop None. Returns (series, left_out) where series maps the
    key to {"x", "y", "h", "h_stop", "source"} (NaN where a point has no steady solution, so that
    a line breaks there rather than joins across it; series without any steady point are absent)
    and left_out counts the rows without a steady solution by status.
    """
    t = next(i for i, a in enumerate(axes) if a in THICKNESS)
    others = [i for i in range(len(axes)) if i != t]
    th = axes.index("theta_deg") if "theta_deg" in axes else None
    groups, left_out = defaultdict(list), defaultdict(int)
    nan = float("nan")
    for r in rows:
        u, h = f(r["u_mean"]), f(r["h_over_d"])
        key = tuple(r["axes"][i] for i in others)
        if r["status"] != "converged" or not (math.isfinite(u) and h > 0):
            left_out[r["status"] if r["status"] != "converged" else "no finite u_mean or h"] += 1
            groups[key].append((r["axes"][t], nan, nan))  # a gap: the line breaks there
            continue
        groups[key].append((r["axes"][t], h, u / math.sqrt(h)))
    series = {}
    for key, pts in groups.items():
        pts.sort(key=lambda p: p[0])
        if not any(math.isfinite(p[1]) for p in pts):
            continue
        hstop, source = model_hstop.get(key), "model"
        if hstop is None or not hstop > 0:
            theta = key[others.index(th)] if th is not None else None
            if theta is None and len(paper_hstop) == 1:
                theta = next(iter(paper_hstop))
            hstop, source = paper_hstop.get(theta), "paper"
        series[key] = {"h": [p[1] for p in pts], "y": [p[2] for p in pts], "h_stop": hstop,
                       "source": source if hstop else None,
                       "x": [p[1] / hstop for p in pts] if hstop else None}
    return series, dict(left_out)


# ---- layout: which axis gets colour, line style and panels ------------------------------------

def plan(names, values, colour_pref=("theta_deg",), panel_pref=()):
    """Split the axes `names` (with their swept `values`) into panel, colour and style axes.

    Colour goes to the first of colour_pref that is swept, else to the first axis left; the axes
    of panel_pref get one panel per value; what remains is told apart by marker and line style,
    or, past MAX_STYLES combinations, gets panels too.
    """
    idx = list(range(len(names)))
    panel = [i for i in idx if names[i] in panel_pref]
    rest = [i for i in idx if i not in panel]
    colour = next((i for i in rest if names[i] in colour_pref), rest[0] if rest else None)
    style = [i for i in rest if i != colour]
    if math.prod(len(values[i]) for i in style) > MAX_STYLES:
        panel, style = panel + style, []
    return panel, colour, style


def combos(indices, values):
    out = [()]
    for i in indices:
        out = [c + (v,) for c in out for v in values[i]]
    return out


def pick_panels(keys):
    """At most MAX_PANELS of `keys`, evenly spread; and a note when some were left out."""
    n = max(MAX_PANELS, 1)
    if len(keys) <= n:
        return keys, ""
    if n == 1:
        return keys[:1], f"panel for 1 of {len(keys)} settings"
    step = (len(keys) - 1) / (n - 1)
    chosen = [keys[round(k * step)] for k in range(n)]
    return chosen, f"panels for {n} of {len(keys)} settings, evenly spread"


def colours_for(n):
    cmap = plt.get_cmap("viridis")
    return [cmap(0.88 * k / max(n - 1, 1)) for k in range(n)]


def panel_grid(n, width=3.0, height=2.5, max_cols=5, caption_lines=2, sharey=True):
    if n == 1:
        width, height = 4.4, 3.3
    rows = math.ceil(n / max_cols)
    cols = math.ceil(n / rows)
    fig, axs = plt.subplots(rows, cols, figsize=(max(width * cols + 1.6, 6.0), height * rows + 0.9 +
                                                  0.16 * caption_lines),
                            sharex=True, sharey=sharey, squeeze=False)
    flat = [a for row in axs for a in row]
    for a in flat[n:]:
        a.set_visible(False)
    return fig, flat[:n]


def series_handles(names, vals, colour, ccol, style, skeys):
    """Legend entries of a figure's series: one colour per value of the colour axis, one
    marker and line style per combination of the style axes."""
    handles = []
    if colour is not None:
        handles += [Line2D([], [], color=ccol[k], marker="o", ms=4, label=value_text(names[colour], v))
                    for k, v in enumerate(vals[colour])]
    if style:
        handles += [Line2D([], [], color="k", marker=MARKERS[k % len(MARKERS)], ls=LINESTYLES[k % len(LINESTYLES)],
                           ms=4, label=key_text([names[i] for i in style], sk)) for k, sk in enumerate(skeys)]
    return handles


def finish(fig, title, caption, path, legend_handles=None, legend_title=None, legend_cols=1):
    """Title, caption lines under the axes, a legend to the right, then an atomic save."""
    fig.suptitle(title, y=1 - 0.1 / fig.get_figheight(), va="top")
    width = int(fig.get_figwidth() * 72 / (0.52 * CAPTION_PT)) - 2
    lines = [w for l in caption if l for w in wrap(l, width)]
    bottom = (0.16 * len(lines) + 0.12) / fig.get_figheight()
    right = 1.0
    if legend_handles:
        leg = fig.legend(handles=legend_handles, title=legend_title, loc="center right",
                         ncol=legend_cols, frameon=False)
        fig.canvas.draw()
        right = 1 - (leg.get_window_extent().width + 12) / (fig.get_figwidth() * fig.dpi)
    fig.tight_layout(rect=(0, bottom, right, 1))
    fig.text(0.01, 0.01, "\n".join(lines), fontsize=CAPTION_PT, va="bottom", ha="left", color="#333333")
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=os.path.dirname(os.path.abspath(path)))
    os.close(fd)
    os.chmod(tmp, 0o644)  # mkstemp makes it private; the figure is an ordinary output file
    fig.savefig(tmp)
    os.replace(tmp, path)
    plt.close(fig)


def wrap(text, width):
    """textwrap.wrap that never breaks inside $...$ (mathtext cut in two does not parse)."""
    parts = text.split("$")
    held = "$".join(p.replace(" ", "\0") if k % 2 else p for k, p in enumerate(parts))
    return [l.replace("\0", " ") for l in textwrap.wrap(held, width, subsequent_indent="  ",
                                                       break_on_hyphens=False, break_long_words=False)]


def source_line(meta):
    parts = [f"case {meta.get('case', '?')}"]
    if meta.get("sweep"):
        parts.append(f"sweep {meta['sweep']}")
    if meta.get("code"):
        parts.append(meta["code"])
    return " · ".join(parts)


def left_out_text(counts):
    if not counts:
        return ""
    total = sum(counts.values())
    what = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in sorted(counts.items()))
    return (f"left out: {total} point{'s' if total != 1 else ''} of the sweep without a steady solution "
            f"({what})")


# ---- figures ----------------------------------------------------------------------------------

def figure_ub_us(model, meta, axes, values, rows, bounds, path):
    first = axes[0]
    ok = [r for r in rows if r["status"] == "converged" and math.isfinite(f(r["u_b_over_u_s"]))]
    dense = len(values[0]) > 15
    names = axes[1:]
    vals = values[1:]
    panel, colour, style = plan(names, vals, panel_pref=THICKNESS)
    keys, note = pick_panels(combos(panel, vals))
    fig, flat = panel_grid(len(keys), caption_lines=3)
    ccol = colours_for(len(vals[colour])) if colour is not None else ["k"]
    skeys = combos(style, vals)
    for ax, pk in zip(flat, keys):
        groups = defaultdict(list)
        for r in rows:  # every row, so that a line breaks at a point without a steady solution
            o = r["axes"][1:]
            if all(o[i] == v for i, v in zip(panel, pk)):
                groups[o].append(r)
        for o, g in sorted(groups.items()):
            g.sort(key=lambda r: r["axes"][0])
            c = ccol[vals[colour].index(o[colour])] if colour is not None else "k"
            s = skeys.index(tuple(o[i] for i in style))
            ax.plot([r["axes"][0] for r in g],
                    [f(r["u_b_over_u_s"]) if r["status"] == "converged" else float("nan") for r in g],
                    marker=MARKERS[s % len(MARKERS)], ls=LINESTYLES[s % len(LINESTYLES)], ms=2.5 if dense else 4,
                    lw=1.2, color=c)
        if not any(r in ok for g in groups.values() for r in g):
            ax.text(0.5, 0.5, "no steady solution", transform=ax.transAxes, ha="center", va="center",
                    color="0.4")
        for b in bounds:
            ax.axhline(b, color="0.4", lw=0.8, ls=(0, (4, 3)))
        if panel:
            ax.set_title(key_text([names[i] for i in panel], pk))
    for ax in flat:
        if ax.get_subplotspec().is_last_row():
            ax.set_xlabel(AXIS_LABEL.get(first, first))
        if ax.get_subplotspec().is_first_col():
            ax.set_ylabel(r"slip ratio $u_b/u_s$ (–)")
    handles = series_handles(names, vals, colour, ccol, style, skeys)
    if bounds:
        handles.append(Line2D([], [], color="0.4", lw=0.8, ls=(0, (4, 3)),
                              label=f"regime bounds {', '.join(f'{b:g}' for b in bounds)}"))
    if not handles:
        handles = [Line2D([], [], color="k", marker="o", ms=4, label=model)]
    n_out = len(rows) - len(ok)
    caption = [source_line(meta),
               r"$u_b$: slip velocity at the base, $u_s$: surface velocity; "
               + (f"no-slip below {bounds[0]:g}, slip from {bounds[1]:g}" if len(bounds) == 2 else ""),
               (f"left out: {n_out} points of the sweep without a steady solution or finite $u_b/u_s$"
                if n_out else "")
               + (("; " if n_out else "") + note if note else "")]
    finish(fig, f"Slip ratio against {SHORT.get(first, first)} — model {model}, case {meta.get('case', '?')}",
           caption, path, handles)


def regime_of(row):
    """The category a regime map colours a point by (one of REGIMES)."""
    if row["status"] == "converged":
        return row["regime"] or "u_b/u_s undefined"
    return "no steady flow" if row["status"] == "no_steady_flow" else "failed"


def figure_regimes(model, meta, axes, values, rows, bounds, path):
    ia, it = axes.index("R_a"), axes.index("theta_deg")
    others = [i for i in range(len(axes)) if i not in (ia, it)]
    keys, note = pick_panels(combos(range(len(others)), [values[i] for i in others]))
    ra, th = values[ia], values[it]

    def edges(v, half):
        if len(v) == 1:
            return [v[0] - half, v[0] + half]
        mids = [(a + b) / 2 for a, b in zip(v, v[1:])]
        return [v[0] - (mids[0] - v[0])] + mids + [v[-1] + (v[-1] - mids[-1])]

    xe, ye = edges(ra, 0.025), edges(th, 0.5)
    fig, flat = panel_grid(len(keys), width=3.2, height=2.7, max_cols=3, caption_lines=3)
    cmap = ListedColormap([REGIME_COLOUR[r] for r in REGIMES])
    used = set()
    for ax, pk in zip(flat, keys):
        grid = [[float("nan")] * len(ra) for _ in th]
        for r in rows:
            if any(r["axes"][i] != v for i, v in zip(others, pk)):
                continue
            reg = regime_of(r)
            used.add(reg)
            grid[th.index(r["axes"][it])][ra.index(r["axes"][ia])] = REGIMES.index(reg)
        ax.grid(False)
        ax.pcolormesh(xe, ye, grid, cmap=cmap, vmin=-0.5, vmax=len(REGIMES) - 0.5, edgecolors="white",
                      linewidth=0.4)
        ax.set_yticks(th)
        if others:
            ax.set_title(key_text([axes[i] for i in others], pk))
    for ax in flat:
        if ax.get_subplotspec().is_last_row():
            ax.set_xlabel(AXIS_LABEL["R_a"])
        if ax.get_subplotspec().is_first_col():
            ax.set_ylabel(AXIS_LABEL["theta_deg"])
    handles = [Patch(facecolor=REGIME_COLOUR[r], edgecolor="0.5", label=r) for r in REGIMES
               if r in used or r in ("slip", "transition", "no-slip")]
    rule = (f"regime from the slip ratio $u_b/u_s$: no-slip below {bounds[0]:g}, transition, slip from "
            f"{bounds[1]:g}" if len(bounds) == 2 else "regime from the slip ratio $u_b/u_s$ (table.csv)")
    caption = [source_line(meta), rule + "; one cell per swept point", note]
    finish(fig, f"Slip regimes — model {model}, case {meta.get('case', '?')}", caption, path, handles,
           legend_title="regime")


def figure_flow_rule(model, meta, axes, values, rows, model_hstop, paper_hstop, beta, path):
    t = next(i for i, a in enumerate(axes) if a in THICKNESS)
    others = [i for i in range(len(axes)) if i != t]
    names = [axes[i] for i in others]
    vals = [values[i] for i in others]
    series, left_out = flow_rule_series(axes, rows, model_hstop, paper_hstop)
    scaled = any(s["h_stop"] for s in series.values())
    unplaced = [k for k, s in series.items() if scaled and not s["h_stop"]]
    panel, colour, style = plan(names, vals)
    keys, note = pick_panels(combos(panel, vals))
    fig, flat = panel_grid(len(keys), width=2.6, height=2.2, caption_lines=4)
    ccol = colours_for(len(vals[colour])) if colour is not None else ["k"]
    skeys = combos(style, vals)
    placed = [s["source"] for s in series.values() if s["h_stop"]]
    mixed = "model" in placed and "paper" in placed
    sources = defaultdict(int)
    xmax = 0.0
    for ax, pk in zip(flat, keys):
        drawn = 0
        for key, s in sorted(series.items()):
            if any(key[i] != v for i, v in zip(panel, pk)) or (scaled and not s["h_stop"]):
                continue
            sources[s["source"]] += 1
            drawn += 1
            x = s["x"] if scaled else s["h"]
            xmax = max([xmax] + [v for v in x if math.isfinite(v)])
            c = ccol[vals[colour].index(key[colour])] if colour is not None else "k"
            k = skeys.index(tuple(key[i] for i in style))
            ax.plot(x, s["y"], marker=MARKERS[k % len(MARKERS)], ls=LINESTYLES[k % len(LINESTYLES)], color=c,
                    ms=2.5 if len(x) > 15 else 4, lw=1.2, mfc="white" if mixed and s["source"] == "paper" else c)
        if not drawn:
            ax.text(0.5, 0.5, "no steady solution", transform=ax.transAxes, ha="center", va="center",
                    color="0.4")
        if panel:
            ax.set_title(key_text([names[i] for i in panel], pk))
    if scaled and beta:
        for ax in flat:
            ax.plot([0, xmax * 1.05], [0, beta * xmax * 1.05], color="0.35", lw=1.0, ls=(0, (5, 3)))
    for ax in flat:
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        if ax.get_subplotspec().is_last_row():
            ax.set_xlabel(r"$h/h_{stop}(\theta)$ (–)" if scaled else r"flow thickness $h/d$")
        if ax.get_subplotspec().is_first_col():
            ax.set_ylabel(r"Froude number $\bar u/\sqrt{g h}$ (–)")
    handles = series_handles(names, vals, colour, ccol, style, skeys)
    if scaled and beta:
        handles.append(Line2D([], [], color="0.35", lw=1.0, ls=(0, (5, 3)),
                              label=f"Pouliquen (1999),\nglass beads:\n$Fr = {beta:g}\\,h/h_{{stop}}$"))
    if not handles:
        handles = [Line2D([], [], color="k", marker="o", ms=4, label=model)]
    if not scaled:
        hs = "no h_stop known (the sweep found none and none was given): plotted against h/d"
    elif sources["model"] and sources["paper"]:
        hs = (f"h_stop: the model's own, the thinnest steady layer of the {axes[t]} axis (filled markers, "
              f"{sources['model']} series); the paper's eq. 2.2 (rough-base master curve, no R_a dependence) "
              f"where the sweep found none (open markers, {sources['paper']} series)")
    elif sources["model"]:
        hs = (f"h_stop: the model's own, the thinnest steady layer of the {axes[t]} axis "
              "(an upper bound within one step)")
    else:
        hs = ("h_stop: the paper's eq. 2.2 (rough-base master curve, no R_a dependence); the sweep found no "
              "layer that stops")
    extra = []
    if unplaced:
        extra.append(f"{len(unplaced)} series left out: no h_stop at their slope (eq. 2.2 has none at or below "
                     "its theta_1)")
    if note:
        extra.append(note)
    lo = left_out_text(left_out)
    caption = [source_line(meta),
               r"$\bar u$: depth-averaged velocity, $h$: flow thickness; points of one setting joined in "
               "thickness order",
               hs, "; ".join(x for x in [lo] + extra if x)]
    title = "Flow rule in Pouliquen's scaling" if scaled else "Flow rule"
    finish(fig, f"{title} — model {model}, case {meta.get('case', '?')}", caption, path, handles)


def figure_hstop(model, meta, hstop_rows, hstop_names, thick, paper_hstop, path):
    names = [n for n in hstop_names if n != "theta_deg"]
    vals = [sorted({f(r[n]) for r in hstop_rows}) for n in names]
    fig, ax = plt.subplots(figsize=(6.6, 4.2))
    ccol = colours_for(len(vals[0])) if names else ["k"]
    skeys = combos(range(1, len(names)), vals)
    groups = defaultdict(list)
    for r in hstop_rows:
        groups[tuple(f(r[n]) for n in names)].append((f(r["theta_deg"]), f(r["h_stop_upper"])))
    handles = []
    for key, g in sorted(groups.items()):
        g.sort()
        c = ccol[vals[0].index(key[0])] if names else "tab:blue"
        k = skeys.index(key[1:]) if names else 0
        ax.plot([p[0] for p in g], [p[1] for p in g], marker="v", ls=LINESTYLES[k % len(LINESTYLES)], color=c,
                ms=6, lw=1.0)
        handles.append(Line2D([], [], color=c, marker="v", ls=LINESTYLES[k % len(LINESTYLES)], ms=6,
                              label=f"model {model}" + (": " + key_text(names, key) if names else "")))
    if paper_hstop:
        th = sorted(paper_hstop)
        ax.plot(th, [paper_hstop[x] for x in th], color="0.3", marker="x", ls=":", lw=1.0, ms=6)
        handles.append(Line2D([], [], color="0.3", marker="x", ls=":", ms=6,
                              label="paper eq. 2.2\n(rough-base master curve)"))
    ax.set_xlabel(AXIS_LABEL["theta_deg"])
    ax.set_ylabel(r"$h_{stop}/d$")
    ax.set_ylim(bottom=0)
    caption = [source_line(meta),
               f"model: the thinnest steady layer along the {thick} axis (an upper bound: the next thinner "
               "value had no steady flow)"]
    finish(fig, f"h_stop(θ) — model {model}, case {meta.get('case', '?')}", caption, path, handles,
           legend_cols=1)


def main():
    global MAX_PANELS
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--paper-hstop", default="", help="THETA=H_STOP,... : eq. 2.2 at the sweep's slopes")
    ap.add_argument("--pouliquen-beta", type=float, default=None, help="beta of Fr = beta h/h_stop")
    ap.add_argument("--regime-bounds", default="", help="NO_SLIP_BELOW,SLIP_FROM of u_b/u_s")
    ap.add_argument("--dpi", type=float, default=DPI)
    ap.add_argument("--max-panels", type=int, default=MAX_PANELS,
                    help="at most this many panels a figure (evenly spread over the settings)")
    ap.add_argument("table")
    a = ap.parse_args()
    MAX_PANELS = a.max_panels
    plt.rcParams["savefig.dpi"] = a.dpi
    paper_hstop = parse_pairs(a.paper_hstop)
    bounds = [float(x) for x in a.regime_bounds.split(",") if x.strip()]
    meta, axes, rows = read_table(a.table)
    if not axes:
        return
    values = [sorted({r["axes"][i] for r in rows}) for i in range(len(axes))]
    thick = [k for k in axes if k in THICKNESS]
    for model in sorted({r["model"] for r in rows}):
        mr = [r for r in rows if r["model"] == model]
        out = lambda what: os.path.join(a.out, f"{model}_{what}.png")  # noqa: E731
        figure_ub_us(model, meta, axes, values, mr, bounds, out("ub_us"))
        if "R_a" in axes and "theta_deg" in axes:
            figure_regimes(model, meta, axes, values, mr, bounds, out("regimes"))
        if not thick:
            continue
        model_hstop, hstop_names, hstop_rows = read_hstop(os.path.join(a.out, f"{model}_hstop.csv"))
        figure_flow_rule(model, meta, axes, values, mr, model_hstop, paper_hstop, a.pouliquen_beta,
                         out("flow_rule"))
        if hstop_rows and "theta_deg" in axes:
            figure_hstop(model, meta, hstop_rows, hstop_names, thick[0], paper_hstop, out("hstop"))


if __name__ == "__main__":
    main()
