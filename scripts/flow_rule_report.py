#!/usr/bin/python3
"""The flow rule and the h_stop(theta) curve the continuum models imply, against the DEM.

Reads the stored DEM validation runs (cases/reference/validation/<case>/dem/summary.json, each a
steady flowing layer) and the stored DEM h_stop measurements (cases/reference/hstop/*/hstop.json),
sweeps the hold-up of the calibrated `nonlocal` and `column` models at several slopes on the
lattice bases R_a = 0.25 and 0.75 (cases/validation/Ra0.25_th25.toml, Ra0.75_th25.toml, default
settings), derives each model's thinnest steady layer per slope (bisection with basalt.solve),
and writes a figure and a Markdown report:

    PYTHONPATH=build/python /usr/bin/python3 scripts/flow_rule_report.py \
        --out docs/flow_rule.md --figures docs/figures

Units as in every basalt file: lengths in d, velocities in sqrt(g d); the Froude number is
Fr = u_mean / sqrt(h cos(theta)). Bad or missing input stops the script with a message that
names the file; no NaN or infinity is written.
"""
import argparse
import json
import math
import os
import re
import sys
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MODELS = ("nonlocal", "column")
MODEL_BASES = {0.25: "cases/validation/Ra0.25_th25.toml", 0.75: "cases/validation/Ra0.75_th25.toml"}
SWEEP_THETAS = (22.0, 22.2, 22.4, 23.0, 24.0, 25.0, 26.0, 27.0, 28.0)  # 22.2, 22.4: the DEM's theta_stop
SWEEP_HOLD_UPS = tuple(float(x) for x in np.geomspace(1.5, 40.0, 24))
PROBE_HOLD_UP = 0.1     # d: below the sweep, a tenth of a grain, to test for a thickness limit at all
BISECT_TOL = 0.005      # d of hold-up
LINE_THETAS = (23.0, 25.0, 27.0)  # slopes drawn as lines in panel (a): those of the DEM runs
SUMMARY_KEYS = ("theta_deg", "R_a", "h_over_d", "u_mean", "u_s", "hold_up")


class ReportError(Exception):
    """Bad input: the message names the file and what is wrong with it."""


# ---- the paper's h_stop law and Pouliquen's beta, read from the C++ sources ------------------
def read_hstop_parameters(root=ROOT):
    """A, theta1, theta2 of HstopParameters (the paper's eq. 2.2 as basalt implements it)."""
    path = root / "continuum" / "include" / "basalt" / "continuum" / "closures.hpp"
    try:
        text = path.read_text()
    except OSError as e:
        raise ReportError(f"{path}: cannot read ({e.strerror})") from None
    m = re.search(r"struct\s+HstopParameters\s*\{\s*double\s+A\s*=\s*([0-9.eE+-]+)\s*,\s*theta1_deg\s*=\s*"
                  r"([0-9.eE+-]+)\s*,\s*theta2_deg\s*=\s*([0-9.eE+-]+)\s*;", text)
    if not m:
        raise ReportError(f"{path}: struct HstopParameters {{ double A = ..., theta1_deg = ..., "
                          "theta2_deg = ...; }} not found")
    return {"A": float(m.group(1)), "theta1_deg": float(m.group(2)), "theta2_deg": float(m.group(3))}


def read_pouliquen_beta(root=ROOT):
    """beta of the flow rule Fr = beta h/h_stop in PouliquenForterreFriction, or None if absent."""
    path = root / "continuum" / "include" / "basalt" / "continuum" / "shallow_friction.hpp"
    try:
        text = path.read_text()
    except OSError:
        return None
    m = re.search(r"struct\s+PouliquenForterreFriction\s*\{(.*?)\n\};", text, re.S)
    b = re.search(r"double\s+beta\s*=\s*([0-9.eE+-]+)\s*;", m.group(1)) if m else None
    return float(b.group(1)) if b else None


def hstop_paper(theta_deg, p):
    """h_stop/d of the paper's eq. 2.2: A (tan th2 - tan th)/(tan th - tan th1); inf at or below
    theta1, 0 at or above theta2 (continuum/src/closures.cpp, hstop_over_d)."""
    t = math.tan(math.radians(theta_deg))
    t1, t2 = math.tan(math.radians(p["theta1_deg"])), math.tan(math.radians(p["theta2_deg"]))
    if t <= t1:
        return math.inf
    if t >= t2:
        return 0.0
    return p["A"] * (t2 - t) / (t - t1)


def theta_stop_paper(h_over_d, p):
    t1, t2 = math.tan(math.radians(p["theta1_deg"])), math.tan(math.radians(p["theta2_deg"]))
    return math.degrees(math.atan((p["A"] * t2 + h_over_d * t1) / (h_over_d + p["A"])))


def froude(u_mean, h_over_d, theta_deg):
    """Fr = u_mean / sqrt(h cos theta), u in sqrt(g d), h in d."""
    if not (math.isfinite(u_mean) and math.isfinite(h_over_d) and h_over_d > 0):
        raise ValueError(f"Froude number needs a finite u_mean and h > 0 (got u_mean = {u_mean}, h = {h_over_d})")
    c = math.cos(math.radians(theta_deg))
    if not c > 0:
        raise ValueError(f"Froude number needs 0 <= theta < 90 deg, got {theta_deg}")
    return u_mean / math.sqrt(h_over_d * c)


# ---- stored DEM data ----------------------------------------------------------------------------
def _read_json(path):
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        raise ReportError(f"{path}: missing") from None
    except OSError as e:
        raise ReportError(f"{path}: cannot read ({e.strerror})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ReportError(f"{path}: not valid JSON ({e.msg} at line {e.lineno})") from None
    if not isinstance(data, dict):
        raise ReportError(f"{path}: expected a JSON object")
    return data


def _number(data, key, path, positive=False):
    v = data.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ReportError(f"{path}: key '{key}' must be a finite number, got {json.dumps(v)}")
    if positive and not v > 0:
        raise ReportError(f"{path}: key '{key}' must be > 0, got {v}")
    return float(v)


def read_dem_summary(path):
    """One stored DEM run: its scene and flow, and Fr; ReportError naming the file if bad."""
    path = Path(path)
    s = _read_json(path)
    run = {k: _number(s, k, path, positive=k in ("h_over_d", "hold_up")) for k in SUMMARY_KEYS}
    run["summary"] = s
    run["name"] = path.parent.parent.name
    run["path"] = path
    case = path.parent.parent / "case.toml"
    try:
        with open(case, "rb") as f:
            kind = tomllib.load(f).get("base", {}).get("kind")
    except FileNotFoundError:
        raise ReportError(f"{case}: missing (it says whether the base is a lattice or random)") from None
    except tomllib.TOMLDecodeError as e:
        raise ReportError(f"{case}: not valid TOML ({e})") from None
    if kind not in ("lattice", "random", "flat"):
        raise ReportError(f"{case}: [base] kind must be lattice, random or flat, got {kind!r}")
    run["base"] = kind
    run["case_file"] = case
    run["Fr"] = froude(run["u_mean"], run["h_over_d"], run["theta_deg"])
    return run


def read_dem_runs(data_dir):
    data_dir = Path(data_dir)
    if not data_dir.is_dir():
        raise ReportError(f"{data_dir}: not a directory of stored validation runs")
    dirs = sorted(d for d in data_dir.iterdir() if d.is_dir())
    runs = [read_dem_summary(d / "dem" / "summary.json") for d in dirs]
    if not runs:
        raise ReportError(f"{data_dir}: no stored validation run (<case>/dem/summary.json)")
    return runs


def read_hstop_runs(hstop_dir, cases_dir):
    """Every stored DEM h_stop run with found = true, with its size spread and hold time read from
    the case file of the same name under cases_dir (cases/hstop/)."""
    hstop_dir = Path(hstop_dir)
    out, not_found = [], []
    for d in sorted(p for p in hstop_dir.iterdir() if p.is_dir()) if hstop_dir.is_dir() else []:
        f = d / "hstop.json"
        if not f.exists():
            continue
        j = _read_json(f)
        if j.get("found") is not True:
            not_found.append(d.name)
            continue
        run = {"name": d.name, "path": f, "theta_stop_deg": _number(j, "theta_stop_deg", f),
               "h_stop_over_d": _number(j, "h_stop_over_d", f, positive=True)}
        case = Path(cases_dir) / f"{d.name}.toml"
        run["spread"] = run["hold_time"] = run["R_a"] = None
        if case.exists():
            try:
                with open(case, "rb") as fh:
                    c = tomllib.load(fh)
            except tomllib.TOMLDecodeError as e:
                raise ReportError(f"{case}: not valid TOML ({e})") from None
            run["spread"] = c.get("particles", {}).get("size_spread", 0.1)
            run["hold_time"] = c.get("hstop", {}).get("hold_time", 1.0)
            run["R_a"] = c.get("base", {}).get("roughness")
            run["case_file"] = case
        out.append(run)
    return out, not_found


# ---- h_stop from a sweep --------------------------------------------------------------------------
def bracket_thinnest(hold_ups, statuses):
    """The thinnest steady layer of a thickness sweep at one setting.

    Returns a dict: kind = 'none' (no converged point), 'below_sweep' (the thinnest point
    converges: no limit within the sweep), or 'bracketed' with lo (the thickest point without a
    steady solution below the block of converged points that reaches the thickest point) and hi
    (the thinnest point of that block); 'gaps' counts converged points below lo (a non-monotone
    sweep). A sweep whose thickest point does not converge counts as 'none' above it.
    """
    order = np.argsort(np.asarray(hold_ups, dtype=float))
    h = np.asarray(hold_ups, dtype=float)[order]
    ok = np.asarray([s == "converged" for s in statuses])[order]
    if not ok.any():
        return {"kind": "none"}
    if not ok[-1]:
        return {"kind": "none_thick", "thickest_ok": float(h[ok][-1])}
    i = len(ok) - 1
    while i > 0 and ok[i - 1]:
        i -= 1
    if i == 0:
        return {"kind": "below_sweep", "hi": float(h[0])}
    return {"kind": "bracketed", "lo": float(h[i - 1]), "hi": float(h[i]), "gaps": int(ok[:i].sum())}


def bisect_thinnest(steady, lo, hi, tol=BISECT_TOL):
    """steady(x) -> solution or None; lo unsteady, hi steady. Returns (x, solution) at the
    thinnest steady x found, within tol of the threshold."""
    sol_hi = steady(hi)
    if sol_hi is None:
        raise RuntimeError(f"bisection: the upper end {hi} has no steady solution")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        s = steady(mid)
        if s is None:
            lo = mid
        else:
            hi, sol_hi = mid, s
    return hi, sol_hi


# ---- continuum models (need the compiled module) ---------------------------------------------
def _basalt():
    try:
        import basalt  # noqa: PLC0415
    except ImportError as e:
        raise ReportError(f"the compiled module basalt is not importable ({e}): run with "
                          "PYTHONPATH=build/python after building") from None
    return basalt


def _table(t):
    return t if isinstance(t, dict) else {k: t[k].to_numpy() for k in t}


def solve_or_none(case_path, model, theta_deg, hold_up):
    """Summary of a steady solution, or None with the reason as second value."""
    b = _basalt()
    case = b.load_case(str(case_path), **{"flow.theta_deg": float(theta_deg),
                                          "continuum.hold_up_over_d": float(hold_up)})
    try:
        return b.solve(case, model).summary, ""
    except b.NoSteadyFlow as e:
        return None, str(e)
    except RuntimeError as e:
        return None, f"solver failure: {e}"


def model_sweeps(root=ROOT, thetas=SWEEP_THETAS, hold_ups=SWEEP_HOLD_UPS):
    """{(model, R_a): table} of basalt.sweep over hold_up (continuation, thin to thick) and theta."""
    b = _basalt()
    out = {}
    for ra, rel in MODEL_BASES.items():
        case = b.load_case(str(root / rel))
        for m in MODELS:
            t = _table(b.sweep(case, axes={"hold_up_over_d": list(hold_ups), "theta_deg": list(thetas)},
                               models=[m], threads=1))
            out[(m, ra)] = t
    return out


def implied_hstop(sweeps, root=ROOT, probe=PROBE_HOLD_UP):
    """{(model, R_a, theta): record} of the thinnest steady layer, refined by bisection."""
    res = {}
    for (m, ra), t in sweeps.items():
        case_path = root / MODEL_BASES[ra]
        for th in sorted(set(float(x) for x in t["theta_deg"])):
            sel = np.asarray(t["theta_deg"], dtype=float) == th
            hu = np.asarray(t["hold_up_over_d"], dtype=float)[sel]
            st = list(np.asarray(t["status"])[sel])
            msgs = [str(x) for x, s in zip(np.asarray(t["message"])[sel], st) if s != "converged"]
            br = bracket_thinnest(hu, st)
            rec = {"kind": br["kind"], "n_steady": sum(s == "converged" for s in st), "n": len(st),
                   "n_failed": sum(s == "failed" for s in st), "reason": msgs[0] if msgs else ""}

            def steady(x, m=m, th=th):
                return solve_or_none(case_path, m, th, x)[0]

            if br["kind"] == "below_sweep":
                s, why = solve_or_none(case_path, m, th, probe)
                if s is not None:
                    rec.update(kind="no_limit", probe=probe, h_probe=s["h_over_d"])
                else:
                    br = {"kind": "bracketed", "lo": probe, "hi": br["hi"], "gaps": 0}
                    rec["reason"] = why
            if br["kind"] == "bracketed":
                x, s = bisect_thinnest(steady, br["lo"], br["hi"])
                rec.update(kind="bracketed", hold_up=x, h=float(s["h_over_d"]), gaps=br["gaps"],
                           sweep_lo=br["lo"], sweep_hi=br["hi"])
            res[(m, ra, th)] = rec
    return res


def slope_window(model, ra, hold_up, root=ROOT, lo=19.0, hi=32.0, step=0.5, tol=0.005):
    """(lowest, highest) slope with a steady solution at this hold-up, each bisected to tol."""
    case_path = root / MODEL_BASES[ra]
    grid = np.arange(lo, hi + 1e-9, step)
    ok = [solve_or_none(case_path, model, th, hold_up)[0] is not None for th in grid]
    if not any(ok):
        return None
    i0 = ok.index(True)
    i1 = len(ok) - 1 - ok[::-1].index(True)

    def edge(a, b):  # a steady, b not: the threshold between them
        while abs(b - a) > tol:
            mid = 0.5 * (a + b)
            if solve_or_none(case_path, model, mid, hold_up)[0] is not None:
                a = mid
            else:
                b = mid
        return a

    low = edge(grid[i0], grid[i0 - 1]) if i0 > 0 else None
    high = edge(grid[i1], grid[i1 + 1]) if i1 < len(grid) - 1 else None
    return low, high


def models_at_dem_scenes(runs):
    """Each model on each DEM run's own case file (case.toml beside it), with the DEM's hold-up."""
    out = {}
    for r in runs:
        for m in MODELS:
            s, why = solve_or_none(r["case_file"], m, r["theta_deg"], r["hold_up"])
            rec = {"ok": s is not None, "reason": why}
            if s is not None:
                rec.update(u_mean=float(s["u_mean"]), h=float(s["h_over_d"]),
                           Fr=froude(float(s["u_mean"]), float(s["h_over_d"]), r["theta_deg"]))
                stored = r["path"].parent.parent / m / "summary.json"
                if stored.exists():
                    try:
                        u0 = float(json.loads(stored.read_text())["u_mean"])
                        rec["stored_u_mean"] = u0
                    except (ValueError, KeyError, TypeError):
                        pass
            out[(r["name"], m)] = rec
    return out


# ---- formatting ------------------------------------------------------------------------------------
def fnum(x, digits):
    if x is None or not math.isfinite(x):
        raise ValueError(f"refusing to write a non-finite number ({x})")
    return f"{x:.{digits}f}"


def pct(x):
    return f"{100 * x:+.1f} %"


def dem_table(runs, at_scene, hp):
    """Markdown rows of the DEM points with each model's Fr at the same scene."""
    lines = ["| case | base | θ (°) | R_a | h/d | hold-up/d | u_mean | u_s | Fr (DEM) | h/h_stop,paper "
             "| Fr nonlocal | error | Fr column | error |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        hs = hstop_paper(r["theta_deg"], hp)
        cells = [r["name"], r["base"], f"{r['theta_deg']:g}", fnum(r["R_a"], 3), fnum(r["h_over_d"], 2),
                 fnum(r["hold_up"], 3), fnum(r["u_mean"], 3), fnum(r["u_s"], 3), fnum(r["Fr"], 3),
                 fnum(r["h_over_d"] / hs, 2) if math.isfinite(hs) and hs > 0 else "below θ1"]
        for m in MODELS:
            rec = at_scene.get((r["name"], m))
            if rec and rec["ok"]:
                cells += [fnum(rec["Fr"], 3), pct(rec["Fr"] / r["Fr"] - 1)]
            else:
                cells += ["no steady flow", "–"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def hstop_cell(rec):
    if rec is None:
        return "–"
    k = rec["kind"]
    if k == "bracketed":
        return f"{fnum(rec['h'], 2)} (hold-up {fnum(rec['hold_up'], 2)})"
    if k == "no_limit":
        return f"none: steady down to hold-up {rec['probe']:g}"
    if k == "none_thick":
        return "no steady flow at the thickest layers"
    r = rec["reason"]
    if "onset" in r or "at or below mu_s" in r:
        return "no flow at any thickness (below onset)"
    if "slip" in r:
        return "no steady flow at any thickness (its slip law has no steady solution)"
    if "accelerat" in r:
        return "no steady flow at any thickness (accelerates)"
    return "no steady flow at any thickness"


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


# ---- figure ---------------------------------------------------------------------------------------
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
    dem_m = ("s", "D", "P", "v")
    for i, r in enumerate(hstop_runs):
        sp = f"±{100 * r['spread']:.0f} % sizes" if r["spread"] is not None else "size spread not stated"
        ht = f", {r['hold_time']:g} s holds" if r["hold_time"] is not None else ""
        ra = f"$R_a$ = {r['R_a']:g}, " if r["R_a"] is not None else ""
        bx.plot([r["theta_stop_deg"]], [r["h_stop_over_d"]], dem_m[i % 4], color="C2", ms=8, mec="k",
                label=f"DEM h_stop ({ra}{sp}{ht})")
    bx.set_yscale("log")
    bx.set_ylim(0.5, 100)
    bx.set_xlim(19.5, 30)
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


# ---- report --------------------------------------------------------------------------------------
def rel(p, root=ROOT):
    try:
        return str(Path(p).resolve().relative_to(root))
    except ValueError:
        return Path(p).name


def spread_text(hstop_runs):
    """What the h_stop runs' case files say of their size distribution."""
    parts = []
    for r in hstop_runs:
        sp = r["spread"]
        if sp is None:
            parts.append(f"{r['name']}: no case file under `cases/hstop/`, size spread not stated")
        else:
            parts.append(f"{r['name']}: diameters uniform in [{1 - sp:g} d, {1 + sp:g} d] (±{100 * sp:g} %"
                         + (", broader than the validation runs' ±10 %" if sp > 0.1 else "") + ")")
    return "Sizes, from their case files under `cases/hstop/`: " + "; ".join(parts) + "." if parts else ""


def write_report(out, fig_path, runs, hstop_runs, hstop_not_found, at_scene, hs_model, windows,
                 sweeps, hp, beta, version):
    errs = {m: [at_scene[(r["name"], m)]["Fr"] / r["Fr"] - 1 for r in runs if at_scene[(r["name"], m)]["ok"]]
            for m in MODELS}
    stored_dev = max((abs(rec["u_mean"] / rec["stored_u_mean"] - 1) for rec in at_scene.values()
                      if rec["ok"] and "stored_u_mean" in rec), default=None)
    L = []
    L.append("# The flow rule and h_stop(θ): continuum models against the DEM")
    L.append("")
    L.append(f"![Flow rule and h_stop against the DEM]({os.path.relpath(Path(fig_path).resolve(), out.parent.resolve())})")
    L.append("")
    L.append("Made by `scripts/flow_rule_report.py` (test: `tests/scripts/test_flow_rule_report.py`):")
    L.append("")
    L.append("    PYTHONPATH=build/python /usr/bin/python3 scripts/flow_rule_report.py --out docs/flow_rule.md --figures docs/figures")
    L.append("")
    L.append(f"with basalt {version}. Units: lengths in d, velocities in √(gd); the Froude number is "
             "Fr = ū/√(h cos θ), with h the layer's thickness `h_over_d` of summary.json.")
    L.append("")
    L.append("## What is plotted")
    L.append("")
    L.append(f"- **DEM, flowing layers**: every stored validation run, `cases/reference/validation/<case>/dem/summary.json` "
             f"({len(runs)} runs; the base kind from `case.toml` beside it), at its own Fr and h/h_stop,paper(θ).")
    dem_h = ", ".join(f"`cases/reference/hstop/{r['name']}/hstop.json`" for r in hstop_runs)
    L.append(f"- **DEM, h_stop**: every stored h_stop run with `found = true`: {dem_h}. "
             + spread_text(hstop_runs)
             + " h_stop is 2 z_com, the thickness of a uniform layer (docs/dem.md §8)."
             + (f" Runs without a stop found: {', '.join(hstop_not_found)}." if hstop_not_found else "")
             + " On the same base with ±10 % sizes the layer crystallises and was still flowing at 19.7° "
             "with h ≈ 5.5 d, far below the paper's curve; that run has no hstop.json and is not plotted (docs/dem.md §8).")
    L.append(f"- **The paper's h_stop law** (eq. 2.2) as the code implements it: h_stop/d = A (tan θ2 − tan θ)/(tan θ − tan θ1) "
             f"with A = {hp['A']:g}, θ1 = {hp['theta1_deg']:g}°, θ2 = {hp['theta2_deg']:g}° "
             "(`HstopParameters` in `continuum/include/basalt/continuum/closures.hpp`, `hstop_over_d` in "
             "`continuum/src/closures.cpp`; docs/local_model.md).")
    if beta is not None:
        L.append(f"- **Pouliquen's flow rule** Fr = β h/h_stop(θ) with β = {beta:g}, the glass-bead value the shallow "
                 "model's friction law uses (`PouliquenForterreFriction` in `continuum/include/basalt/continuum/shallow_friction.hpp`, "
                 "docs/shallow.md); a reference, not fitted to basalt's DEM. The repository gives no offset γ of the form "
                 "Fr = β h/h_stop − γ (the `gamma` there is the exponent of the law's intermediate branch), so the line has none.")
    nth = len(SWEEP_THETAS)
    L.append(f"- **Models**: `basalt.sweep` of `hold_up_over_d` over {len(SWEEP_HOLD_UPS)} values from "
             f"{SWEEP_HOLD_UPS[0]:g} d to {SWEEP_HOLD_UPS[-1]:g} d (geometric) at θ = "
             f"{', '.join(f'{t:g}' for t in SWEEP_THETAS)}° ({nth} slopes), for `nonlocal` and `column` with the case "
             "files' default settings (the column on its calibrated wall) on the lattices "
             + " and ".join(f"R_a = {ra:g} (`{p}`)" for ra, p in MODEL_BASES.items())
             + f". Panel (a) draws θ = {', '.join(f'{t:g}' for t in LINE_THETAS)}°. Each model's h_stop is its thinnest "
             f"steady layer at that slope: bracketed by the sweep, then bisected with `basalt.solve` to {BISECT_TOL:g} d "
             f"of hold-up; where the thinnest swept layer is steady, a layer of hold-up {PROBE_HOLD_UP:g} d is "
             "solved too, and if that is steady too the model has no thickness limit at that slope.")
    L.append("- **Models at the DEM's scenes**: each model solved on the `case.toml` of each DEM run with the "
             "DEM's hold-up (as the stored comparisons do); its Fr uses its own h and ū."
             + (" Its ū reproduces the stored comparisons (`<case>/<model>/summary.json`) "
                + ("exactly." if stored_dev == 0 else f"to a relative {stored_dev:.1e}.") if stored_dev is not None else "")
             + " The DEM's h is the top of its 1 d-bin profile (h/d = 21.5, 22.5, ...): ±0.5 d, i.e. about ±1 % in its Fr.")
    L.append("")
    L.append("## The DEM's flowing layers and the models at the same scene")
    L.append("")
    L.append("Error: Fr of the model over Fr of the DEM, minus one. h_stop,paper is eq. 2.2 at the run's slope.")
    L.append("")
    L += dem_table(runs, at_scene, hp)
    L.append("")
    for m in MODELS:
        e = np.array(errs[m])
        L.append(f"- {m}: {len(e)} of {len(runs)} scenes steady; error {pct(e.min())} to {pct(e.max())}, "
                 f"mean {pct(e.mean())}, mean |error| {100 * np.abs(e).mean():.1f} %, within 10 % on "
                 f"{int((np.abs(e) <= 0.10).sum())} of {len(e)}.")
    L.append("")
    L.append("## h_stop per slope")
    L.append("")
    L.append("h/d of the thinnest steady layer (its hold-up in brackets). DEM: the stored h_stop runs at their θ_stop.")
    L.append("")
    thetas = sorted(set(SWEEP_THETAS))
    L.append("| θ (°) | paper eq. 2.2 | DEM | nonlocal, R_a = 0.25 | nonlocal, R_a = 0.75 | column, R_a = 0.25 | column, R_a = 0.75 |")
    L.append("|---|---|---|---|---|---|---|")
    for th in thetas:
        dem = [r for r in hstop_runs if abs(r["theta_stop_deg"] - th) < 1e-9]
        dcell = "; ".join(f"{fnum(r['h_stop_over_d'], 2)} ({r['hold_time']:g} s holds)" if r["hold_time"] is not None
                          else fnum(r["h_stop_over_d"], 2) for r in dem) or "–"
        cells = [f"{th:g}", fnum(hstop_paper(th, hp), 2), dcell]
        for m in MODELS:
            for ra in MODEL_BASES:
                cells.append(hstop_cell(hs_model.get((m, ra, th))))
        L.append("| " + " | ".join(cells) + " |")
    L.append("")
    for (m, ra), w in sorted(windows.items()):
        if w is None:
            continue
        lo = f"{w[0]:.2f}°" if w[0] is not None else "below the scan"
        hi = f"{w[1]:.2f}°" if w[1] is not None else "above the scan"
        L.append(f"- {m} on R_a = {ra:g}: steady from θ = {lo} to {hi} at hold-up {w[2]:g} d (bisected to 0.005°).")
    L.append("")
    L.append("## What the figure shows")
    L.append("")
    L += findings(runs, hstop_runs, at_scene, hs_model, windows, hp, beta, errs, sweeps)
    L.append("")
    text = "\n".join(L) + "\n"
    if re.search(r"\b(nan|inf)\b", text, re.I):
        raise RuntimeError("the report would contain a NaN or infinity; nothing written")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    return text


def collapse_fit(t, hp, x_range=(2.0, 12.0), x_at=6.0):
    """Least-squares Fr = b x - g over the converged points of a sweep table with x = h/h_stop,paper
    in x_range, over every slope: (b, g, largest |residual|/Fr, (lowest, highest Fr at x_at over
    the slopes, their slopes)); None without enough points."""
    th = np.asarray(t["theta_deg"], dtype=float)
    ok = np.asarray(t["status"]) == "converged"
    h = np.asarray(t["h_over_d"], dtype=float)[ok]
    u = np.asarray(t["u_mean"], dtype=float)[ok]
    th = th[ok]
    x = h / np.array([hstop_paper(a, hp) for a in th])
    fr = u / np.sqrt(h * np.cos(np.radians(th)))
    s = (x >= x_range[0]) & (x <= x_range[1])
    if s.sum() < 3:
        return None
    A = np.vstack([x[s], -np.ones(s.sum())]).T
    (b, g), *_ = np.linalg.lstsq(A, fr[s], rcond=None)
    at = []
    for a in sorted(set(th)):
        k = th == a
        o = np.argsort(x[k])
        if x[k].min() <= x_at <= x[k].max():
            at.append((float(np.interp(x_at, x[k][o], fr[k][o])), a))
    return float(b), float(g), float(np.max(np.abs(A @ [b, g] - fr[s]) / fr[s])), (min(at), max(at)) if at else None


def findings(runs, hstop_runs, at_scene, hs_model, windows, hp, beta, errs, sweeps=None):
    B = []
    parts = []
    for m in MODELS:
        e = np.array(errs[m])
        worst = max((r for r in runs if at_scene[(r["name"], m)]["ok"]),
                    key=lambda r: abs(at_scene[(r["name"], m)]["Fr"] / r["Fr"] - 1))
        we = at_scene[(worst["name"], m)]["Fr"] / worst["Fr"] - 1
        parts.append(f"{m} within 10 % on {int((np.abs(e) <= 0.10).sum())} of {len(e)} (mean |error| "
                     f"{100 * np.abs(e).mean():.1f} %, largest {worst['name']} {pct(we)})")
    B.append("- **Flow rule at the DEM's scenes**: " + "; ".join(parts) + ".")
    frs = [r["Fr"] for r in runs]
    xs = [r["h_over_d"] / hstop_paper(r["theta_deg"], hp) for r in runs]
    line = (f" Pouliquen's glass-bead line Fr = {beta:g} h/h_stop gives {beta * min(xs):.2f}–{beta * max(xs):.2f} there: "
            f"the DEM layers are {min(f / (beta * x) for f, x in zip(frs, xs)):.1f}–{max(f / (beta * x) for f, x in zip(frs, xs)):.1f} "
            "times faster, and the spread at one h/h_stop is set by the base roughness (slip), which Pouliquen's scaling does not carry."
            if beta is not None else "")
    B.append(f"- **DEM flowing layers** lie at h/h_stop,paper = {min(xs):.1f}–{max(xs):.1f} with Fr = {min(frs):.2f}–{max(frs):.2f}."
             + line)
    if sweeps:
        fits = {m: collapse_fit(sweeps[(m, 0.75)], hp) for m in MODELS if (m, 0.75) in sweeps}
        fits = {m: f for m, f in fits.items() if f}
        if fits:
            B.append("- **On the rough lattice R_a = 0.75 the models nearly follow Pouliquen's scaling**: at "
                     "h/h_stop,paper = 6 their Fr spans "
                     + "; ".join(f"{f[3][0][0]:.2f} ({f[3][0][1]:g}°) to {f[3][1][0]:.2f} ({f[3][1][1]:g}°) for {m}"
                                 for m, f in fits.items() if f[3])
                     + " over the swept slopes, and over h/h_stop = 2–12 (the DEM runs' 3.1–10.4) a line "
                     "Fr = β h/h_stop − γ fits every slope at once with "
                     + "; ".join(f"β = {f[0]:.3f}, γ = {f[1]:.2f} ({m}, largest deviation {100 * f[2]:.0f} %)"
                                 for m, f in fits.items())
                     + (f", against the glass beads' β = {beta:g} and no offset" if beta is not None else "")
                     + ". On R_a = 0.25 the base slips and each slope has its own line, as the DEM points of "
                     "different roughness at one h/h_stop have their own Fr.")
    nl = [(t, r) for (m, ra, t), r in hs_model.items() if m == "nonlocal" and r["kind"] == "bracketed"]
    if nl:
        dev = max(abs(r["h"] / hstop_paper(t, hp) - 1) for t, r in nl)
        B.append(f"- **nonlocal, h_stop**: its thinnest steady layer is the paper's h_stop to {100 * dev:.1f} % at every slope "
                 "where it flows, on both bases: the model takes eq. 2.2 as its onset condition (`require_onset`, "
                 "continuum/src/local_model.cpp) and so reproduces it by construction, not as a prediction. "
                 + ("On R_a = 0.25 it has no steady flow at 28° at any thickness (the base slips and its slip law has no steady solution)."
                    if hs_model.get(("nonlocal", 0.25, 28.0), {}).get("kind") in ("none",) else ""))
    cw = [(ra, windows.get(("column", ra))) for ra in MODEL_BASES]
    cw = [(ra, w) for ra, w in cw if w and w[0] is not None]
    if cw:
        nolim = sorted({t for (m, ra, t), r in hs_model.items() if m == "column" and r["kind"] == "no_limit"})
        lims = {(round(w[0], 2), None if w[1] is None else round(w[1], 2)) for ra, w in cw}

        def window_text(w):
            return (f"from {w[0]:.2f}° (tan θ at the jamming end of the kinetic-theory friction)"
                    + (f" to {w[1]:.2f}° (above it the calibrated wall's slip law has no steady solution)"
                       if w[1] is not None else ""))
        where = ("on both bases " + window_text(cw[0][1]) if len(lims) == 1 and len(cw) == len(MODEL_BASES)
                 else "; ".join(f"on R_a = {ra:g} " + window_text(w) for ra, w in cw))
        B.append(f"- **column, h_stop**: it has **no thickness limit**: at every swept slope where it flows "
                 f"({', '.join(f'{t:g}' for t in nolim)}°) a layer of hold-up {PROBE_HOLD_UP:g} d is steady, on both bases. "
                 f"Its limits are slopes only, {where}. The paper's h_stop at {cw[0][1][0]:.2f}° is "
                 f"{hstop_paper(cw[0][1][0], hp):.1f} d; the column has no h_stop curve to compare with it.")
    for r in hstop_runs:
        th_p = theta_stop_paper(r["h_stop_over_d"], hp)
        B.append(f"- **DEM h_stop** ({r['name']}): θ_stop = {r['theta_stop_deg']:g}° at h = {r['h_stop_over_d']:.2f} d, "
                 f"{th_p - r['theta_stop_deg']:.1f}° below the paper's {th_p:.1f}° for that thickness (eq. 2.2 gives "
                 f"{hstop_paper(r['theta_stop_deg'], hp):.1f} d at {r['theta_stop_deg']:g}°); the nonlocal model's h_stop there is "
                 "the paper's, and the column would flow at this slope at any thickness"
                 + (" (its onset is " + f"{windows[('column', 0.75)][0]:.2f}°)" if windows.get(("column", 0.75)) and windows[("column", 0.75)][0] is not None else "")
                 + ".")
        break
    return B


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="docs/flow_rule.md", help="the Markdown report")
    ap.add_argument("--figures", default="docs/figures", help="folder for flow_rule_vs_dem.png")
    ap.add_argument("--data", default=str(ROOT / "cases" / "reference" / "validation"), help="stored validation runs")
    ap.add_argument("--hstop", default=str(ROOT / "cases" / "reference" / "hstop"), help="stored DEM h_stop runs")
    a = ap.parse_args(argv)
    try:
        hp = read_hstop_parameters()
        beta = read_pouliquen_beta()
        runs = read_dem_runs(a.data)
        hstop_runs, not_found = read_hstop_runs(a.hstop, ROOT / "cases" / "hstop")
        b = _basalt()
        # the script's eq. 2.2 must be the module's (the nonlocal summary reports its h_stop)
        s, _ = solve_or_none(ROOT / MODEL_BASES[0.25], "nonlocal", 25.0, 12.0)
        if s is None or abs(s["h_stop"] / hstop_paper(25.0, hp) - 1) > 1e-9:
            raise ReportError("continuum/include/basalt/continuum/closures.hpp: the h_stop parameters read there "
                              "disagree with the compiled module's (rebuild build/python)")
        at_scene = models_at_dem_scenes(runs)
        sweeps = model_sweeps()
        hs_model = implied_hstop(sweeps)
        windows = {}
        for ra in MODEL_BASES:
            for m, hu in (("column", PROBE_HOLD_UP), ("nonlocal", 12.0)):
                w = slope_window(m, ra, hu)
                windows[(m, ra)] = (w[0], w[1], hu) if w else None
        fig = Path(a.figures) / "flow_rule_vs_dem.png"
        make_figure(fig, runs, hstop_runs, sweeps, hs_model, windows, hp, beta)
        out = Path(a.out)
        write_report(out, fig, runs, hstop_runs, not_found, at_scene, hs_model, windows, sweeps, hp, beta, b.version())
    except ReportError as e:
        print(f"flow_rule_report: error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {a.out} and {Path(a.figures) / 'flow_rule_vs_dem.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
