#!/usr/bin/python3
"""Tests of scripts/basal_order.py, the layer-order analysis behind
docs/dem-protocols.md, "h_stop against the paper's master curve": the
hexatic order is 1 on a perfect triangular layer and small on a random one, a rotated crystal
keeps its local order, the layers are found between the minima of n(z), and the flux is
sum(m u)/(L W).

    /usr/bin/python3 tests/scripts/test_basal_order.py SOURCE_DIR
"""
import importlib.util
import math
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np

SRC = Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
spec = importlib.util.spec_from_file_location("basal_order", SRC / "scripts" / "basal_order.py")
bo = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bo)

D = 0.005


def triangular(nx, ny, a):
    """A periodic triangular layer of spacing a in a box nx a x ny a sqrt(3)/2 (ny even)."""
    x, y = [], []
    for j in range(ny):
        for i in range(nx):
            x.append((i + 0.5 * (j % 2)) * a)
            y.append(j * a * math.sqrt(3) / 2)
    return np.array(x), np.array(y), nx * a, ny * a * math.sqrt(3) / 2


class Hexatic(unittest.TestCase):
    def test_perfect_triangular_layer_has_order_one(self):
        x, y, L, W = triangular(12, 12, 1.05 * D)
        p = bo.psi6(x, y, L, W, 1.35 * D)
        np.testing.assert_allclose(np.abs(p), 1.0, atol=1e-12)
        self.assertAlmostEqual(abs(np.mean(p)), 1.0, places=12)

    def test_random_layer_has_no_global_order(self):
        rng = np.random.default_rng(3)
        L = W = 12 * D
        x, y = rng.uniform(0, L, 150), rng.uniform(0, W, 150)
        p = bo.psi6(x, y, L, W, 1.35 * D)
        self.assertLess(abs(np.mean(p)), 0.15)
        self.assertLess(np.mean(np.abs(p)), 0.6)

    def test_a_layer_rotated_by_30_degrees_flips_the_sign_of_psi6(self):
        x, y, L, W = triangular(12, 12, 1.05 * D)
        p0 = np.mean(bo.psi6(x, y, L, W, 1.35 * D))
        # psi6 of a triangular crystal rotated by 30 degrees is exp(6i pi/6) = -1 times the original
        c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
        xr, yr = c * x - s * y, s * x + c * y
        big = 10 * L  # no periodic images within reach: an open patch
        p = bo.psi6(xr, yr, big, big, 1.35 * D)
        inner = np.hypot(xr - xr.mean(), yr - yr.mean()) < 3 * D
        self.assertAlmostEqual(float(np.real(np.mean(p[inner]) / p0)), -1.0, places=9)


class DumpAnalysis(unittest.TestCase):
    def test_two_layers_are_found_and_the_flux_is_sum_m_u_over_area(self):
        x, y, L, W = triangular(10, 10, 1.05 * D)
        n = len(x)
        r = 0.5 * D
        m = 2650 * 4 / 3 * math.pi * r**3
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "two_layers.dump"
            with path.open("w") as f:
                for step in (0, 100):
                    f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{2 * n}\n")
                    f.write(f"ITEM: BOX BOUNDS pp pp ff\n0 {L}\n0 {W}\n0 {3 * D}\n")
                    f.write("ITEM: ATOMS id type x y z vx vy vz radius\n")
                    for k in range(n):  # layer at 0.2 d moving at 0.1 m/s, layer at 1.05 d at 0.3
                        f.write(f"{k + 1} 1 {x[k]} {y[k]} {0.2 * D} 0.1 0 0 {r}\n")
                        f.write(f"{n + k + 1} 1 {x[k]} {y[k]} {1.05 * D} 0.3 0 0 {r}\n")
            out = subprocess.run([sys.executable, str(SRC / "scripts" / "basal_order.py"), str(path),
                                  "--d", str(D), "--z-max", "2"], check=True, capture_output=True,
                                 text=True).stdout
        flux = n * m * (0.1 + 0.3) / (L * W)
        self.assertIn(f"# mean flux {flux:.3f} kg/(m s)", out)
        layers = [l.split() for l in out.splitlines() if l.startswith("layer ")]
        self.assertEqual(len(layers), 2, out)
        per_d2 = n / (L * W / D**2)
        for row, z, u in zip(layers, (0.2, 1.05), (0.1, 0.3)):
            self.assertAlmostEqual(float(row[4]), z, delta=0.05)          # peak of n(z)
            self.assertAlmostEqual(float(row[5]), per_d2, places=3)       # spheres per d^2
            self.assertAlmostEqual(float(row[6]), 1.0, places=3)          # local order
            self.assertAlmostEqual(float(row[7]), 1.0, places=3)          # global order
            self.assertAlmostEqual(float(row[8]), u / math.sqrt(9.81 * D), places=3)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]], verbosity=2)
