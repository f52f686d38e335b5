#!/usr/bin/python3
"""The DEM's standard error against averaging time (docs/performance.md).

    /usr/bin/python3 bench/error_vs_time_plot.py [RUN_DIR] [--out PNG]

Reads RUN_DIR/error_vs_time.csv (written by `basalt run` when dem.target_error > 0: the largest
standard error of u and of T over the bins with phi >= 0.1 after each 0.5 s chunk) and plots both
against the averaging time, with t^(-1/2) lines through the last point: what the errors would
have been, had the estimate been unbiased from the start and the samples independent on the
scale of a chunk. Prints the fitted power law of each over the second half of the run.
"""
import argparse
import csv
import math
from pathlib import Path

import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run", nargs="?", default="cases/reference/performance/error_vs_time")
    ap.add_argument("--out", default="docs/figures/error_vs_time.png")
    a = ap.parse_args()
    rows = [l for l in (Path(a.run) / "error_vs_time.csv").read_text().splitlines() if l and not l.startswith("#")]
    r = list(csv.DictReader(rows))
    t = np.array([float(x["t_average"]) for x in r])
    wall = np.array([float(x["wall_s"]) for x in r])
    eu = np.array([float(x["u_err_max"]) for x in r])
    eT = np.array([float(x["T_err_max"]) for x in r])
    conv = [x.get("errors_converged", "0") == "1" for x in r]
    half = t >= t[-1] / 2
    for name, e in (("u", eu), ("T", eT)):
        p = np.polyfit(np.log(t[half]), np.log(e[half]), 1)
        print(f"{name}: error ~ t^{p[0]:.2f} over t = {t[half][0]:g}-{t[-1]:g} s; "
              f"{e[0]:.4g} at {t[0]:g} s, {e[-1]:.4g} at {t[-1]:g} s (ratio {e[0] / e[-1]:.2f}; "
              f"independent samples would give {math.sqrt(t[-1] / t[0]):.2f})")
    print(f"errors_converged at any chunk: {any(conv)}; wall {wall[-1]:.0f} s for {t[-1]:g} s of averaging")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.loglog(t, eu, "o-", ms=3, label="largest SE of u over bins (√(gd))")
    ax.loglog(t, eT, "s-", ms=3, label="largest SE of T over bins (gd)")
    for e, c in ((eu, "C0"), (eT, "C1")):
        ax.loglog(t, e[-1] * np.sqrt(t[-1] / t), "--", color=c, lw=0.8)
    ax.set_xlabel("averaging time (s)   [wall: %.0f s for the whole run, one thread]" % wall[-1])
    ax.set_ylabel("standard error")
    ax.set_title("Default scene: DEM error against averaging time\n(dashed: t^-1/2 through the last point)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=130)


if __name__ == "__main__":
    main()
