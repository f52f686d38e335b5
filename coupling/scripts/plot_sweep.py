#!/usr/bin/env python3
"""Figures of a `basalt sweep` table.csv: slip regimes, u_b/u_s along the first axis, the flow
rule u_mean(h) and the h_stop(theta) curve the model implies (written to hstop.csv too)."""
import argparse
import csv
import os
import tempfile
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

THICKNESS = ("hold_up_over_d", "H_over_d")


def atomic_save(fig, path):
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=os.path.dirname(path))
    os.close(fd)
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)
    plt.close(fig)


def f(x):
    return float(x) if x not in ("", None) else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("table")
    a = ap.parse_args()
    lines = [l for l in open(a.table) if not l.startswith("#")]
    rows = list(csv.DictReader(lines))
    header = lines[0].strip().split(",")
    axes = header[: header.index("model")]
    first = axes[0]
    for model in sorted({r["model"] for r in rows}):
        mr = [r for r in rows if r["model"] == model]
        ok = [r for r in mr if r["status"] == "converged"]
        # u_b/u_s along the first axis, one curve per combination of the other axes
        groups = defaultdict(list)
        for r in ok:
            groups[tuple(r[k] for k in axes[1:])].append(r)
        fig, ax = plt.subplots(figsize=(5, 3.8))
        for key, g in sorted(groups.items()):
            g.sort(key=lambda r: f(r[first]))
            label = ", ".join(f"{k}={v}" for k, v in zip(axes[1:], key)) or model
            ax.plot([f(r[first]) for r in g], [f(r["u_b_over_u_s"]) for r in g], "o-", ms=3, label=label)
        ax.set_xlabel(first), ax.set_ylabel(r"$u_b/u_s$"), ax.set_title(model)
        if len(groups) <= 12:
            ax.legend(fontsize=6)
        fig.tight_layout()
        atomic_save(fig, os.path.join(a.out, f"{model}_ub_us.png"))
        # regime map when R_a and theta_deg are both swept
        if "R_a" in axes and "theta_deg" in axes:
            fig, ax = plt.subplots(figsize=(5, 3.8))
            colours = {"slip": "tab:red", "transition": "tab:orange", "no-slip": "tab:blue"}
            for reg, c in colours.items():
                pts = [r for r in ok if r["regime"] == reg]
                ax.scatter([f(r["R_a"]) for r in pts], [f(r["theta_deg"]) for r in pts], c=c, s=12, label=reg)
            bad = [r for r in mr if r["status"] != "converged"]
            ax.scatter([f(r["R_a"]) for r in bad], [f(r["theta_deg"]) for r in bad], marker="x", c="k", s=12,
                       label="no steady solution")
            ax.set_xlabel(r"$R_a$"), ax.set_ylabel(r"$\theta$ (deg)"), ax.legend(fontsize=7), ax.set_title(model)
            fig.tight_layout()
            atomic_save(fig, os.path.join(a.out, f"{model}_regimes.png"))
        thick = [k for k in axes if k in THICKNESS]
        if not thick:
            continue
        t = thick[0]
        # flow rule: u_mean against h for each combination of the other axes
        groups = defaultdict(list)
        for r in ok:
            groups[tuple(r[k] for k in axes if k != t)].append(r)
        fig, ax = plt.subplots(figsize=(5, 3.8))
        for key, g in sorted(groups.items()):
            g.sort(key=lambda r: f(r["h_over_d"]))
            label = ", ".join(f"{k}={v}" for k, v in zip([k for k in axes if k != t], key))
            ax.plot([f(r["h_over_d"]) for r in g], [f(r["u_mean"]) for r in g], "o-", ms=3, label=label)
        ax.set_xlabel(r"$h/d$"), ax.set_ylabel(r"$\bar u/\sqrt{gd}$"), ax.set_title(f"{model}: flow rule")
        if len(groups) <= 12:
            ax.legend(fontsize=6)
        fig.tight_layout()
        atomic_save(fig, os.path.join(a.out, f"{model}_flow_rule.png"))
        # h_stop written by basalt (MODEL_hstop.csv): plot it against theta
        path = os.path.join(a.out, f"{model}_hstop.csv")
        out_rows = list(csv.DictReader(l for l in open(path) if not l.startswith("#"))) if os.path.exists(path) else []
        if out_rows and "theta_deg" in axes:
            fig, ax = plt.subplots(figsize=(5, 3.8))
            ax.plot([f(r["theta_deg"]) for r in out_rows], [f(r["h_stop_upper"]) for r in out_rows], "o")
            ax.set_xlabel(r"$\theta$ (deg)"), ax.set_ylabel(r"$h_{stop}/d$ (upper bound)"), ax.set_title(model)
            fig.tight_layout()
            atomic_save(fig, os.path.join(a.out, f"{model}_hstop.png"))


if __name__ == "__main__":
    main()
