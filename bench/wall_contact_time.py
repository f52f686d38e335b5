#!/usr/bin/env python3
"""The wall dilation a DEM run asks for, against the flow-base contact number Pi.

Reads the rows of basalt_wall_dilation_scan (docs/validation-campaign-models.md, "The wall and
the particles' stiffness"). Per run it finds the dilation at which the column's u_mean equals
the DEM's (linear between scan points) and Pi there; fits delta = a + k Pi on the runs named
with --train; and for every run solves delta = a + k Pi(u_w(delta)) on the scan, printing the
column's u_mean at that root (against the DEM's; for a run solved with another case, such as
another stiffness, the DEM's u_mean is the stored run's and only the absolute value counts).

    python3 bench/wall_contact_time.py scan.csv --train RUN [RUN ...]
"""
import argparse
import csv
import sys
from collections import OrderedDict


def interp(x, xs, ys):
    for i in range(len(xs) - 1):
        a, b = xs[i], xs[i + 1]
        if (a - x) * (b - x) <= 0 and a != b:
            t = (x - a) / (b - a)
            return ys[i] + t * (ys[i + 1] - ys[i])
    return None


def root(xs, gs):
    for i in range(len(xs) - 1):
        if gs[i] == 0:
            return xs[i], i, 0.0
        if gs[i] * gs[i + 1] < 0:
            t = gs[i] / (gs[i] - gs[i + 1])
            return xs[i] + t * (xs[i + 1] - xs[i]), i, t
    return None


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scan")
    ap.add_argument("--train", nargs="+", required=True, help="runs (RUN:CASE keys) the line is fitted on")
    args = ap.parse_args(argv)
    runs = OrderedDict()
    with open(args.scan) as f:
        for r in csv.DictReader(f):
            if r["status"] != "converged":
                continue
            key = r["run"] if r["case"] == r["run"] + "/case.toml" else r["run"] + ":" + r["case"]
            runs.setdefault(key, {"dem": float(r["dem_u_mean"]), "rows": []})["rows"].append(
                (float(r["delta"]), float(r["u_mean"]), float(r["u_w"]), float(r["Pi"])))
    print("run | delta matching the DEM's u_mean | Pi there")
    match = {}
    for k, v in runs.items():
        d, um, uw, pi = zip(*v["rows"])
        rel = [u / v["dem"] - 1 for u in um]
        dm = interp(0.0, rel, d)
        if dm is None:
            print(f"{k} | no match in the scan |")
            continue
        match[k] = (dm, interp(dm, d, pi))
        print(f"{k} | {dm:.4f} | {match[k][1]:.4f}")
    pts = [match[k] for k in args.train if k in match]
    if len(pts) < 2:
        sys.exit("wall_contact_time: fewer than two training runs matched")
    n = len(pts)
    mx = sum(p[1] for p in pts) / n
    my = sum(p[0] for p in pts) / n
    k_ = sum((p[1] - mx) * (p[0] - my) for p in pts) / sum((p[1] - mx) ** 2 for p in pts)
    a = my - k_ * mx
    print(f"\nfit on {n} runs: delta = {a:.4f} + {k_:.4f} Pi\n")
    print("run | training | delta = a + k Pi(u_w) | Pi | column u_mean | against the DEM")
    for key, v in runs.items():
        d, um, uw, pi = zip(*v["rows"])
        g = [d[i] - (a + k_ * pi[i]) for i in range(len(d))]
        r = root(d, g)
        tag = "yes" if key in args.train else "no"
        if r is None:
            print(f"{key} | {tag} | no root in the scan (the dilation runs away) | | |")
            continue
        ds, i, t = r
        u = um[i] + t * (um[min(i + 1, len(um) - 1)] - um[i])
        p = pi[i] + t * (pi[min(i + 1, len(pi) - 1)] - pi[i])
        print(f"{key} | {tag} | {ds:.4f} | {p:.4f} | {u:.3f} | {100 * (u / v['dem'] - 1):+.1f} %")


if __name__ == "__main__":
    main(sys.argv[1:])
