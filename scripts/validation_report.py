#!/usr/bin/python3
"""Tables and figures of the validation campaign (docs/validation-campaign.md) from its stored results.

    /usr/bin/python3 scripts/validation_report.py [--data cases/reference/validation]
                                                  [--figures docs/figures] [--out FILE.md]

Reads every <case>/ under --data (written by scripts/campaign.sh: dem/summary.json,
dem/profile.csv, errors.csv) and writes, as Markdown (stdout or --out):
  1. the DEM's basal quantities per case (u_b/u_s, l_s, u_b/sqrt(T_b), h_b, phi_b, alpha,
     Q_base, D_base) and the regime each case falls in;
  2. the fitted slip law l_s = l_s0 (1 - R_a/R_a_cr) over the theta = 25 deg cases, weighted by
     the profiles' standard errors, with l_s0 either free or the flat run's own l_s;
  3. the error table of every continuum model per case;
and the figures validation_profiles.png (u, phi, T against z for every R_a at 25 deg),
validation_slip.png (u_b/u_s and l_s against R_a with the paper's trends and the fit).

Regimes (the paper's section 3 words, made measurable here): "slip" when u_b/u_s >= 0.15 and
the lowest bin is dilated (phi_b <= 0.85 phi of the bulk), "no-slip" when u_b/u_s < 0.05,
"transition" otherwise. The thresholds are this script's, stated so that a reader can disagree.
"""
import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np


def read_profile(path):
    rows = [l for l in path.read_text().splitlines() if l and not l.startswith("#")]
    reader = csv.DictReader(rows)
    cols = {}
    for r in reader:
        for k, v in r.items():
            cols.setdefault(k, []).append(float(v) if v not in ("", "nan", "-") else math.nan)
    return {k: np.array(v) for k, v in cols.items()}


def read_errors(path):
    rows = [l for l in path.read_text().splitlines() if l and not l.startswith("#")]
    return list(csv.DictReader(rows))


def alpha_fit(p):
    """sqrt(T) = alpha gammadot d over the bulk rows, 4 d above the base to 4 d below the top
    (the paper's eq. 3.2 describes the bulk; the basal layer and the saltating top deviate),
    weighted least squares through the origin."""
    h = p["z_over_d"][p["phi"] >= 0.1].max()
    sel = (p["phi"] >= 0.3) & (p["z_over_d"] >= 4) & (p["z_over_d"] <= h - 4) & (p["gammadot"] > 0)
    x, y = p["gammadot"][sel], np.sqrt(p["T"][sel])
    s = p["T_err"][sel] / (2 * y)
    w = 1 / s**2
    a = np.sum(w * x * y) / np.sum(w * x * x)
    resid = (y - a * x) / s
    dof = max(len(x) - 1, 1)
    err = math.sqrt(1 / np.sum(w * x * x) * max(np.sum(resid**2) / dof, 1.0))
    return a, err


def surface_slip(p):
    """u_b is the lowest bin's velocity, at its centre z_1 (0.5 d): a flow that does not slip at
    z = 0 still moves at gammadot_b z_1 there. Returns z_1 and u(0) = u_b - gammadot_b z_1, the
    velocity extrapolated to the apparent base surface with the bin's own shear rate, with its
    error."""
    z1 = float(p["z_over_d"][0])
    u0 = float(p["u"][0] - p["gammadot"][0] * z1)
    u0_err = math.hypot(p["u_err"][0], z1 * p["gammadot_err"][0]) if "u_err" in p else math.nan
    return z1, u0, u0_err


def classify(s, p):
    """The paper's three regimes. No-slip: the velocity at the base surface, extrapolated from the
    lowest bin with its own shear rate, u(0) = u_b - gammadot_b z_1, is below 2 % of u_s (u_b
    itself is measured at the bin centre z_1 = 0.5 d, where a flow that does not slip still moves
    at gammadot_b z_1). Slip: u_b/u_s >= 0.15 over a dilated lowest bin (phi_b <= 0.85 phi_bulk).
    Anything between is the transition."""
    bulk = (p["z_over_d"] >= 4) & (p["z_over_d"] <= p["z_over_d"].max() - 4)
    phi_bulk = float(np.nanmean(p["phi"][bulk])) if bulk.any() else math.nan
    ratio = s["u_b_over_u_s"]
    u0_ratio = surface_slip(p)[1] / p["u"][-1]
    dilated = s["phi_b"] <= 0.85 * phi_bulk
    if ratio >= 0.15 and dilated:
        return "slip", phi_bulk
    if u0_ratio < 0.02:
        return "no-slip", phi_bulk
    return "transition", phi_bulk


def kinematic_regime(u_b_over_u_s, u0_over_u_s):
    """classify()'s thresholds on the velocities alone (slip: u_b/u_s >= 0.15; no-slip: u(0)/u_s
    < 0.02; else transition), for the continuum models, whose lowest bin does not dilate (the
    DEM's regimes are the same with or without classify()'s dilation test)."""
    if u_b_over_u_s >= 0.15:
        return "slip"
    if u0_over_u_s < 0.02:
        return "no-slip"
    return "transition"


def model_regimes(d):
    """Each stored continuum model's regime from its own profile: u(0) at z = 0, u_b, u_s."""
    out = {}
    for m in ("local", "local_basal", "column", "nonlocal"):
        if not (d / m / "summary.json").exists():
            continue
        ms = json.loads((d / m / "summary.json").read_text())
        mp = read_profile(d / m / "profile.csv")
        if not ms.get("u_s") or not len(mp.get("u", [])):
            continue
        out[m] = kinematic_regime(ms["u_b_over_u_s"], mp["u"][0] / ms["u_s"])
    return out


def load(data):
    cases = []
    for d in sorted(Path(data).iterdir()):
        dem = d / "dem" if (d / "dem").is_dir() else d
        if not (dem / "summary.json").exists():
            continue
        s = json.loads((dem / "summary.json").read_text())
        p = read_profile(dem / "profile.csv")
        run = json.loads((dem / "run.json").read_text()) if (dem / "run.json").exists() else {}
        err = read_errors(d / "errors.csv") if (d / "errors.csv").exists() else []
        # l_s's error from u_b's and gammadot_b's (lowest bin), first order
        i0 = 0
        ls_err = s["l_s"] * math.hypot(p["u_err"][i0] / p["u"][i0], p["gammadot_err"][i0] / p["gammadot"][i0])
        ratio_err = s["u_b_over_u_s"] * math.hypot(p["u_err"][i0] / p["u"][i0], p["u_err"][-1] / p["u"][-1])
        # the slip length at the base surface, u(0)/(gammadot_b d) = l_s - z_1/d
        z1, u0, u0_err = surface_slip(p)
        ls_z0 = u0 / s["gammadot_b"]
        ls_z0_err = math.hypot(u0_err / s["gammadot_b"], ls_z0 * p["gammadot_err"][i0] / s["gammadot_b"])
        a, a_err = alpha_fit(p)
        regime, phi_bulk = classify(s, p)
        import tomllib
        case = tomllib.loads((d / "case.toml").read_text()) if (d / "case.toml").exists() else {}
        # the lattice (and flat) series at H = 20 d is what the slip-law fit and the roughness
        # figures describe; random bases and other depths are tabulated beside it
        kind = case.get("base", {}).get("kind", "lattice")
        series = kind != "random" and abs(case.get("flow", {}).get("H_over_d", 20.0) - 20.0) < 1e-9
        cases.append(dict(name=d.name, s=s, p=p, run=run, errors=err, ls_err=ls_err, kind=kind,
                          model_regimes=model_regimes(d),
                          series=series,
                          ratio_err=ratio_err, alpha=a, alpha_err=a_err, regime=regime,
                          phi_bulk=phi_bulk, z1=z1, u0=u0, u0_err=u0_err, ls_z0=ls_z0,
                          ls_z0_err=ls_z0_err))
    return cases


def slip_at_bin_centre(c):
    return c["s"]["l_s"], c["ls_err"]


def slip_at_surface(c):
    return c["ls_z0"], c["ls_z0_err"]


def fit_slip(cases, l0_fixed=None, slip=slip_at_bin_centre):
    """Weighted linear least squares of l_s = l0 - (l0/Ra_cr) R_a over cases with l_s > 0;
    slip(case) gives the slip length and its error (default: the paper's l_s = u_b/(gammadot_b d))."""
    R = np.array([c["s"]["R_a"] for c in cases])
    L = np.array([slip(c)[0] for c in cases])
    S = np.array([max(slip(c)[1], 1e-3) for c in cases])
    w = 1 / S**2
    if l0_fixed is None:
        A = np.vstack([np.ones_like(R), R]).T
        cov = np.linalg.inv(A.T @ (A * w[:, None]))
        coef = cov @ (A.T @ (w * L))
        chi2 = float(np.sum(w * (L - A @ coef) ** 2))
        dof = len(R) - 2
        cov = cov * max(chi2 / max(dof, 1), 1.0)
        l0, slope = coef
        rcr = -l0 / slope
        # delta method for Ra_cr = -l0/slope
        g = np.array([-1 / slope, l0 / slope**2])
        rcr_err = math.sqrt(g @ cov @ g)
        return dict(l0=l0, l0_err=math.sqrt(cov[0, 0]), rcr=rcr, rcr_err=rcr_err, chi2=chi2, dof=dof)
    # l0 fixed: l_s = l0 (1 - R/Rcr) -> (l0 - l_s) = (l0/Rcr) R, one parameter k = l0/Rcr
    y = l0_fixed - L
    k = np.sum(w * R * y) / np.sum(w * R * R)
    chi2 = float(np.sum(w * (y - k * R) ** 2))
    dof = len(R) - 1
    k_err = math.sqrt(max(chi2 / max(dof, 1), 1.0) / np.sum(w * R * R))
    return dict(l0=l0_fixed, l0_err=0.0, rcr=l0_fixed / k, rcr_err=l0_fixed * k_err / k**2, chi2=chi2, dof=dof)


def paper_l_s0(theta_deg, mu_pw=0.5):
    """The paper's flat-base slip length (eq. 3.5 with a = 2.09, b = 0.42, c = 1.05)."""
    x = math.tan(math.radians(theta_deg)) / mu_pw
    return 2.09 * (x / (1.05 - x)) ** 0.42


def paper_l_s(theta_deg, R_a, R_a_cr=0.6):
    """The paper's slip law l_s = l_s0 (1 - R_a/R_a_cr), 0 beyond R_a_cr (eq. 3.4)."""
    return paper_l_s0(theta_deg) * max(0.0, 1 - R_a / R_a_cr)


def slope_series(cases):
    """The cases grouped by roughness, for each R_a run at two or more slopes, sorted by slope."""
    by = {}
    for c in cases:
        if c.get("series", True):
            by.setdefault(round(c["s"]["R_a"], 3), []).append(c)
    return {R: sorted(cs, key=lambda c: c["s"]["theta_deg"])
            for R, cs in sorted(by.items()) if len({c["s"]["theta_deg"] for c in cs}) >= 2}


def fmt(x, n=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return f"{x:.{n}g}"


def training_cases(path):
    """The training list of a calibration file ([fit] training = [...]); empty if there is none."""
    import tomllib
    p = Path(path)
    if not p.is_file():
        return set()
    return set(tomllib.loads(p.read_text()).get("fit", {}).get("training", []))


def within_ten_percent(cases, training):
    """Per model: how many training and prediction cases are within 10 % in both u_s and u_mean."""
    counts = {}
    for c in cases:
        group = "training" if c["name"] in training else "prediction"
        for e in c["errors"]:
            k = counts.setdefault(e["model"], {"training": [0, 0], "prediction": [0, 0]})[group]
            k[1] += 1
            try:
                ok = e["status"] == "ok" and abs(float(e["u_s_rel"])) <= 0.10 and abs(float(e["u_mean_rel"])) <= 0.10
            except (KeyError, ValueError):
                ok = False
            k[0] += ok
    rows = ["Within 10 % in both u_s and u_mean (training: the calibration's own runs; prediction: every other case):", "",
            "| model | training | prediction |", "|---|---|---|"]
    for m, g in counts.items():
        rows.append(f"| {m} | {g['training'][0]}/{g['training'][1]} | {g['prediction'][0]}/{g['prediction'][1]} |")
    return "\n".join(rows)


def target_table(cases, training, models=("local_basal", "column", "nonlocal")):
    """Every target of a continuum model that predicts the DEM, case by case: |u_s| and |u_mean|
    within 10 %; u_b within 20 %, or, where the DEM does not slip, within 0.05 u_s of the DEM's;
    T_b (the lowest row's T) within 30 %; the DEM's regime. A miss is printed in bold."""
    rows = ["The targets, case by case (u_s and u_mean within 10 %; u_b within 20 %, or within 0.05 u_s "
            "where the DEM does not slip; T_b, the lowest row's temperature, within 30 %; the DEM's regime):", "",
            "| case | set | DEM regime | " + " | ".join(f"{m} u_s, u_mean | {m} u_b | {m} T_b | {m} regime" for m in models)
            + " |", "|---|---|---|" + "---|---|---|---|" * len(models)]
    counts = {m: {k: [0, 0] for k in ("speeds", "u_b", "T_b", "regime", "all")} for m in models}

    def mark(ok, text):
        return text if ok else f"**{text}**"

    for c in cases:
        s = c["s"]
        cells = []
        for m in models:
            e = next((x for x in c["errors"] if x["model"] == m), None)
            r = c.get("model_regimes", {}).get(m)
            if e is None or e["status"] != "ok" or r is None:
                cells += ["–", "–", "–", "–"]
                for k in counts[m].values():
                    k[1] += 1
                continue
            us, um, ub = float(e["u_s_rel"]), float(e["u_mean_rel"]), float(e["u_b_rel"])
            tb = float(e["T_b_rel"]) if e.get("T_b_rel") not in (None, "", "-") else float("nan")
            speeds = abs(us) <= 0.10 and abs(um) <= 0.10
            no_slip = c["regime"] == "no-slip"
            ub_of_us = abs(ub) * s["u_b"] / s["u_s"]
            ub_ok = abs(ub) <= 0.20 or (no_slip and ub_of_us <= 0.05)
            tb_ok = math.isfinite(tb) and abs(tb) <= 0.30
            reg_ok = r == c["regime"]
            for k, ok in (("speeds", speeds), ("u_b", ub_ok), ("T_b", tb_ok), ("regime", reg_ok),
                          ("all", speeds and ub_ok and tb_ok and reg_ok)):
                counts[m][k][0] += ok
                counts[m][k][1] += 1
            ub_text = f"{ub * 100:+.0f} %" + (f" ({ub_of_us:.3f} u_s)" if no_slip else "")
            cells += [mark(speeds, f"{us * 100:+.1f} %, {um * 100:+.1f} %"), mark(ub_ok, ub_text),
                      mark(tb_ok, f"{tb * 100:+.0f} %" if math.isfinite(tb) else "–"), mark(reg_ok, r)]
        group = "training" if c["name"] in training else "prediction"
        rows.append(f"| {c['name']} | {group} | {c['regime']} | " + " | ".join(cells) + " |")
    rows += ["", "| model | u_s and u_mean | u_b | T_b | regime | every target |", "|---|---|---|---|---|---|"]
    for m in models:
        k = counts[m]
        rows.append(f"| {m} | " + " | ".join(f"{k[q][0]}/{k[q][1]}" for q in ("speeds", "u_b", "T_b", "regime", "all")) + " |")
    return "\n".join(rows)


def regime_table(cases, training):
    """The regime map: the DEM's regime and each model's, per case, and the agreement count."""
    models = [m for m in ("local", "local_basal", "column", "nonlocal")
              if any(m in c.get("model_regimes", {}) for c in cases)]
    rows = ["Regime map (slip / transition / no-slip; the DEM by classify(), the models by the same "
            "velocity thresholds on their own profiles):", "",
            "| case | set | DEM | " + " | ".join(models) + " |", "|---|---|---|" + "---|" * len(models)]
    agree = {m: [0, 0] for m in models}
    for c in cases:
        cells = []
        for m in models:
            r = c.get("model_regimes", {}).get(m)
            if r is None:
                cells.append("–")
                continue
            ok = r == c["regime"]
            agree[m][0] += ok
            agree[m][1] += 1
            cells.append(r if ok else f"**{r}**")
        group = "training" if c["name"] in training else "prediction"
        rows.append(f"| {c['name']} | {group} | {c['regime']} | " + " | ".join(cells) + " |")
    rows.append("| agreement | | | " + " | ".join(f"{a}/{n}" for a, n in agree.values()) + " |")
    return "\n".join(rows)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default="cases/reference/validation")
    ap.add_argument("--figures", default="docs/figures")
    ap.add_argument("--out")
    ap.add_argument("--training", default=str(Path(__file__).resolve().parent.parent / "cases/calibration/nonlocal.toml"),
                    help="calibration file whose [fit] training list marks the training cases")
    a = ap.parse_args()
    training = training_cases(a.training)
    cases = load(a.data)
    if not cases:
        sys.exit(f"validation_report: no finished case under {a.data}")
    out = []
    w = out.append
    w("| case | R_a | θ | t_steady (s) | h/d | u_b | u_s | u_b/u_s | u(0)/u_s | paper 0.6(1−R_a/0.6) | l_s | u(0)/(γ̇_b d) | paper's law | u_b/√T_b | h_b/d | φ_b | φ bulk | α | Q_base | D_base | regime |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for c in cases:
        s = c["s"]
        w(f"| {c['name']} | {s['R_a']:.2f} | {s['theta_deg']:g} | {fmt(c['run'].get('t_steady'))} | {fmt(s['h_over_d'])} "
          f"| {fmt(s['u_b'])} | {fmt(s['u_s'])} | {s['u_b_over_u_s']:.3f} ± {c['ratio_err']:.3f} "
          f"| {c['u0'] / s['u_s']:+.3f} ± {c['u0_err'] / s['u_s']:.3f} "
          f"| {max(0.0, 0.6 * (1 - s['R_a'] / 0.6)):.2f} ± 0.1 "
          f"| {s['l_s']:.2f} ± {c['ls_err']:.2f} | {c['ls_z0']:+.2f} ± {c['ls_z0_err']:.2f} "
          f"| {paper_l_s(s['theta_deg'], s['R_a']):.2f} | {fmt(s['u_b_over_sqrt_T_b'])} "
          f"| {fmt(s['h_b_over_d'])} ± {fmt(s.get('h_b_err'), 2)} | {s['phi_b']:.3f} | {c['phi_bulk']:.3f} "
          f"| {c['alpha']:.3f} ± {c['alpha_err']:.3f} | {fmt(s.get('Q_base'))} ± {fmt(s.get('Q_base_err'), 2)} "
          f"| {fmt(s.get('D_base'))} | {c['regime']} |")
    at25 = [c for c in cases if abs(c["s"]["theta_deg"] - 25) < 1e-9 and c.get("series", True)]
    # the law holds below R_a^cr only (u_b = 0 beyond): the no-slip runs are not on its line
    rough = [c for c in at25 if c["s"]["R_a"] > 0 and c["regime"] != "no-slip"]
    flat = [c for c in at25 if c["s"]["R_a"] == 0]
    fits = {}
    if len(rough) >= 3:
        fits["free l_s0"] = fit_slip(rough)
        if flat:
            fits[f"l_s0 = flat run's {flat[0]['s']['l_s']:.2f}"] = fit_slip(rough, flat[0]["s"]["l_s"])
        fits[f"l_s0 = paper's flat-base law at 25° ({paper_l_s0(25):.2f})"] = fit_slip(rough, paper_l_s0(25))
        w("")
        w(f"Slip law l_s = l_s0 (1 − R_a/R_a^cr), fitted to the θ = 25° runs with R_a > 0 that are not no-slip ({len(rough)} runs, weighted):")
        w("")
        w("| l_s0 | l_s0 value | R_a^cr | χ²/dof |")
        w("|---|---|---|---|")
        for k, f in fits.items():
            w(f"| {k} | {f['l0']:.2f} ± {f['l0_err']:.2f} | {f['rcr']:.3f} ± {f['rcr_err']:.3f} | {f['chi2']:.1f}/{f['dof']} |")
    if len(rough) >= 3:
        f0 = fit_slip(rough, slip=slip_at_surface)
        w("")
        w(f"The same law for the slip at the base surface, u(0)/(γ̇_b d) = l_s − z_1 (u(0) = u_b − γ̇_b z_1, "
          f"z_1 = {rough[0]['z1']:g} d the lowest bin's centre), fitted to the same runs "
          f"({len(rough)}, weighted): l_s0 = {f0['l0']:.2f} ± {f0['l0_err']:.2f}, "
          f"R_a^cr = {f0['rcr']:.3f} ± {f0['rcr_err']:.3f}, χ²/dof = {f0['chi2']:.1f}/{f0['dof']}.")
    for R, cs in slope_series(cases).items():
        w("")
        w(f"Slope dependence at R_a = {R:g} (paper's law: eq. 3.4–3.5 at each θ; μ_w = τ/P at the base against tan θ):")
        w("")
        w("| θ | h/d | u_mean | u_b/u_s | l_s | paper's law | l_s/law | u_b/√T_b | h_b/d | μ_w | tan θ |")
        w("|---|---|---|---|---|---|---|---|---|---|---|")
        for c in cs:
            s = c["s"]
            law = paper_l_s(s["theta_deg"], s["R_a"])
            w(f"| {s['theta_deg']:g} | {fmt(s['h_over_d'])} | {fmt(s['u_mean'])} | {s['u_b_over_u_s']:.3f} ± {c['ratio_err']:.3f} "
              f"| {s['l_s']:.2f} ± {c['ls_err']:.2f} | {law:.2f} | {fmt(s['l_s'] / law if law > 0 else None)} "
              f"| {fmt(s['u_b_over_sqrt_T_b'])} | {fmt(s['h_b_over_d'])} | {fmt(s.get('mu_w'))} "
              f"| {math.tan(math.radians(s['theta_deg'])):.3f} |")
    w("")
    w("Continuum models against the DEM (relative L2 errors over the bulk and the basal layer; (model − DEM)/DEM for u_b, T_b, u_s, u_mean, h_b):")
    w("")
    w(within_ten_percent(cases, training))
    w("")
    w(regime_table(cases, training))
    w("")
    w(target_table(cases, training))
    w("")
    w("| case | set | model | status | u bulk | φ bulk | T bulk | u basal | φ basal | T basal | u_b | T_b | u_s | u_mean | h_b |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for c in cases:
        for e in c["errors"]:
            def g(k):
                if e["status"] != "ok":  # no solution: no error (older files wrote 0 here)
                    return "–"
                v = e.get(k, "-")
                try:
                    return f"{float(v):+.2f}" if k.endswith("_rel") else f"{float(v):.3g}"
                except ValueError:
                    return "–"
            status = e["status"] if e["status"] == "ok" else e["status"].split(":")[0] + " (see errors.md)"
            w(f"| {c['name']} | {'training' if c['name'] in training else 'prediction'} | {e['model']} | {status} | {g('u_bulk_L2')} | {g('phi_bulk_L2')} | {g('T_bulk_L2')} "
              f"| {g('u_basal_L2')} | {g('phi_basal_L2')} | {g('T_basal_L2')} | {g('u_b_rel')} | {g('T_b_rel')} | {g('u_s_rel')} "
              f"| {g('u_mean_rel')} | {g('h_b_rel')} |")
    text = "\n".join(out) + "\n"
    if a.out:
        text = ("# Validation campaign: generated tables\n\n"
                f"Written by `/usr/bin/python3 scripts/validation_report.py --data {a.data} --figures {a.figures} "
                f"--out {a.out}` from the stored cases ({len(cases)}); do not edit by hand. The discussion is in "
                "[validation-campaign.md](validation-campaign.md).\n\n" + text)
        Path(a.out).write_text(text)
    else:
        sys.stdout.write(text)
    figures(cases, at25, fits, Path(a.figures))


def figures(cases, at25, fits, fig_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig_dir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 3, figsize=(13, 4.2), sharey=True)
    cmap = plt.get_cmap("viridis")
    for k, c in enumerate(sorted(cases, key=lambda c: (c["s"]["theta_deg"], c["s"]["R_a"]))):
        p, s = c["p"], c["s"]
        sel = p["phi"] >= 0.05
        at = abs(s["theta_deg"] - 25) < 1e-9
        col = cmap(s["R_a"] / 0.8) if at else ("tab:red" if s["theta_deg"] > 25 else "tab:blue")
        ls = "-" if at else "--"
        lab = f"R_a {s['R_a']:.2f}" + ("" if at else f", θ {s['theta_deg']:g}°")
        if c.get("kind") == "random":
            col, ls, lab = "black", ":", lab + " (random base)"
        if not c.get("series", True) and c.get("kind") != "random":
            ls, lab = "-.", lab + f", H {c['s'].get('H_over_d', 0):g}d"
        for i, (q, e) in enumerate((("u", "u_err"), ("phi", "phi_err"), ("T", "T_err"))):
            ax[i].errorbar(p[q][sel], p["z_over_d"][sel], xerr=p[e][sel], color=col, ls=ls, lw=1.2,
                           marker=".", ms=3, label=lab if i == 0 else None)
    ax[0].set_xlabel("u/√(gd)")
    ax[1].set_xlabel("φ")
    ax[2].set_xlabel("T/(gd)")
    ax[2].set_xscale("log")
    ax[0].set_ylabel("z/d")
    ax[0].legend(fontsize=7)
    fig.suptitle("DEM profiles of the validation campaign (H = 20d unless labelled, L = 20d, W = 10d)")
    fig.tight_layout()
    fig.savefig(fig_dir / "validation_profiles.png", dpi=130)
    plt.close(fig)

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    R = np.array([c["s"]["R_a"] for c in at25])
    ratio = np.array([c["s"]["u_b_over_u_s"] for c in at25])
    rerr = np.array([c["ratio_err"] for c in at25])
    ax[0].errorbar(R, ratio, yerr=rerr, fmt="o", label="basalt DEM, θ = 25°")
    ax[0].errorbar(R, [c["u0"] / c["s"]["u_s"] for c in at25], yerr=[c["u0_err"] / c["s"]["u_s"] for c in at25],
                   fmt="o", mfc="none", color="tab:blue", label="basalt DEM, θ = 25°, u(0)/u_s")
    ax[0].axhline(0, color="0.7", lw=0.8)
    for c in cases:
        if abs(c["s"]["theta_deg"] - 25) > 1e-9:
            ax[0].errorbar([c["s"]["R_a"]], [c["s"]["u_b_over_u_s"]], yerr=[c["ratio_err"]], fmt="s",
                           label=f"θ = {c['s']['theta_deg']:g}°")
    r = np.linspace(0, 0.6, 50)
    ax[0].plot(r, 0.6 * (1 - r / 0.6), "k--", label="paper: 0.6 (1 − R_a/0.6)")
    ax[0].fill_between(r, 0.5 * (1 - r / 0.6), 0.7 * (1 - r / 0.6), color="k", alpha=0.1, label="± 0.1 at R_a = 0")
    ax[0].set_xlabel("R_a")
    ax[0].set_ylabel("u_b/u_s")
    ax[0].legend(fontsize=7)
    L = np.array([c["s"]["l_s"] for c in at25])
    Lerr = np.array([c["ls_err"] for c in at25])
    ax[1].errorbar(R, L, yerr=Lerr, fmt="o", label="basalt DEM, θ = 25°")
    rr = np.linspace(0, 0.6, 50)
    ax[1].plot(rr, [paper_l_s(25, x) for x in rr], "k--", label=f"paper: {paper_l_s0(25):.2f} (1 − R_a/0.6), θ = 25°")
    for k, f in fits.items():
        rr = np.linspace(0, max(f["rcr"], 0.01), 50)
        ax[1].plot(rr, f["l0"] * (1 - rr / f["rcr"]), label=f"fit, {k}: R_a^cr = {f['rcr']:.2f}")
    ax[1].errorbar(R, [c["ls_z0"] for c in at25], yerr=[c["ls_z0_err"] for c in at25], fmt="o", mfc="none",
                   color="tab:blue", label="basalt DEM, θ = 25°, u(0)/(γ̇_b d) = l_s − z_1")
    ax[1].axhline(0, color="0.7", lw=0.8)
    for c in cases:
        if abs(c["s"]["theta_deg"] - 25) > 1e-9:
            th = c["s"]["theta_deg"]
            col = "tab:red" if th > 25 else "tab:blue"
            ax[1].errorbar([c["s"]["R_a"]], [c["s"]["l_s"]], yerr=[c["ls_err"]], fmt="s", color=col,
                           label=f"basalt DEM, θ = {th:g}°")
            ax[1].plot([c["s"]["R_a"]], [paper_l_s(th, c["s"]["R_a"])], "x", color=col, ms=8,
                       label=f"paper's law at θ = {th:g}°")
    ax[1].set_xlabel("R_a")
    ax[1].set_ylabel("l_s = u_b/(γ̇_b d)")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(fig_dir / "validation_slip.png", dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    main()
