#!/usr/bin/env python3
"""The longitudinal stress of a DEM release against its hydrostatic value, per output time.

    python3 scripts/release_stress.py RUN_DIR [--fields FILE] [--until T] [--every N]

RUN_DIR holds a release's fields_stress.csv (`basalt run` with output.fields_stress,
docs/dem-protocols.md, "Stresses along the slope") and its fields.csv, or --fields names the
fields.csv of the same run stored elsewhere. At each row time the
depth-averaged equations' K is summed over the bin faces where the layer is wet (the hydrostatic
depth-integrated pressure at the face, the mean of its two bins' S_hydrostatic, above 2 rho_p g
d^2): K = sum S_face / sum S_hydrostatic, over all such faces, over those where the layer moves
(the face's mean u above 0.3 sqrt(g d)) and over those where it rests (|u| below 0.1); and the
basal friction of the moving bins, -sum tau_b / sum sigma_b. A single row is one sample of
contact forces, noisy bin by bin; the sums over faces are what the table reports.
"""
import argparse
import os
import sys

from fields_csv import read_rows


def by_time(rows):
    out = {}
    for r in rows:
        out.setdefault(r["t"], []).append(r)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("--fields", help="the run's fields.csv (default RUN_DIR/fields.csv)")
    ap.add_argument("--until", type=float, default=90.0, help="last time, sqrt(d/g) (default 90)")
    ap.add_argument("--every", type=int, default=1, help="every N-th row time (default 1)")
    a = ap.parse_args()
    fields_csv = a.fields or os.path.join(a.run, "fields.csv")
    stress_csv = os.path.join(a.run, "fields_stress.csv")
    for f in (fields_csv, stress_csv):
        if not os.path.isfile(f):
            sys.exit(f"release_stress.py: no {f} (a release run with output.fields_stress = true)")
    fields, stress = by_time(read_rows(fields_csv)), by_time(read_rows(stress_csv))
    print("| t (sqrt(d/g)) | K, wet faces | K, moving | K, resting | mu_b, moving bins | wet faces |")
    print("|---|---|---|---|---|---|")
    for i, t in enumerate(sorted(stress)):
        if t > a.until:
            break
        if i % a.every or t not in fields:
            continue
        s, f = stress[t], fields[t]
        n = len(s)
        sums = {"wet": [0.0, 0.0], "moving": [0.0, 0.0], "resting": [0.0, 0.0]}
        fric, load, wet = 0.0, 0.0, 0
        for k in range(n):
            up = (k - 1) % n  # the face of bin k lies between bins k-1 and k
            s_hyd = 0.5 * (s[k]["S_hydrostatic"] + s[up]["S_hydrostatic"])
            u = 0.5 * (f[k]["u_mean"] + f[up]["u_mean"])
            if s_hyd > 2.0:
                wet += 1
                for key, on in (("wet", True), ("moving", u > 0.3), ("resting", abs(u) < 0.1)):
                    if on:
                        sums[key][0] += s[k]["S_face"]
                        sums[key][1] += s_hyd
            if s[k]["sigma_b"] > 0.5 and f[k]["u_mean"] > 0.3:
                fric -= s[k]["tau_b"]
                load += s[k]["sigma_b"]
        K = {key: (v[0] / v[1] if v[1] > 0 else float("nan")) for key, v in sums.items()}
        mu = fric / load if load > 0 else float("nan")
        print(f"| {t:.1f} | {K['wet']:.3f} | {K['moving']:.3f} | {K['resting']:.3f} | {mu:.3f} | {wet} |")


if __name__ == "__main__":
    main()
