#!/usr/bin/env python3
"""Space-time figure of a `basalt shallow` run: h(x, t) as an image, the front and rear on top.

Reads fields.csv (t, x_over_d, h_over_d, u_mean, flux) and, when given, front.csv.
"""
import argparse
import csv
import os
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path):
    with open(path) as f:
        rows = [l for l in f if not l.startswith("#")]
    reader = csv.DictReader(rows)
    cols = {k: [] for k in reader.fieldnames}
    for row in reader:
        for k in reader.fieldnames:
            cols[k].append(float(row[k]))
    return {k: np.array(v) for k, v in cols.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fields", required=True)
    ap.add_argument("--front")
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="")
    args = ap.parse_args()
    f = read_csv(args.fields)
    times = np.unique(f["t"])
    cells = len(f["t"]) // len(times)
    x = f["x_over_d"][:cells]
    h = f["h_over_d"].reshape(len(times), cells)
    dx = x[1] - x[0] if cells > 1 else 1.0
    fig, ax = plt.subplots(figsize=(8, 5))
    extent = [x[0] - dx / 2, x[-1] + dx / 2, times[0], times[-1] if len(times) > 1 else 1.0]
    im = ax.imshow(h, origin="lower", aspect="auto", extent=extent, cmap="viridis", interpolation="nearest")
    fig.colorbar(im, ax=ax, label=r"$h/d$")
    if args.front:
        fr = read_csv(args.front)
        ax.plot(fr["x_front_over_d"], fr["t"], "w-", lw=1.2, label="front")
        ax.plot(fr["x_rear_over_d"], fr["t"], "w--", lw=1.0, label="rear")
        ax.legend(loc="upper left", fontsize=8)
    ax.set_xlabel(r"$x/d$")
    ax.set_ylabel(r"$t\sqrt{g/d}$")
    ax.set_title(args.title)
    fig.tight_layout()
    out_dir = os.path.dirname(os.path.abspath(args.out))
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=out_dir)
    os.close(fd)
    fig.savefig(tmp, dpi=120)
    os.replace(tmp, args.out)


if __name__ == "__main__":
    main()
