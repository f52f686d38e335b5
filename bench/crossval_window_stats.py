#!/usr/bin/env python3
"""Standard deviation of the mean over a window of W samples, from a long per-sample record.

    bench/crossval_window_stats.py SERIES.csv --window W [--prefix NAME] [--skip N]

SERIES.csv: bench/cg_series.cpp output (t, mass_flux, u_layer, u0, T0, phi0, u1, ...).
For the quantities the cross-validation test compares (mass_flux, u_layer, u_b = u0,
T_b = T0, phi_bulk = phi3, slip_ratio = u_b/u_layer, u_b_over_sqrt_T_b), prints flat JSON lines "NAME_sd_window_Q": s, where s^2 is the
variance of a W-sample mean estimated two ways, and the larger is printed:
  * from the autocovariance C(k) of the whole record: s^2 = (1/W^2) sum_{|k|<W} (W - |k|) C(k);
  * from the spread of the means of the non-overlapping W-windows of the record;
also the standard error of the whole record's mean (se_record: blocks of W, 2W, 3W samples,
the largest) and Sokal's tau_int (samples).
Row quantities are ratios of means in the profile (u = <M v>/<M>); they are linearised with the
row's phi as the mass weight: y = phi (q - <phi q>/<phi>)/<phi> + <phi q>/<phi>. Also prints
the per-sample sd and the mean. Needs numpy.
"""
import argparse
import csv
import math

import numpy as np

from autocorr import autocov, tau_int  # (same folder)

QUANTITIES = {"mass_flux": ("mass_flux", None), "u_layer": ("u_layer", None),
              "u_b": ("u0", "phi0"), "T_b": ("T0", "phi0"), "phi_bulk": ("phi3", None)}


def window_variance(x, w):
    """Variance of a w-sample mean: from the autocovariance summed with triangular weights up
    to lag w - 1 (no truncation window: a slow component of small variance under fast noise
    would be cut off by Sokal's window), and from the spread of non-overlapping w-windows."""
    c = autocov(x)
    k = np.arange(1, w)
    v_acf = (w * c[0] + 2 * np.sum((w - k) * c[1:w])) / w**2
    nb = len(x) // w
    means = np.array([np.mean(x[i * w:(i + 1) * w]) for i in range(nb)])
    v_blocks = np.var(means, ddof=1) if nb >= 2 else float("nan")
    return v_acf, v_blocks


def record_error(x, w):
    """Standard error of the whole record's mean: the largest blocking estimate over blocks of
    w, 2w and 3w samples that leave at least 5 blocks."""
    best = 0.0
    for b in (w, 2 * w, 3 * w):
        nb = len(x) // b
        if nb < 5:
            continue
        means = np.array([np.mean(x[i * b:(i + 1) * b]) for i in range(nb)])
        best = max(best, math.sqrt(np.var(means, ddof=1) / nb))
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("series")
    ap.add_argument("--window", type=int, required=True, help="samples per window")
    ap.add_argument("--prefix", default="")
    ap.add_argument("--skip", type=int, default=0)
    a = ap.parse_args()
    rows = list(csv.DictReader(l for l in open(a.series) if not l.startswith("#")))[a.skip:]
    rows = [r for r in rows if all(v not in (None, "") for v in r.values())]
    p = a.prefix + "_" if a.prefix else ""
    print(f'  "{p}samples": {len(rows)},')
    print(f'  "{p}window_samples": {a.window},')
    series = {}
    for name, (col, weight) in QUANTITIES.items():
        q = np.array([float(r[col]) for r in rows])
        if weight:
            wgt = np.array([float(r[weight]) for r in rows])
            qbar = np.sum(wgt * q) / np.sum(wgt)
            series[name] = wgt * (q - qbar) / np.mean(wgt) + qbar
        else:
            series[name] = q
    # Ratios of means, linearised about the record's means: the slip ratio u_b / u_layer and
    # u_b / sqrt(T_b) (the layer's slow speed-ups and slow-downs cancel in both).
    ub, ul, tb = series["u_b"], series["u_layer"], series["T_b"]
    r = np.mean(ub) / np.mean(ul)
    series["slip_ratio"] = r * (1 + (ub / np.mean(ub) - 1) - (ul / np.mean(ul) - 1))
    f = np.mean(ub) / math.sqrt(np.mean(tb))
    series["u_b_over_sqrt_T_b"] = f * (1 + (ub / np.mean(ub) - 1) - 0.5 * (tb / np.mean(tb) - 1))
    for name, y in series.items():
        v_acf, v_blocks = window_variance(y, a.window)
        s = math.sqrt(max(v_acf, v_blocks))
        print(f'  "{p}sd_window_{name}": {s:.6g},')
        print(f'  "{p}sd_window_acf_{name}": {math.sqrt(v_acf):.6g},')
        print(f'  "{p}sd_window_blocks_{name}": {math.sqrt(v_blocks):.6g},')
        print(f'  "{p}se_record_{name}": {record_error(y, a.window):.6g},')
        print(f'  "{p}tau_int_sokal_{name}": {tau_int(y)[0]:.4g},')
        print(f'  "{p}sd_sample_{name}": {math.sqrt(autocov(y)[0]):.6g},')
        print(f'  "{p}mean_{name}": {np.mean(y):.8g},')

if __name__ == "__main__":
    main()
