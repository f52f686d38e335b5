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

This file is the report and its command line; the computations are in scripts/flow_rule.py and
the figure in scripts/flow_rule_figure.py, beside it.
"""
import argparse
import math
import os
import re
import sys
from pathlib import Path

import numpy as np

# The computations and the figure are modules beside this file, wherever it is run or loaded from.
_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)

from flow_rule import (  # noqa: E402
    BISECT_TOL, LINE_THETAS, MODEL_BASES, MODELS, PROBE_HOLD_UP, ROOT, SWEEP_HOLD_UPS, SWEEP_THETAS,
    ReportError, _basalt, collapse_fit, hstop_paper, implied_hstop, model_sweeps, models_at_dem_scenes,
    read_dem_runs, read_hstop_parameters, read_hstop_runs, read_pouliquen_beta, slope_window, solve_or_none,
    theta_stop_paper)
# the computations this module offered before they moved, for those who import it (its test)
from flow_rule import bisect_thinnest, bracket_thinnest, froude, read_dem_summary  # noqa: E402, F401
from flow_rule_figure import make_figure  # noqa: E402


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
             + " h_stop is 2 z_com, the thickness of a uniform layer (docs/dem-protocols.md, \"h_stop\")."
             + (f" Runs without a stop found: {', '.join(hstop_not_found)}." if hstop_not_found else "")
             + " The ±10 % layer of H = 6 d on the R_a = 0.75 lattice crystallised and was still flowing at 19.5° "
             "when its run ended; that run has no hstop.json and is not plotted (docs/dem-protocols.md, \"h_stop against the paper's master curve\").")
    L.append(f"- **The paper's h_stop law** (eq. 2.2) as the code implements it: h_stop/d = A (tan θ2 − tan θ)/(tan θ − tan θ1) "
             f"with A = {hp['A']:g}, θ1 = {hp['theta1_deg']:g}°, θ2 = {hp['theta2_deg']:g}° "
             "(`HstopParameters` in `continuum/include/basalt/continuum/closures.hpp`, `hstop_over_d` in "
             "`continuum/src/closures.cpp`; docs/local_model.md).")
    if beta is not None:
        L.append(f"- **Pouliquen's flow rule** Fr = β h/h_stop(θ) with β = {beta:g}, the glass-bead value the shallow "
                 "model's friction law uses (`PouliquenForterreFriction` in `continuum/include/basalt/continuum/shallow_friction.hpp`, "
                 "docs/shallow-closures.md); a reference, not fitted to basalt's DEM. The repository gives no offset γ of the form "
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
    if hstop_runs:
        onset = windows.get(("column", 0.75))
        B.append("- **DEM h_stop**, each stored run against the paper's eq. 2.2 at its thickness; the nonlocal model's "
                 "h_stop is the paper's, and the column has none: "
                 + (f"it flows at any thickness from its onset, {onset[0]:.2f}° on R_a = 0.75, and not at all below it"
                    if onset and onset[0] is not None else "it flows at any thickness where it flows at all") + ":")
        B.append("")
        B.append("| run | R_a | sizes | holds | θ_stop (°) | h_stop/d | paper's θ_stop at h_stop (°) | DEM − paper (°) |")
        B.append("|---|---|---|---|---|---|---|---|")
        for r in sorted(hstop_runs, key=lambda r: (r["R_a"] or 0, r["spread"] or 0, r["h_stop_over_d"])):
            th_p = theta_stop_paper(r["h_stop_over_d"], hp)
            sizes = f"±{100 * r['spread']:.0f} %" if r["spread"] is not None else "not stated"
            holds = f"{r['hold_time']:g} s" if r["hold_time"] is not None else "–"
            base = f"{r['R_a']:g}" if r["R_a"] is not None else "–"
            B.append(f"| {r['name']} | {base} | {sizes} | {holds} | {r['theta_stop_deg']:g} | {r['h_stop_over_d']:.2f} | "
                     f"{th_p:.1f} | {r['theta_stop_deg'] - th_p:+.1f} |")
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
