#!/usr/bin/env python3
"""The base measured on its own: the rheometer with walls against the chute runs whose base state it
stands for (docs/dem-wall-shear.md, "Results").

    /usr/bin/python3 scripts/wall_shear_report.py --cells cases/reference/wall_shear \
        --chute cases/reference/validation --out docs/dem-wall-shear-results.md --figures docs/figures

Reads every <cells>/<case>/wall_shear.json with its profile_bottom.csv and profile_top.csv, and
pairs it with the chute run <chute>/<run>/dem/ of the same kind of base (lattice, random, flat; the
chute's case.toml says which) and R_a (within 0.005; a random base's mean within 0.02), the same
slope (tan theta = mu within 1e-4) and the base pressure P_base within 3 % (the pressure the
grains put on the cell's bottom wall, in rho_p g d: the lid's P, plus the grains' weight in a cell
with gravity). Writes the tables as Markdown: each wall's state against the chute base's, and the
inertial number I = gammadot d / sqrt(P/rho_p) of the lowest slabs, where the two can be compared
whatever the pressure; with --figures, wall_shear_vs_chute.png (I against the distance from the
wall, each cell against its chute run).
"""
import argparse
import glob
import json
import math
import os
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fields_csv import read_rows  # noqa: E402

STATE = (("u_b", "u_b"), ("gammadot_b", "γ̇_b"), ("T_b", "T_b"), ("phi_b", "φ_b"), ("l_s", "l_s"),
         ("u_b_over_sqrt_T_b", "u_b/√T_b"))
SLABS = 4  # the lowest slabs compared in I


def profile(path):
    rows = read_rows(path)
    return {k: [r[k] for r in rows] for k in rows[0]}


def cells(folder):
    out = []
    for path in sorted(glob.glob(os.path.join(folder, "*", "wall_shear.json"))):
        with open(path) as f:
            c = json.load(f)
        d = os.path.dirname(path)
        c["name"] = os.path.basename(d)
        c["bottom"] = profile(os.path.join(d, "profile_bottom.csv"))
        c["top"] = profile(os.path.join(d, "profile_top.csv"))
        out.append(c)
    if not out:
        raise SystemExit(f"wall_shear_report: no wall_shear.json under {folder}")
    return out


def chute_runs(folder):
    out = []
    for d in sorted(glob.glob(os.path.join(folder, "*", "dem"))):
        with open(os.path.join(d, "summary.json")) as f:
            s = json.load(f)
        s["name"] = os.path.basename(os.path.dirname(d))
        s["profile"] = profile(os.path.join(d, "profile.csv"))
        with open(os.path.join(os.path.dirname(d), "case.toml"), "rb") as f:
            s["base_kind"] = tomllib.load(f)["base"].get("kind", "lattice")
        out.append(s)
    return out


def bottom_pressure(cell):
    """The pressure on the bottom wall in rho_p g d: the lid's P without gravity (the servo holds it
    exactly on average; the sampled contact forces scatter by 2 %), the measured one with it."""
    if cell.get("gravity_deg") is None:
        return cell["pressure_over_rho_g_d"]
    return cell["P_bottom"] / cell["pressure"] * cell["pressure_over_rho_g_d"]


def wall(cell):
    """The prefix of the cell's wall state: both walls' mean, or the bottom's alone with gravity (the
    lid then carries only its own P)."""
    return "wall_" if cell.get("gravity_deg") is None else "bottom_"


def partner(cell, runs):
    kind = cell.get("base_kind", "lattice")
    tolerance = 0.02 if kind == "random" else 0.005
    for r in runs:
        if (r["base_kind"] == kind and abs(r["R_a"] - cell["R_a"]) < tolerance and abs(math.tan(math.radians(r["theta_deg"])) - cell["mu"]) < 1e-4
                and abs(r["P_base"] / bottom_pressure(cell) - 1.0) < 0.03):
            return r
    return None


def fmt(v, e=None, digits=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    s = f"{v:.{digits}f}"
    return s + (f" ± {e:.{digits}f}" if e is not None and math.isfinite(e) else "")


def figure(cs, runs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(cs)
    cols = min(4, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.0 * rows), squeeze=False, sharey=True)
    for ax, c in zip(axes.flat, cs):
        r = partner(c, runs)
        k = min(10, len(c["bottom"]["z_over_d"]), len(c["top"]["z_over_d"]))
        z = c["bottom"]["z_over_d"][:k]
        ax.plot([c["bottom"]["I"][i] for i in range(k)], z, "o-", ms=3, label="cell, bottom")
        if c.get("gravity_deg") is None:
            ax.plot([c["top"]["I"][i] for i in range(k)], c["top"]["z_over_d"][:k], "s--", ms=3, label="cell, lid")
        if r is not None:
            kk = min(k, len(r["profile"]["z_over_d"]))
            ax.plot(r["profile"]["I"][:kk], r["profile"]["z_over_d"][:kk], "k^-", ms=3, label=f"chute {r['name']}")
        ax.set_title(c["name"], fontsize=9)
        ax.set_xlabel("I")
        ax.legend(fontsize=6)
    for ax in axes[:, 0]:
        ax.set_ylabel("z/d from the wall")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cells", required=True)
    ap.add_argument("--chute", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--figures", help="folder for wall_shear_vs_chute.png")
    a = ap.parse_args()
    cs, runs = cells(a.cells), chute_runs(a.chute)
    lines = ["# The base measured on its own: results of the rheometer with walls", "",
             "Generated by `scripts/wall_shear_report.py` from `cases/reference/wall_shear/` and the chute runs",
             "of `cases/reference/validation/` with the same base, slope and base pressure (docs/dem-wall-shear.md).",
             "Units of the chute's summary: velocities in √(g d), γ̇ in √(g/d), T in g d; P in ρ_p g d.", "",
             "## Each wall's state against the chute base's", "",
             "P is the pressure on the bottom wall (the lid's, plus the grains' weight in a cell with gravity, g).", "",
             "| cell | R_a | μ | P | U (m/s), trend | gap (d) | bulk I | | " + " | ".join(n for _, n in STATE) + " |",
             "|---|---|---|---|---|---|---|---|" + "---|" * len(STATE)]
    for c in cs:
        r = partner(c, runs)
        g = c.get("gravity_deg")
        head = (f"| {c['name']} | {c['R_a']:.3f} | {c['mu']:.4f} | {bottom_pressure(c):.2f}{', g' if g is not None else ''} | "
                f"{c['wall_speed']:.2f}, {100 * c['wall_speed_trend']:+.1f} % | {c['gap_over_d']:.2f} | "
                f"{fmt(c['bulk_I'], c['bulk_I_err'])} |")
        w = wall(c)
        lines.append(head + (" cell (both walls) | " if w == "wall_" else " cell (bottom) | ") +
                     " | ".join(fmt(c[w + k], c[w + k + "_err"]) for k, _ in STATE) + " |")
        lines.append("| | | | | | | | bottom, top (σ apart) | " + " | ".join(
            f"{fmt(c['bottom_' + k])}, {fmt(c['top_' + k])} "
            f"({abs(c['bottom_' + k] - c['top_' + k]) / math.hypot(c['bottom_' + k + '_err'], c['top_' + k + '_err']):.1f})"
            for k, _ in STATE) + " |")
        if r is None:
            lines.append("| | | | | | | | chute | " + " | ".join("no run" for _ in STATE) + " |")
            continue
        lines.append(f"| | | | | | | | chute {r['name']} | " + " | ".join(
            fmt(r[k], r.get(k + "_err")) for k, _ in STATE) + " |")
        lines.append("| | | | | | | | cell / chute − 1 | " + " | ".join(
            f"{100 * (c[w + k] / r[k] - 1):+.1f} %" for k, _ in STATE) + " |")
    lines += ["", f"## The lowest {SLABS} slabs in I", "",
              "I = γ̇ d/√(P/ρ_p) slab by slab (centres 0.5, 1.5, … d from the wall), the cell's bottom and top walls'"
              " mean (the bottom's alone in a cell with gravity) against the chute's base.", "",
              "| cell | chute | " + " | ".join(f"z = {k + 0.5} d" for k in range(SLABS)) + " |",
              "|---|---|" + "---|" * SLABS]
    for c in cs:
        r = partner(c, runs)
        both = wall(c) == "wall_"
        cell_I = [0.5 * (c["bottom"]["I"][k] + c["top"]["I"][k]) if both else c["bottom"]["I"][k] for k in range(SLABS)]
        if r is None:
            lines.append(f"| {c['name']} | – | " + " | ".join(f"{v:.3f}" for v in cell_I) + " |")
            continue
        lines.append(f"| {c['name']} | {r['name']} | " + " | ".join(
            f"{v:.3f} / {r['profile']['I'][k]:.3f}" for k, v in enumerate(cell_I)) + " |")
    if a.figures:
        figure(cs, runs, os.path.join(a.figures, "wall_shear_vs_chute.png"))
        lines += ["", "![I against the distance from the wall](figures/wall_shear_vs_chute.png)"]
    text = "\n".join(lines) + "\n"
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, a.out)
    print(text)


if __name__ == "__main__":
    main()
