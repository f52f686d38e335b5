#!/usr/bin/env python3
"""The bulk rheology of basalt's DEM: the rheometer's homogeneous simple shear against the chute
flows' bulk rows and the column's kinetic-theory closures (docs/dem-simple-shear.md, "Results").

    PYTHONPATH=build/python /usr/bin/python3 scripts/rheometer_report.py \
        --rheometer cases/reference/rheometer --chute cases/reference/validation \
        --out docs/dem-simple-shear-results.md --figures docs/figures

Reads every <rheometer>/<case>/shear.json, the middle half of the layer (h/4 to 3h/4) of
the chute runs <chute>/Ra*_th*/dem/profile.csv at H = 20 d, and the closures of `basalt.closures`
at the case files' calibrated phi_c (or --phi-c). Writes the tables as Markdown and the figure
rheometer_vs_chute.png.
"""
import argparse
import glob
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fields_csv import read_rows  # noqa: E402


def rheometer_runs(folder):
    runs = []
    for path in sorted(glob.glob(os.path.join(folder, "*", "shear.json"))):
        with open(path) as f:
            s = json.load(f)
        s["name"] = os.path.basename(os.path.dirname(path))
        runs.append(s)
    if not runs:
        raise SystemExit(f"rheometer_report: no shear.json under {folder}")
    return runs


def chute_bulk(folder):
    """Per H = 20 d chute run: slope and the means over its middle half (h/4 to 3h/4, away from both
    boundary layers) of phi, mu, I, alpha = sqrt(T)/(gammadot d), P/T and the viscosity."""
    out = []
    for d in sorted(glob.glob(os.path.join(folder, "Ra*_th*"))):
        name = os.path.basename(d)
        if "_H" in name or "rand" in name:
            continue
        with open(os.path.join(d, "dem", "summary.json")) as f:
            s = json.load(f)
        rows = read_rows(os.path.join(d, "dem", "profile.csv"))
        p = {k: np.array([r[k] for r in rows]) for k in rows[0]}
        z = p["z_over_d"]
        bulk = (z >= 0.25 * s["h_over_d"]) & (z <= 0.75 * s["h_over_d"])
        T, g = p["T"][bulk], p["gammadot"][bulk]
        out.append(dict(name=name, theta=s["theta_deg"], phi=float(np.mean(p["phi"][bulk])),
                        mu=float(np.mean(p["mu"][bulk])), I=float(np.mean(p["I"][bulk])),
                        alpha=float(np.mean(np.sqrt(T) / g)), f1=float(np.mean(p["P"][bulk] / T)),
                        f2=float(np.mean(p["tau"][bulk] / (np.sqrt(T) * g)))))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rheometer", required=True)
    ap.add_argument("--chute", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--figures", required=True)
    ap.add_argument("--phi-c", type=float, default=None, help="phi_c of the closures (default: the case files')")
    args = ap.parse_args()
    import basalt

    runs = rheometer_runs(args.rheometer)
    chute = chute_bulk(args.chute)
    closures = basalt.closures if args.phi_c is None else (lambda phi: basalt.closures(phi, phi_c=args.phi_c))

    lines = ["# Bulk rheology: the rheometer, the chute's bulk and the column's closures", "",
             "Made by `scripts/rheometer_report.py` (docs/dem-simple-shear.md). P is the normal stress on",
             "the planes of constant z (sigma_zz) in all three; errors are block-averaging standard errors.",
             "The profile deviation is the largest slab's mean peculiar velocity over gammadot B (slabs.csv):",
             "small where the shear stayed homogeneous.", "",
             "## The rheometer", "",
             "| case | phi | shear rate (1/s) | P (Pa) | mu | I | alpha = sqrt(T)/(gammadot d) | P/(rho T) | tau/(rho d sqrt(T) gammadot) | N1 | N2 | contacts | sliding | profile deviation |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        lines.append(f"| {r['name']} | {r['solid_fraction']:.3f} | {r['shear_rate']:g} | {r['P']:.0f} | "
                     f"{r['mu']:.4f} ± {r['mu_err']:.4f} | {r['I']:.4f} ± {r['I_err']:.4f} | "
                     f"{r['alpha']:.4f} ± {r['alpha_err']:.4f} | {r['P_over_rho_T']:.1f} | {r['viscosity']:.2f} | "
                     f"{r['N1']:+.3f} | {r['N2']:+.3f} | {r['contacts']:.2f} | {r['sliding']:.2f} | "
                     f"{r.get('profile_deviation', float('nan')):.4f} |")
    # the series: one run per solid fraction at the campaign's pressure; the others (another
    # pressure, box or size spread: a suffix after the solid fraction) are checks of it
    rate = sorted((r for r in runs if "_" not in r["name"]), key=lambda r: r["I"])
    if len(rate) < 4:
        raise SystemExit(f"rheometer_report: {len(rate)} runs of the series under {args.rheometer}; the fits need 4")
    Is = np.array([r["I"] for r in rate])
    mus = np.array([r["mu"] for r in rate])
    alphas = np.array([r["alpha"] for r in rate])
    # mu(I) = mu_s + (mu_2 - mu_s)/(1 + I_0/I) (the paper's eq. 4.1) through the rheometer's runs at
    # the campaign's pressure, weighted by the errors of mu
    from scipy.optimize import curve_fit

    def law(I, mu_s, mu_2, I_0):
        return mu_s + (mu_2 - mu_s) / (1.0 + I_0 / I)

    mu_err = np.array([r["mu_err"] for r in rate])
    (ms, m2, i0), cov = curve_fit(law, Is, mus, p0=(0.36, 0.9, 0.9), sigma=mu_err, absolute_sigma=False, maxfev=20000)
    err = np.sqrt(np.diag(cov))
    resid = mus - law(Is, ms, m2, i0)
    paper = (0.36, 0.98, 0.90)
    lines += ["", "## mu(I) of the rheometer", "",
              "mu(I) = mu_s + (mu_2 - mu_s)/(1 + I_0/I) (the paper's eq. 4.1) fitted to the runs at the campaign's",
              f"pressure (weights 1/mu_err^2): mu_s = {ms:.4f} ± {err[0]:.4f}, mu_2 = {m2:.3f} ± {err[1]:.3f}, "
              f"I_0 = {i0:.3f} ± {err[2]:.3f} (rms residual {np.sqrt(np.mean(resid**2)):.4f} in mu); the paper's "
              f"constants, which basalt's local and nonlocal models use, are {paper[0]}, {paper[1]}, {paper[2]}. The",
              "constants are correlated; over the slopes of the chute flows the two laws give the inertial numbers",
              "below.", "",
              "| theta | tan(theta) | I of the fit | I of the paper's law |", "|---|---|---|---|"]
    for th in (22, 23, 24, 25, 26, 27):
        mu = math.tan(math.radians(th))
        inv = lambda a, b, c: c * (mu - a) / (b - mu)  # noqa: E731
        lines.append(f"| {th} | {mu:.4f} | {inv(ms, m2, i0):.4f} | {inv(*paper):.4f} |")
    # phi(I) = phi_max - b I (the paper's eq. 4.2, linear), unweighted
    phis = np.array([r["solid_fraction"] for r in rate])
    b, a = np.polyfit(Is, phis, 1)
    lines += ["", f"phi(I) = phi_max - b I (the paper's eq. 4.2) through the same runs: phi_max = {a:.4f}, b = {-b:.4f} "
              f"(rms residual {np.sqrt(np.mean((phis - (a + b * Is)) ** 2)):.4f}); the paper's 0.58 and 0.14."]
    checks = [r for r in runs if "_" in r["name"]]
    if checks:
        lines += ["", "## Checks of the series", "",
                  "Each against the series interpolated (linearly in I) to its own I: the change of mu, and of the",
                  "solid fraction at that I.", "",
                  "| run | phi | I | mu | mu of the series at that I | phi of the series at that I |", "|---|---|---|---|---|---|"]
        for r in checks:
            lines.append(f"| {r['name']} | {r['solid_fraction']:.3f} | {r['I']:.4f} ± {r['I_err']:.4f} | "
                         f"{r['mu']:.4f} ± {r['mu_err']:.4f} | {float(np.interp(r['I'], Is, mus)):.4f} | "
                         f"{float(np.interp(r['I'], Is, phis)):.4f} |")
    lines += ["", "## The chute's bulk at the same friction", "",
              "The chute's steady layers have mu = tan(theta) at every depth; the rheometer's I and alpha at that",
              "mu are interpolated (linearly in mu) between its runs; the closures' homogeneous shear at that mu",
              "solved on phi.", "",
              "| chute run | theta | mu (chute) | I chute | I rheometer | I closures | alpha chute | alpha rheometer | alpha closures |",
              "|---|---|---|---|---|---|---|---|---|"]
    grid = np.linspace(0.45, 0.589, 2000)
    c = closures(grid)
    kt_mu, kt_I, kt_alpha = np.asarray(c["mu"]), np.asarray(c["I"]), np.sqrt(np.asarray(c["T_over_gammadot2"]))
    order = np.argsort(kt_mu)
    for ch in chute:
        mu = math.tan(math.radians(ch["theta"]))
        I_r = float(np.interp(mu, mus, Is)) if mus.min() <= mu <= mus.max() else float("nan")
        a_r = float(np.interp(mu, mus, alphas)) if mus.min() <= mu <= mus.max() else float("nan")
        I_k = float(np.interp(mu, kt_mu[order], kt_I[order]))
        a_k = float(np.interp(mu, kt_mu[order], kt_alpha[order]))
        lines.append(f"| {ch['name']} | {ch['theta']:g} | {ch['mu']:.4f} | {ch['I']:.3f} | {I_r:.3f} | {I_k:.3f} | "
                     f"{ch['alpha']:.3f} | {a_r:.3f} | {a_k:.3f} |")
    os.makedirs(args.figures, exist_ok=True)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        plt = None
    if plt is not None:
        fig, ax = plt.subplots(1, 3, figsize=(13, 4))
        for r in runs:
            mk = "s" if "_" in r["name"] else "o"
            ax[0].errorbar(r["I"], r["mu"], xerr=r["I_err"], yerr=r["mu_err"], fmt=mk, color="k", ms=4)
            ax[1].errorbar(r["I"], r["alpha"], xerr=r["I_err"], yerr=r["alpha_err"], fmt=mk, color="k", ms=4)
            ax[2].plot(r["solid_fraction"], r["P_over_rho_T"], mk, color="k", ms=4)
        for ch in chute:
            ax[0].plot(ch["I"], ch["mu"], "^", color="C1", ms=6)
            ax[1].plot(ch["I"], ch["alpha"], "^", color="C1", ms=6)
            ax[2].plot(ch["phi"], ch["f1"], "^", color="C1", ms=6)
        ax[0].plot(kt_I, kt_mu, "-", color="C0")
        ax[1].plot(kt_I, kt_alpha, "-", color="C0")
        ax[2].semilogy(grid, np.asarray(c["f1"]), "-", color="C0")
        ax[0].set(xlabel="I", ylabel="mu = tau/P", xlim=(0, 0.6))
        ax[1].set(xlabel="I", ylabel="sqrt(T)/(gammadot d)", xlim=(0, 0.6))
        ax[2].set(xlabel="phi", ylabel="P/(rho T)", xlim=(0.5, 0.6))
        from matplotlib.lines import Line2D
        ax[0].legend([Line2D([], [], color="C0"), Line2D([], [], marker="o", ls="", color="k"),
                      Line2D([], [], marker="s", ls="", color="k"), Line2D([], [], marker="^", ls="", color="C1")],
                     ["column's closures, homogeneous shear", "rheometer, P near 700 Pa", "rheometer, checks (pressure, box, sizes)",
                      "chute, middle half (H = 20 d)"], fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(args.figures, "rheometer_vs_chute.png"), dpi=110)
        lines += ["", "![rheometer, chute bulk and closures](figures/rheometer_vs_chute.png)"]
    with open(args.out + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(args.out + ".tmp", args.out)


if __name__ == "__main__":
    main()
