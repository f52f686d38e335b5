#!/usr/bin/env python3
"""Row-by-row comparison of two DEM profiles with standard errors: z-scores of u, phi, T."""
import csv
import math
import sys


def read(path):
    rows = list(csv.DictReader(l for l in open(path) if not l.startswith("#")))
    return {round(float(r["z_over_d"]), 6): r for r in rows}


a, b = read(sys.argv[1]), read(sys.argv[2])
common = sorted(set(a) & set(b))
print(f"{'z/d':>5} " + " ".join(f"{q:>22}" for q in ("u", "phi", "T")))
worst = 0.0
for z in common:
    cells = []
    for q in ("u", "phi", "T"):
        num = lambda v: float(v) if v not in ("", "nan") else float("nan")  # "" = undefined
        va, vb = num(a[z][q]), num(b[z][q])
        ea, eb = num(a[z][q + "_err"]), num(b[z][q + "_err"])
        s = math.hypot(ea, eb)
        zs = (va - vb) / s if s > 0 else float("nan")
        if z <= max(common) - 1.0:
            worst = max(worst, abs(zs))
        cells.append(f"{va:8.4g} {vb:8.4g} {zs:+5.1f}")
    print(f"{z:5.1f} " + " ".join(cells))
print(f"largest |z| below the top row: {worst:.2f}")
