#!/usr/bin/python3
"""Layering and in-plane order of the flow near the base, from LAMMPS-style particle dumps.

Reads dumps written by basalt (`snapshot_format = "lammps"`, columns id type x y z vx vy vz
radius) or by an exported LIGGGHTS/LAMMPS deck (`basalt export`: ... radius mass), so that the
same analysis applies to both engines. For the frames at or after --first-step it reports:

  * the mass flux per unit width, sum(m u_x)/(L W), per frame (kg/(m s));
  * the number density of flow-particle centres n(z) in bins of --dz (d units): layering near a
    wall shows as sharp peaks, which 1 d bins cannot resolve (a 1 d bin may hold the centres of
    one or two layers, so a centre-binned "packing fraction" there is no packing fraction);
  * for each layer (the band between successive minima of n(z) below --z-max) the hexatic order
    of the layer's particles: psi6_i = mean over in-plane neighbours (closer than 1.35 d, same
    band) of exp(6 i angle). The local order <|psi6_i|> is about 0.3-0.45 in a disordered
    layer and near 1 in a crystalline one; the global order |<psi6_i>| is near 0 unless the
    layer's crystal has one orientation across the box, as one templated by a regular base does;
  * the mean velocity u_x of each layer.

Usage: /usr/bin/python3 scripts/basal_order.py DUMP --d 0.005 [--first-step N] [--last N] [--density 2650]
"""
import argparse
import math
import sys

import numpy as np


def frames(path):
    """Yield (step, box, columns dict) for every frame of a LAMMPS text dump."""
    with open(path) as f:
        while True:
            line = f.readline()
            if not line:
                return
            if not line.startswith("ITEM: TIMESTEP"):
                continue
            step = int(f.readline())
            f.readline()
            n = int(f.readline())
            f.readline()
            box = [tuple(map(float, f.readline().split()[:2])) for _ in range(3)]
            names = f.readline().split()[2:]
            data = np.loadtxt([f.readline() for _ in range(n)], ndmin=2)
            yield step, box, {k: data[:, i] for i, k in enumerate(names)}


def psi6(x, y, L, W, rc):
    """Per-particle hexatic order parameter in a periodic L x W plane (neighbours closer than rc)."""
    n = len(x)
    out = np.zeros(n, dtype=complex)
    if n < 2:
        return out
    dx = x[None, :] - x[:, None]
    dy = y[None, :] - y[:, None]
    dx -= L * np.round(dx / L)
    dy -= W * np.round(dy / W)
    r2 = dx * dx + dy * dy
    near = (r2 < rc * rc) & (r2 > 0)
    z = np.exp(6j * np.arctan2(dy, dx)) * near
    cnt = near.sum(axis=1)
    ok = cnt > 0
    out[ok] = z[ok].sum(axis=1) / cnt[ok]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dump")
    ap.add_argument("--d", type=float, required=True, help="mean flow-particle diameter (m)")
    ap.add_argument("--density", type=float, default=2650.0)
    ap.add_argument("--first-step", type=int, default=0)
    ap.add_argument("--last", type=int, default=0, help="only the last N frames (after --first-step)")
    ap.add_argument("--flow-type", type=int, default=1)
    ap.add_argument("--dz", type=float, default=0.05, help="n(z) bin width in d")
    ap.add_argument("--z-max", type=float, default=4.0, help="layers analysed below this height (d)")
    a = ap.parse_args()
    d = a.d
    edges = np.arange(-0.5, 12.0 + 1e-9, a.dz)
    flux, kept = [], []
    L = W = None
    for step, box, c in frames(a.dump):
        if step < a.first_step:
            continue
        L, W = box[0][1] - box[0][0], box[1][1] - box[1][0]
        f = c["type"] == a.flow_type
        x, y, z, u, r = c["x"][f], c["y"][f], c["z"][f] / d, c["vx"][f], c["radius"][f]
        m = a.density * 4.0 / 3.0 * math.pi * r**3
        flux.append((step, float(np.sum(m * u)) / (L * W)))
        kept.append((x, y, z, u))
    if a.last > 0:
        flux, kept = flux[-a.last:], kept[-a.last:]
    if not kept:
        sys.exit(f"basal_order: no frame at or after step {a.first_step} in {a.dump}")
    hist = sum(np.histogram(z, bins=edges)[0] for _, _, z, _ in kept)
    nf = len(kept)
    centres = 0.5 * (edges[1:] + edges[:-1])
    dens = hist / nf / (L * W / d**2) / a.dz  # centres per d^3
    print(f"# {a.dump}: {nf} frames from step {flux[0][0]}; box {L:.5g} x {W:.5g} m")
    print("# mass flux per frame (kg/(m s)): " + " ".join(f"{q:.2f}" for _, q in flux))
    print(f"# mean flux {np.mean([q for _, q in flux]):.3f} kg/(m s)")
    # layers: bands between minima of n(z) (three-bin smoothing) below z_max
    s = np.convolve(dens, np.ones(3) / 3, mode="same")
    lo = np.searchsorted(centres, -0.3)
    hi = np.searchsorted(centres, a.z_max)
    mins = [i for i in range(lo + 1, hi) if s[i] <= s[i - 1] and s[i] < s[i + 1]]
    bounds = [edges[lo]] + [edges[i + 1] for i in mins] + [a.z_max]
    print("# n(z): centres per d^3 in bins of %.3g d (z of the bin centre, in d)" % a.dz)
    for zc, v in zip(centres, dens):
        if zc < a.z_max + 1:
            print(f"n  {zc:6.3f}  {v:7.3f}")
    print("# layer  z_lo  z_hi  peak_z  particles/d^2  <|psi6|>  |<psi6>|  u_x/sqrt(gd)")
    for k in range(len(bounds) - 1):
        z0, z1 = bounds[k], bounds[k + 1]
        if z1 - z0 < 0.2:
            continue
        loc, glob, npd, uu = [], [], [], []
        for x, y, z, u in kept:
            sel = (z >= z0) & (z < z1)
            p = psi6(x[sel], y[sel], L, W, 1.35 * d)
            if len(p):
                loc.append(np.mean(np.abs(p)))
                glob.append(abs(np.mean(p)))
                uu.append(np.mean(u[sel]))
            npd.append(sel.sum() / (L * W / d**2))
        if np.mean(npd) == 0:
            continue  # the band below the first layer (inside the base)
        band = (centres >= z0) & (centres < z1)
        peak = centres[band][np.argmax(dens[band])] if band.any() else float("nan")
        print(f"layer {k}  {z0:5.2f} {z1:5.2f}  {peak:5.2f}  {np.mean(npd):6.3f}  "
              f"{np.mean(loc) if loc else float('nan'):.3f}  {np.mean(glob) if glob else float('nan'):.3f}  "
              f"{np.mean(uu) / math.sqrt(9.81 * d) if uu else float('nan'):.3f}")


if __name__ == "__main__":
    main()
