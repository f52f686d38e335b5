#!/usr/bin/python3
"""Tests of scripts/rheometer_report.py (docs/dem-simple-shear.md): mu(I) of synthetic rheometer
runs on a known law is fitted back, the chute's middle half is what the table compares, and a
folder without runs is refused. Needs the compiled module for the closures' curve.

    PYTHONPATH=build/python /usr/bin/python3 tests/scripts/test_rheometer_report.py SOURCE_DIR
"""
import json
import math
import re
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from script_runner import run_script  # noqa: E402

try:
    import basalt  # noqa: F401
    HAVE_MODULE = True
except ImportError:
    HAVE_MODULE = False

LAW = (0.38, 0.90, 0.50)  # mu_s, mu_2, I_0 of the synthetic runs


def mu_of(I):
    return LAW[0] + (LAW[1] - LAW[0]) / (1.0 + LAW[2] / I)


def write_rheometer(root, name, I):
    d = Path(root) / name
    d.mkdir(parents=True)
    r = {"solid_fraction": 0.6 - 0.1 * I, "shear_rate": 10.0, "P": 700.0, "mu": mu_of(I), "mu_err": 0.001,
         "I": I, "I_err": 0.001, "alpha": 0.3 / mu_of(I), "alpha_err": 0.002, "P_over_rho_T": 1.0 / (0.3 / mu_of(I) * I) ** 2,
         "viscosity": 20.0, "N1": 0.02, "N2": 0.15, "contacts": 2.0, "sliding": 0.5}
    (d / "shear.json").write_text(json.dumps(r))


def write_chute(root, theta, I_middle, I_edges):
    """A chute run of 24 bins whose middle half has I_middle and whose other rows I_edges."""
    d = Path(root) / f"Ra0.45_th{theta}"
    (d / "dem").mkdir(parents=True)
    (d / "dem" / "summary.json").write_text(json.dumps({"theta_deg": theta, "h_over_d": 24.0}))
    rows = ["# c", "z_over_d,phi,u,gammadot,T,P,tau,mu,I"]
    mu = math.tan(math.radians(theta))
    for k in range(24):
        z = k + 0.5
        I = I_middle if 6.0 <= z <= 18.0 else I_edges
        rows.append(f"{z},0.56,1,0.5,0.1,10,{10 * mu},{mu},{I}")
    (d / "dem" / "profile.csv").write_text("\n".join(rows) + "\n")


class Report(unittest.TestCase):
    def test_the_law_is_fitted_back_and_the_chute_compared_on_its_middle_half(self):
        with tempfile.TemporaryDirectory() as t:
            t = Path(t)
            for k, I in enumerate((0.05, 0.1, 0.2, 0.3, 0.45)):
                write_rheometer(t / "rheo", f"phi{k}", I)
            write_chute(t / "chute", 25, I_middle=0.2, I_edges=0.9)
            r = run_script("rheometer_report.py", "--rheometer", t / "rheo", "--chute", t / "chute",
                           "--out", t / "r.md", "--figures", t / "fig")
            self.assertEqual(r.returncode, 0, r.stderr)
            text = (t / "r.md").read_text()
            fit = re.search(r"mu_s = ([0-9.]+) ± [0-9.]+, mu_2 = ([0-9.]+) ± [0-9.]+, I_0 = ([0-9.]+)", text)
            self.assertIsNotNone(fit, text)
            for got, want in zip(map(float, fit.groups()), LAW):
                self.assertAlmostEqual(got, want, delta=2e-3)
            row = next(line for line in text.splitlines() if line.startswith("| Ra0.45_th25 |"))
            cells = [c.strip() for c in row.strip("|").split("|")]
            self.assertEqual(cells[3], "0.200")  # the middle half's I, not the edges'
            I_law = LAW[2] * (math.tan(math.radians(25)) - LAW[0]) / (LAW[1] - math.tan(math.radians(25)))
            self.assertAlmostEqual(float(cells[4]), I_law, delta=0.004)  # interpolated between the runs
            self.assertTrue((t / "fig" / "rheometer_vs_chute.png").is_file())

    def test_a_folder_without_runs_is_refused(self):
        with tempfile.TemporaryDirectory() as t:
            r = run_script("rheometer_report.py", "--rheometer", t, "--chute", t, "--out", Path(t) / "r.md",
                           "--figures", t)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("no shear.json", r.stderr)


if __name__ == "__main__":
    if not HAVE_MODULE:  # ctest reports status 77 as skipped
        print("skipped: the compiled basalt module is not on PYTHONPATH")
        sys.exit(77)
    unittest.main(argv=[sys.argv[0]], verbosity=2)
