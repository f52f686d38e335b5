#!/usr/bin/python3
"""Independent implementation of basalt's steady EKT column model with scipy's solve_bvp.

Same equations as docs/column-equations.md (mass coordinate m, m = 0 at the free surface and m = M at
the base), written from the formulas, not from the C++ code, and discretised differently:
solve_bvp's 4th-order collocation with its own adaptive mesh, in the variable xi = ln m, with
u, z and the centre-of-mass integral carried as extra ODE components instead of quadratures.

Usage:
  /usr/bin/python3 bench/column_scipy.py [--theta 25] [--Ra 0.45] [--M 22] [--tol 1e-8]
         [--basalt PATH_TO_column_reference]   # compare with basalt's column_reference output
Prints a JSON summary (and, with --basalt, the relative differences).
"""
import argparse
import json
import math
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import brentq, minimize_scalar

SQRT_PI = math.sqrt(math.pi)


class Kinetics:
    """EKT closures (Berzi notation, G = phi g0), vectorised over numpy arrays."""

    def __init__(self, e_n=0.8, mu_p=0.5, phi_c=0.58, phi_rcp=0.64, berzi_lambda=True):
        self.e = e_n
        # Chialvo & Sundaresan effective restitution (clamped at 0)
        self.e_eff = max(0.0, e_n - 1.5 * mu_p * math.exp(-3.0 * mu_p))
        self.phi_c, self.phi_rcp = phi_c, phi_rcp
        self.lam = 1.0 + (math.pi / 12.0) * (3.0 * e_n - 1.0) / (3.0 - e_n) if berzi_lambda else 1.0

    def g0(self, phi):
        cs = (2.0 - phi) / (2.0 * (1.0 - phi) ** 3)
        w = np.where(phi > 0.4, ((phi - 0.4) / (self.phi_c - 0.4)) ** 2, 0.0)
        return (1.0 - w) * cs + w * 2.0 / (self.phi_c - phi)

    def dg0(self, phi):
        cs = (2.0 - phi) / (2.0 * (1.0 - phi) ** 3)
        dcs = (5.0 - 2.0 * phi) / (2.0 * (1.0 - phi) ** 4)
        s = (phi - 0.4) / (self.phi_c - 0.4)
        w = np.where(phi > 0.4, s * s, 0.0)
        dw = np.where(phi > 0.4, 2.0 * s / (self.phi_c - 0.4), 0.0)
        jam = 2.0 / (self.phi_c - phi)
        return (1.0 - w) * dcs + w * jam / (self.phi_c - phi) + dw * (jam - cs)

    def coefficients(self, phi):
        e, ee = self.e, self.e_eff
        g0 = self.g0(phi)
        G = phi * g0
        J = (0.5 * (1 + e) + (math.pi / 32) * (5 + 2 * (1 + e) * (3 * e - 1) * G) * (5 + 4 * (1 + e) * G)
             / ((24 - 6 * (1 - e) ** 2 - 5 * (1 - e * e)) * G * G)) * self.lam
        Mc = 0.5 * (1 + e) + (9 * math.pi / 144) * (5 + 3 * (2 * e - 1) * (1 + e) ** 2 * G) * (5 + 6 * (1 + e) * G) \
            / ((16 - 7 * (1 - e)) * (1 + e) * G * G)
        X = 1 + 26 * (1 - ee) / 15 * np.maximum(phi - 0.49, 0.0) / (self.phi_rcp - phi)
        f1 = phi * (1 + 2 * (1 + e) * G)
        f2 = 8 * phi * G * J / (5 * SQRT_PI)
        f3 = 12 * (1 - ee * ee) * phi * G / SQRT_PI
        f4 = 4 * phi * G * Mc / SQRT_PI
        return g0, J, X, f1, f2, f3, f4

    def phi_of_p(self, p):
        """phi with f1(phi) = p, Newton in zeta = logit(phi/phi_c) (vectorised)."""
        p = np.clip(np.asarray(p, dtype=float), 1e-300, 1e300)
        zeta = np.clip(np.log(p) - math.log(2.0), -700.0, 36.0)
        b = 2 * (1 + self.e)
        for _ in range(60):
            phi = self.phi_c / (1 + np.exp(-zeta))
            g0 = self.g0(phi)
            f1 = phi * (1 + b * phi * g0)
            df1 = 1 + b * (2 * phi * g0 + phi * phi * self.dg0(phi))
            step = (np.log(f1) - np.log(p)) / (df1 / f1 * phi * (self.phi_c - phi) / self.phi_c)
            zeta = np.clip(zeta - step, -700.0, 36.0)
            if np.max(np.abs(step)) < 1e-14:
                break
        return self.phi_c / (1 + np.exp(-zeta))

    def mu_local(self, phi):
        _, _, X, f1, f2, f3, _ = self.coefficients(phi)
        return f2 * np.sqrt(f2 / f3 * X) / (f1 * f2 / f3 * X)

    def dense_phi(self, tan_theta):
        top = self.phi_c * (1 - 1e-12)
        res = minimize_scalar(lambda x: -self.mu_local(x), bounds=(0.3, top), method="bounded",
                              options={"xatol": 1e-12})
        return brentq(lambda x: self.mu_local(x) - tan_theta, res.x, top, xtol=1e-15)


class Column:
    def __init__(self, theta=25.0, Ra=0.45, M=22.0, e_w=0.8, m_eps=1e-6, kin=None, wall=None, layer=None,
                 length_floor=False, layer_dissipated=0.0):
        self.k = kin or Kinetics()
        th = math.radians(theta)
        self.c, self.s, self.t = math.cos(th), math.sin(th), math.tan(th)
        self.M, self.m_eps, self.Ra, self.e_w = M, m_eps, Ra, e_w
        self.sin2 = 0.75 * Ra
        self.cos_psi = math.sqrt(1 - self.sin2)
        self.phi_star = self.k.dense_phi(self.t)
        # calibrated wall (docs/column-calibrated-wall.md): (dilation, slip factor) or None for the energy flux
        self.wall = wall
        # the wall layer (W3): factor omega on f2 over the first x_w of mass, a logistic edge 0.1 wide
        self.layer = layer
        # (W4) the share chi of the layer's extra shear work (1 - omega) S gamma dissipated where it is done
        self.chi = layer_dissipated
        # the correlation length floored at one diameter (no more dissipation than uncorrelated collisions)
        self.length_floor = length_floor
        if wall is not None:
            f1w = self.k.coefficients(np.array([self.phi_star - wall[0]]))[3][0]
            self.lnT_wall = math.log(self.c * M / f1w)
            x = self.t / 0.5  # tan(theta)/mu_pw, the paper's flat-base slip length (eq. 3.5)
            self.wall_slip = wall[1] * 2.09 * (x / (1.05 - x)) ** 0.42

    def fields(self, m, lnT):
        T = np.exp(np.clip(lnT, -40.0, 40.0))
        phi = self.k.phi_of_p(self.c * m / T)
        g0, J, X, f1, f2, f3, f4 = self.k.coefficients(phi)
        omega = 1.0
        if self.layer is not None:
            om, x_w = self.layer
            omega = 1 - (1 - om) / (1 + np.exp((self.M - m - x_w) / 0.1))
        gamma = self.s * m / (omega * f2 * np.sqrt(T))
        L = np.sqrt(f2 / f3) * X ** 1.5 * gamma / np.sqrt(T)  # the closure's f2, the actual shear
        if self.length_floor:
            L = np.maximum(L, 1.0)
        Gamma = f3 * T ** 1.5 / L
        # the fluctuation energy's source: the shear work less what the layer dissipates in place
        source = self.s * m * gamma * (1 - self.chi * (1 - omega))
        return T, phi, gamma, Gamma, f4, g0, J, source

    def base(self, lnT_b):
        T, phi, gamma, Gamma, f4, g0, J, _ = self.fields(np.array([self.M]), np.array([lnT_b]))
        if self.wall is not None:  # Navier slip on the wall's shear rate; Q_b is the interior's
            return self.wall_slip * gamma[0], float("nan"), float("nan"), T[0], phi[0]
        T, phi, g0, J = T[0], phi[0], g0[0], J[0]
        e = self.k.e
        G = phi * g0
        F = 0.5 * (1 + e) + 1 / (4 * G)
        B = math.pi * (1 + 5 / (8 * G)) / (12 * math.sqrt(2))
        K = 2 * (1 - self.cos_psi) / self.sin2 - self.cos_psi
        ratio = math.sqrt(math.pi / 2) * self.t * (
            (2 ** 1.5 * J - 5 * F * (1 + B) * self.sin2) / (3 * math.sqrt(2) * J * K) + 5 * F / (math.sqrt(2) * J))
        u_b = ratio * math.sqrt(T)
        D_b = math.sqrt(2 / math.pi) * (1 - self.e_w) * self.c * self.M * math.sqrt(T) * \
            2 * (1 - self.cos_psi) / self.sin2
        return u_b, self.s * self.M * u_b - D_b, D_b, T, phi

    def rhs(self, xi, y):
        m = np.exp(xi)
        lnT, Q = y[0], y[1]
        T, phi, gamma, Gamma, f4, _, _, source = self.fields(m, lnT)
        return np.vstack([
            m * Q / (f4 * phi * T ** 1.5),       # d lnT / d xi
            -m * (source - Gamma) / phi,         # dQ / d xi
            -m * gamma / phi,                    # du / d xi
            -m / phi,                            # dz / d xi
            m * m / phi,                         # d/dxi of int (m/phi) dm
        ])

    def bc(self, ya, yb):
        u_b, Q_b, _, _, _ = self.base(yb[0])
        if self.wall is not None:  # wall temperature moved from the core's to T_w by lambda
            f1s = self.k.coefficients(np.array([self.phi_star]))[3][0]
            target = (1 - self.lam) * math.log(self.c * self.M / f1s) + self.lam * self.lnT_wall
            return np.array([ya[1], ya[4], yb[0] - target, yb[2] - u_b, yb[3]])
        return np.array([ya[1], ya[4], yb[1] - self.lam * Q_b, yb[2] - u_b, yb[3]])

    def solve(self, tol=1e-8, max_nodes=200000, verbose=0):
        """Flux homotopy lambda: 0 -> 1 with step doubling/halving (near-jammed flows need small
        first steps: T_b grows by orders of magnitude), then the final solve at tol."""
        # log spacing at the top, uniform bulk, and a refined band at the base
        bulk = np.linspace(1.0, self.M - 2.0, 100, endpoint=False)
        base = self.M - 2.0 * (1.0 - np.linspace(0.0, 1.0, 60)) ** 2
        xi = np.concatenate([np.linspace(math.log(self.m_eps), 0.0, 40, endpoint=False),
                             np.log(bulk), np.log(base)])
        m = np.exp(xi)
        f1s = self.k.coefficients(np.array([self.phi_star]))[3][0]
        y = np.zeros((5, xi.size))
        y[0] = np.log(self.c * (m + 0.5) / f1s)
        y[3] = (self.M - m) / self.phi_star
        y[4] = m * m / (2 * self.phi_star)

        def attempt(lam, x0, y0, t):
            self.lam = lam
            return solve_bvp(self.rhs, self.bc, x0, y0, tol=t, max_nodes=max_nodes,
                             verbose=verbose)

        sol = attempt(0.0, xi, y, 1e-4)
        if sol.status != 0:
            raise RuntimeError(f"solve_bvp failed at lambda=0: {sol.message}")
        lam, step = 0.0, 0.05
        while lam < 1.0:
            target = min(1.0, lam + step)
            trial = attempt(target, sol.x, sol.y, 1e-4)
            if trial.status == 0:
                sol, lam, step = trial, target, min(0.5, 2 * step)
            else:
                step *= 0.5
                if step < 1e-3:
                    raise RuntimeError(f"solve_bvp homotopy stalled at lambda={lam}: {trial.message}")
        sol = attempt(1.0, sol.x, sol.y, tol)
        if sol.status != 0:
            raise RuntimeError(f"solve_bvp failed at lambda=1: {sol.message}")
        return sol

    def summary(self, sol):
        xi = sol.x
        y = sol.y
        lnT_b = y[0, -1]
        u_b, Q_b, D_b, T_b, phi_b = self.base(lnT_b)
        if self.wall is not None:
            Q_b = y[1, -1]
        m = np.exp(xi)
        T, phi, gamma, Gamma, f4, _, _, _ = self.fields(m, y[0])
        tail = self.m_eps * self.m_eps / phi[0]
        z_cm = (y[4, -1] + tail) / self.M
        # u at z = 0.5 (the paper's lowest bin): root of z(xi) = 0.5 on the dense output
        xi_half = brentq(lambda x: sol.sol(x)[3] - 0.5, xi[0] + 1e-9, xi[-1])
        u_half = sol.sol(xi_half)[2]
        # h_b = 3 z_c, z_c: e-folding height of the excess shear rate over the Bagnold core
        _, _, X, f1s, f2s, _, _ = self.k.coefficients(np.array([self.phi_star]))
        xs = np.linspace(math.log(0.3 * self.M), xi[-1], 20001)[::-1]
        ys = sol.sol(xs)
        ms = np.exp(xs)
        _, _, gam, _, _, _, _, _ = self.fields(ms, ys[0])
        core = self.s * ms / (f2s[0] * np.sqrt(self.c * ms / f1s[0]))
        ex = np.log(np.abs(gam - core))
        target = ex[0] - 1.0
        i = int(np.argmax(ex <= target))
        w = (ex[i - 1] - target) / (ex[i - 1] - ex[i])
        z_c = ys[3, i - 1] + w * (ys[3, i] - ys[3, i - 1])
        return {"u_wall": float(u_b), "T_wall": float(T_b), "phi_wall": float(phi_b),
                "Q_base": float(Q_b), "D_base": float(D_b), "u_s": float(y[2, 0]),
                "u_b": float(u_half), "h": float(2 * z_cm), "h_b": float(3 * z_c),
                "nodes": int(xi.size)}


def run_basalt(binary, theta, Ra, M, extra=(), phi_c=None, wall=None, layer=None, length_floor=False,
               layer_dissipated=0.0):
    head = [binary] + (["--phi-c", repr(phi_c)] if phi_c is not None else [])
    head += ["--wall", repr(wall[0]), repr(wall[1])] if wall is not None else []
    head += ["--wall-layer", repr(layer[0]), repr(layer[1])] if layer is not None else []
    head += ["--layer-dissipated", repr(layer_dissipated)] if layer_dissipated else []
    head += ["--length-floor"] if length_floor else []
    out = subprocess.run([*head, str(theta), str(Ra), str(M), *map(str, extra)],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--theta", type=float, default=25.0)
    ap.add_argument("--Ra", type=float, default=0.45)
    ap.add_argument("--M", type=float, default=22.0)
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--basalt", default=None, help="path of bench's column_reference binary")
    ap.add_argument("--phi-c", type=float, default=0.58,
                    help="jamming fraction of the closures (0.58: the paper; the case files' default is calibrated)")
    ap.add_argument("--wall", type=float, nargs=2, metavar=("DILATION", "SLIP_FACTOR"), default=None,
                    help="the calibrated wall with these values instead of the base energy flux")
    ap.add_argument("--wall-layer", type=float, nargs=2, metavar=("OMEGA", "MASS"), default=None,
                    help="with --wall: its wall layer (W3), the factor on f2 and the layer's mass")
    ap.add_argument("--layer-dissipated", type=float, default=0.0, metavar="CHI",
                    help="with --wall-layer: the share of the layer's extra shear work dissipated in place (W4)")
    ap.add_argument("--length-floor", action="store_true",
                    help="the correlation length floored at d (the case files' calibrated column)")
    ap.add_argument("--basalt-mesh", nargs=3, metavar=("DENSITY", "REFINE_TOL", "MAX_REFINEMENTS"), default=(),
                    help="mesh of the basalt side (column_reference's optional arguments); default its own")
    args = ap.parse_args()
    if args.wall_layer is not None and args.wall is None:
        ap.error("--wall-layer needs --wall")
    if args.layer_dissipated and args.wall_layer is None:
        ap.error("--layer-dissipated needs --wall-layer")
    col = Column(args.theta, args.Ra, args.M, kin=Kinetics(phi_c=args.phi_c), wall=args.wall,
                 layer=args.wall_layer, length_floor=args.length_floor, layer_dissipated=args.layer_dissipated)
    t0 = time.perf_counter()
    sol = col.solve(tol=args.tol)
    wall = time.perf_counter() - t0
    s = col.summary(sol)
    s["wall_time_s"] = wall
    print(json.dumps({"scipy": s}, indent=1))
    if args.basalt:
        b = run_basalt(args.basalt, args.theta, args.Ra, args.M, extra=args.basalt_mesh, phi_c=args.phi_c,
                       wall=args.wall, layer=args.wall_layer, length_floor=args.length_floor,
                       layer_dissipated=args.layer_dissipated)
        worst = 0.0
        for key in ("u_wall", "T_wall", "phi_wall", "u_s", "u_b", "h", "h_b", "Q_base"):
            d = abs(s[key] - b[key]) / abs(b[key])
            worst = max(worst, d)
            print(f"{key:10s} scipy {s[key]:.8f}  basalt {b[key]:.8f}  rel diff {d:.2e}")
        print(f"worst relative difference {worst:.2e}")
        return 0 if worst < 1e-4 else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
