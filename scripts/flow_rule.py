"""The computations of the flow-rule report (scripts/flow_rule_report.py, docs/flow_rule.md).

The paper's h_stop law and Pouliquen's beta as the C++ sources state them, the Froude number,
the stored DEM runs (validation layers and h_stop runs) read with every bad file named, the
thinnest steady layer of a thickness sweep (bracketed, then bisected), and the continuum models
solved and swept with the compiled module basalt (PYTHONPATH=build/python). Units as in every
basalt file: lengths in d, velocities in sqrt(g d).
"""
import json
import math
import re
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
