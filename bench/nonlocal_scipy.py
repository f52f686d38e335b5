#!/usr/bin/python3
"""Independent check of basalt's nonlocal fluidity model with scipy's solve_bvp.

The model of docs/nonlocal_model.md written again from its equations (not from the C++): the
first-order system g' = q, q' = (g - g_loc)/xi^2, u' = mu g on 0 < z < h with g(0) = G g_loc(0),
q(h) = 0, u(0) = l_w mu g(0), in the coordinate s = sqrt(h - z), solved by 4th-order
collocation on its own adaptive mesh (basalt: finite differences in z, Thomas algorithm). The
closure constants are read from the calibration file (the model's defaults), the paper's mu(I)
and phi(I) constants are written here.

Usage:
  /usr/bin/python3 bench/nonlocal_scipy.py --basalt BUILD/basalt [--theta 25] [--Ra 0.25] [--M 12]
      [--closure cases/calibration/nonlocal.toml]
Runs `basalt solve` on a case with these values, prints both summaries and the relative
differences; exit status 0 when every difference is below 1e-4.
"""
import argparse
import json
import math
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np
from scipy.integrate import solve_bvp

MU_S, MU_INF, I0 = 0.36, 0.98, 0.90  # paper eq. 4.1
PHI_C, KAPPA = 0.58, 0.14            # paper eq. 4.2 (linear phi(I))


def solve(theta, Ra, M, c):
    mu = math.tan(math.radians(theta))
    I = I0 * (mu - MU_S) / (MU_INF - mu)
    phi = PHI_C - KAPPA * I
    h = M / phi
    xi = c["A"] / math.sqrt(mu - MU_S)
    slip = max(0.0, 1.0 - Ra / c["critical_roughness"])
    x = mu / 0.5  # tan(theta)/mu_pw, the case's wall friction 0.5
    l_s0 = 2.09 * (x / (1.05 - x)) ** 0.42 if slip > 0 else 0.0  # paper eq. 3.5
    l_w = c["wall_slip_factor"] * l_s0 * slip
    G = c["wall_fluidity_rough"] + c["wall_fluidity_slip"] * slip
    k = I * math.sqrt(math.cos(math.radians(theta)) * phi) / mu  # g_loc = k sqrt(h - z)
    g_w = G * k * math.sqrt(h)
    # In s = sqrt(h - z) the local fluidity k s is smooth up to the surface (s = 0), where its
    # sqrt(h - z) would defeat collocation; dz = -2 s ds.
    def rhs(s, y):  # y = (g, q = dg/dz, u)
        return np.vstack([-2 * s * y[1], -2 * s * (y[0] - k * s) / xi**2, -2 * s * mu * y[0]])

    def bc(y_top, y_base):  # s = 0 is the surface, s = sqrt(h) the base
        return np.array([y_top[1], y_base[0] - g_w, y_base[2] - l_w * mu * g_w])

    s = np.linspace(0.0, math.sqrt(h), 400)
    y = np.vstack([k * s, np.zeros_like(s), np.zeros_like(s)])
    sol = solve_bvp(rhs, bc, s, y, tol=1e-9, max_nodes=200000)
    if sol.status != 0:
        raise RuntimeError(f"solve_bvp: {sol.message}")
    ss = np.linspace(0.0, math.sqrt(h), 200001)
    u = sol.sol(ss)[2]
    # phi is constant: the mass-weighted mean is the depth mean, int u dz = int u 2 s ds
    u_mean = np.trapz(u * 2 * ss, ss) / h
    u_s, u_b, u_wall = float(u[0]), float(sol.sol(math.sqrt(h - 0.5))[2]), float(u[-1])
    return {"u_s": u_s, "u_mean": float(u_mean), "u_b": u_b, "u_wall": u_wall, "h": h, "xi": xi, "wall_fluidity_ratio": G,
            "wall_slip_length": l_w, "nodes": int(sol.x.size)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--basalt", required=True)
    ap.add_argument("--theta", type=float, default=25.0)
    ap.add_argument("--Ra", type=float, default=0.25)
    ap.add_argument("--M", type=float, default=12.0)
    here = Path(__file__).resolve().parent.parent
    ap.add_argument("--closure", default=str(here / "cases/calibration/nonlocal.toml"))
    a = ap.parse_args()
    closure = tomllib.loads(Path(a.closure).read_text())["nonlocal"]
    ref = solve(a.theta, a.Ra, a.M, closure)
    with tempfile.TemporaryDirectory() as tmp:
        case = Path(tmp) / "case.toml"
        base = (f'kind = "lattice"\nsize_ratio = 2.0\nroughness = {a.Ra!r}\n' if a.Ra > 0
                else 'kind = "flat"\n')
        case.write_text(f'name = "nonlocal_scipy"\n[particles]\nd = 0.005\nsize_spread = 0.1\n'
                        f'density = 2650.0\nyoungs_modulus = 5.0e7\npoisson_ratio = 0.4\n'
                        f'restitution = 0.8\nfriction = 0.5\n[base]\n{base}wall_friction = 0.5\n'
                        f'[flow]\ntheta_deg = {a.theta!r}\nH_over_d = 20.0\n'
                        f'[continuum]\nmodels = ["nonlocal"]\nhold_up_over_d = {a.M!r}\nnonlocal_wall = "calibrated"\n')
        subprocess.run([a.basalt, "solve", str(case), "--out", str(Path(tmp) / "o"), "--no-plot"],
                       check=True, capture_output=True, text=True)
        b = json.loads((Path(tmp) / "o" / "summary.json").read_text())
    b["u_wall"] = b["u_wall"] if "u_wall" in b else float("nan")
    print(json.dumps({"scipy": ref, "basalt": {k: b.get(k) for k in ref}}, indent=1))
    worst = 0.0
    for k in ("u_s", "u_mean", "u_b", "u_wall", "xi", "wall_fluidity_ratio", "wall_slip_length"):
        # a velocity that vanishes (no wall slip) is compared on the scale of u_s
        scale = max(abs(ref[k]), 1e-9 * ref["u_s"]) if k.startswith("u_") else max(abs(ref[k]), 1e-300)
        d = abs(b[k] - ref[k]) / scale
        worst = max(worst, d)
        print(f"{k:20s} scipy {ref[k]:.8g}  basalt {b[k]:.8g}  rel diff {d:.2e}")
    print(f"worst relative difference {worst:.2e}")
    return 0 if worst < 1e-4 else 1


if __name__ == "__main__":
    sys.exit(main())
