#!/usr/bin/env python3
"""Plot basalt profile.csv files (one or several models overlaid) as one PNG figure.

Panels like the paper's figure 4: u, gammadot, T, phi, mu and I against z/d. DEM profiles
(columns <name>_err present) are drawn as points with error bars, continuum models as lines.
"""
import argparse
import csv
import os
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PANELS = [("u", r"$u/\sqrt{gd}$"), ("gammadot", r"$\dot\gamma\sqrt{d/g}$"), ("T", r"$T/gd$"),
          ("phi", r"$\phi$"), ("mu", r"$\mu=\tau/P$"), ("I", r"$I$")]


def read_profile(path):
    meta, rows = {}, []
    with open(path) as f:
        lines = [l for l in f]
    for l in lines:
        if l.startswith("#"):
            key, _, val = l[1:].partition(":")
            meta[key.strip()] = val.strip()
    data = [l for l in lines if not l.startswith("#")]
    reader = csv.DictReader(data)
    cols = {k: [] for k in reader.fieldnames}
    for row in reader:
        for k in reader.fieldnames:
            v = row[k]
            cols[k].append(float(v) if v not in ("", "nan") else float("nan"))
    return meta, cols


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("profiles", nargs="+")
    args = ap.parse_args()
    fig, axes = plt.subplots(1, len(PANELS), figsize=(3.0 * len(PANELS), 4.2), sharey=True)
    for path in args.profiles:
        meta, c = read_profile(path)
        label = meta.get("model", os.path.basename(os.path.dirname(path)))
        for ax, (name, xlabel) in zip(axes, PANELS):
            if name not in c:
                continue
            if name + "_err" in c:
                ax.errorbar(c[name], c["z_over_d"], xerr=c[name + "_err"], fmt="o", ms=3,
                            capsize=2, label=label)
            else:
                ax.plot(c[name], c["z_over_d"], "-", label=label)
            ax.set_xlabel(xlabel)
    axes[0].set_ylabel(r"$z/d$")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(args.title)
    fig.tight_layout()
    # Atomic like every other output: render to a temporary file, then rename.
    d = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=d)
    os.close(fd)
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, args.out)


if __name__ == "__main__":
    main()
