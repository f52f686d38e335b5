#!/usr/bin/env python3
"""Integrated autocorrelation times of per-sample series (docs/coarse-graining-errors.md).

    bench/autocorr.py SERIES.csv [--dt 0.01] [--columns a,b,...] [--skip N]

SERIES.csv: basalt's series.csv (t, kinetic_energy, z_com, mass_flux) or the output of
bench/cg_series.cpp (t, mass_flux, u_layer, u0, T0, phi0, ...); '#' lines are skipped.
For each column: tau_int = 1/2 + sum_{t=1}^{W} rho(t) (var(mean) = 2 tau_int sigma^2 / N) with
Sokal's automatic window (the smallest W with W >= 6 tau_int(W)), its statistical error
sqrt(2 (2W + 1) / N) tau_int, and the exponential time from the ACF's first drop below 1/e.
Times in samples and in seconds (--dt, the sample interval). Needs numpy.
"""
import argparse
import csv
import math

import numpy as np


def autocov(x):
    """Autocovariance C(k), k = 0 .. n-1, of a series about its mean (FFT, zero-padded)."""
    x = np.asarray(x, float) - np.mean(x)
    n = len(x)
    f = np.fft.rfft(x, 2 * n)
    return np.fft.irfft(f * np.conj(f))[:n] / n


def acf(x):
    c = autocov(x)
    return c / c[0]


def tau_int(x, c=6.0):
    r = acf(x)
    n = len(x)
    tau = 0.5
    for w in range(1, n // 2):
        tau += r[w]
        if w >= c * tau:
            return tau, w, math.sqrt(2.0 * (2 * w + 1) / n) * tau
    return tau, n // 2, float("nan")


def e_fold(x):
    r = acf(x)
    below = np.nonzero(r < math.exp(-1))[0]
    return float(below[0]) if len(below) else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("series")
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--columns", default="")
    ap.add_argument("--skip", type=int, default=0, help="drop the first N samples")
    a = ap.parse_args()
    rows = list(csv.DictReader(l for l in open(a.series) if not l.startswith("#")))[a.skip:]
    rows = [r for r in rows if all(v not in (None, "") for v in r.values())]  # an unfinished last line
    cols = a.columns.split(",") if a.columns else [k for k in rows[0] if k != "t"]
    print(f"{len(rows)} samples, dt = {a.dt} s")
    print(f"{'column':>14} {'mean':>11} {'rel.sd':>8} {'tau_int':>8} {'+-':>6} {'tau_int/s':>9} {'W':>5} {'t_1/e/s':>8}")
    for k in cols:
        x = np.array([float(r[k]) for r in rows])
        if not np.all(np.isfinite(x)):
            continue
        t, w, e = tau_int(x)
        print(f"{k:>14} {np.mean(x):11.5g} {np.std(x) / abs(np.mean(x)):8.3g} {t:8.1f} {e:6.1f} "
              f"{t * a.dt:9.3f} {w:5d} {e_fold(x) * a.dt:8.3f}")


if __name__ == "__main__":
    main()
