#!/usr/bin/env python3
"""A depth-averaged model's mean over its last stretch of time against a DEM chute's steady fields.

    python3 scripts/steady_fields_error.py DEM_DIR MODEL_DIR [--last T]

DEM_DIR holds fields_mean.csv (a steady chute of `basalt run`), MODEL_DIR the fields.csv of
`basalt shallow`. The model's h and u_mean are averaged, bin by bin, over its outputs in the last
T sqrt(d/g) (default 300), interpolated linearly onto the DEM's bins, and compared as
`basalt compare-fields` compares one output (docs/shallow.md, "Comparing with the DEM"): relative
L2 errors of h and u, and the mean u of both. A model that carries a travelling wave is judged on
its mean state this way, not on one phase of the wave. Prints one line.
"""
import argparse
import math
import os
import sys

from fields_csv import read_rows


def interpolate(xs, ys, x):
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    for i in range(1, len(xs)):
        if x <= xs[i]:
            w = (x - xs[i - 1]) / (xs[i] - xs[i - 1])
            return (1 - w) * ys[i - 1] + w * ys[i]
    return ys[-1]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dem")
    ap.add_argument("model")
    ap.add_argument("--last", type=float, default=300.0, help="the averaged span at the model's end, sqrt(d/g)")
    a = ap.parse_args()
    dem_file, model_file = os.path.join(a.dem, "fields_mean.csv"), os.path.join(a.model, "fields.csv")
    for f in (dem_file, model_file):
        if not os.path.isfile(f):
            sys.exit(f"steady_fields_error.py: no {f}")
    if not a.last > 0:
        sys.exit("steady_fields_error.py: --last must be > 0")
    dem, model = read_rows(dem_file), read_rows(model_file)
    t_end = max(r["t"] for r in model)
    sums = {}
    for r in model:
        if r["t"] >= t_end - a.last:
            s = sums.setdefault(r["x_over_d"], [0.0, 0.0, 0])
            s[0] += r["h_over_d"]
            s[1] += r["u_mean"]
            s[2] += 1
    xs = sorted(sums)
    h = [sums[x][0] / sums[x][2] for x in xs]
    u = [sums[x][1] / sums[x][2] for x in xs]
    dh = nh = du = nu = 0.0
    for r in dem:
        hm, um = interpolate(xs, h, r["x_over_d"]), interpolate(xs, u, r["x_over_d"])
        dh += (hm - r["h_over_d"]) ** 2
        nh += r["h_over_d"] ** 2
        du += (um - r["u_mean"]) ** 2
        nu += r["u_mean"] ** 2
    mean_model = sum(interpolate(xs, u, r["x_over_d"]) for r in dem) / len(dem)
    mean_dem = sum(r["u_mean"] for r in dem) / len(dem)
    outputs = sums[xs[0]][2]
    print(f"h_L2 {math.sqrt(dh / nh):.3f} u_L2 {math.sqrt(du / nu):.3f} u_mean model {mean_model:.2f} "
          f"dem {mean_dem:.2f} (model averaged over its last {a.last:g} sqrt(d/g), {outputs} outputs)")


if __name__ == "__main__":
    main()
