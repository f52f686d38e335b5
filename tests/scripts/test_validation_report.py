#!/usr/bin/python3
"""Tests of scripts/validation_report.py: the slip-law fit recovers known parameters, the alpha
fit and the regime rule do what docs/validation-campaign.md says, the paper's law is the paper's, and the
report on the stored campaign data quotes the stored summaries.

    /usr/bin/python3 tests/scripts/test_validation_report.py SOURCE_DIR
"""
import importlib.util
import json
import math
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np

SRC = Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
spec = importlib.util.spec_from_file_location("validation_report", SRC / "scripts" / "validation_report.py")
vr = importlib.util.module_from_spec(spec)
spec.loader.exec_module(vr)


def synthetic_case(R_a, l_s, l_s_err):
    return dict(s={"R_a": R_a, "l_s": l_s, "theta_deg": 25.0}, ls_err=l_s_err)


class SlipLawFit(unittest.TestCase):
    def test_recovers_l0_and_critical_roughness_within_their_errors(self):
        rng = np.random.default_rng(7)
        l0, rcr, sigma = 4.0, 0.58, 0.05
        pulls = []
        for trial in range(200):
            R = np.array([0.15, 0.25, 0.35, 0.45, 0.55])
            L = l0 * (1 - R / rcr) + rng.normal(0, sigma, R.size)
            f = vr.fit_slip([synthetic_case(r, l, sigma) for r, l in zip(R, L)])
            pulls.append(((f["l0"] - l0) / f["l0_err"], (f["rcr"] - rcr) / f["rcr_err"]))
        pulls = np.array(pulls)
        # unbiased, and errors of the right size (the chi2 rescaling only ever enlarges them)
        self.assertLess(abs(pulls[:, 0].mean()), 0.25)
        self.assertLess(abs(pulls[:, 1].mean()), 0.25)
        self.assertGreater(pulls[:, 0].std(), 0.6)
        self.assertLess(pulls[:, 0].std(), 1.2)
        self.assertLess(pulls[:, 1].std(), 1.3)

    def test_fixed_l0_gives_the_critical_roughness_exactly_without_noise(self):
        R = [0.15, 0.25, 0.35]
        cases = [synthetic_case(r, 3.0 * (1 - r / 0.6), 0.01) for r in R]
        f = vr.fit_slip(cases, l0_fixed=3.0)
        self.assertAlmostEqual(f["rcr"], 0.6, places=12)
        self.assertAlmostEqual(f["chi2"], 0.0, places=12)


class ProfileRules(unittest.TestCase):
    def profile(self, u_b, phi_b):
        z = np.arange(0.5, 20.5, 1.0)
        gd = np.full_like(z, 0.5)
        u = u_b + 0.5 * z
        phi = np.full_like(z, 0.58)
        phi[0] = phi_b
        T = (0.6 * gd) ** 2
        return {"z_over_d": z, "u": u, "phi": phi, "gammadot": gd, "T": T, "T_err": 0.01 * T}

    def test_alpha_fit_is_exact_on_exact_data(self):
        a, err = vr.alpha_fit(self.profile(3.0, 0.4))
        self.assertAlmostEqual(a, 0.6, places=12)
        self.assertLess(err, 1e-3)

    def test_regimes(self):
        # profile(u0, ...) has u(0) = u0 and the lowest bin at z = 0.5 d: u_b = u0 + 0.25.
        # u0 = 0.3: u(0)/u_s = 0.03, transition; u0 = 0.1: 0.01, no-slip, though u_b/u_s = 0.035
        for u_b, phi_b, want in ((3.0, 0.40, "slip"), (3.0, 0.56, "transition"), (0.3, 0.56, "transition"),
                                 (0.1, 0.56, "no-slip"), (0.0, 0.56, "no-slip")):
            p = self.profile(u_b, phi_b)
            s = {"u_b_over_u_s": p["u"][0] / p["u"][-1], "phi_b": phi_b}
            self.assertEqual(vr.classify(s, p)[0], want, (u_b, phi_b))


class PaperLaw(unittest.TestCase):
    def test_flat_base_slip_length_at_25_degrees(self):
        # eq. 3.5 with a = 2.09, b = 0.42, c = 1.05, mu_pw = 0.5: tan 25 / 0.5 = 0.93262
        x = 0.9326153163099972
        self.assertAlmostEqual(vr.paper_l_s0(25), 2.09 * (x / (1.05 - x)) ** 0.42, places=10)
        self.assertAlmostEqual(vr.paper_l_s(25, 0.25), vr.paper_l_s0(25) * (1 - 0.25 / 0.6), places=12)
        self.assertEqual(vr.paper_l_s(25, 0.7), 0.0)


class SlopeSeries(unittest.TestCase):
    def test_groups_only_roughnesses_run_at_two_or_more_slopes_sorted_by_slope(self):
        def c(R_a, th):
            return dict(s={"R_a": R_a, "theta_deg": th})
        cases = [c(0.25, 27), c(0.0, 25), c(0.25, 23), c(0.2500000001, 25), c(0.45, 25), c(0.45, 25)]
        got = vr.slope_series(cases)
        self.assertEqual(list(got), [0.25])  # 0.45 twice at the same slope is not a series
        self.assertEqual([x["s"]["theta_deg"] for x in got[0.25]], [23, 25, 27])


class StoredCampaign(unittest.TestCase):
    def test_report_quotes_the_stored_summaries(self):
        data = SRC / "cases" / "reference" / "validation"
        cases = sorted(d for d in data.iterdir() if (d / "dem" / "summary.json").exists()) if data.is_dir() else []
        if not cases:
            self.skipTest("no finished campaign case stored")
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "report.md"
            subprocess.run([sys.executable, str(SRC / "scripts" / "validation_report.py"), "--data", str(data),
                            "--figures", tmp, "--out", str(out)], check=True)
            table = out.read_text()
            self.assertTrue((Path(tmp) / "validation_slip.png").stat().st_size > 0)
        training = vr.training_cases(SRC / "cases" / "calibration" / "nonlocal.toml")
        self.assertEqual(len(training), 8)
        for d in cases:
            s = json.loads((d / "dem" / "summary.json").read_text())
            model_rows = [l for l in table.splitlines() if l.startswith(f"| {d.name} | ") and "| ok |" in l]
            want = "training" if d.name in training else "prediction"
            self.assertTrue(model_rows and all(l.startswith(f"| {d.name} | {want} | ") for l in model_rows), d.name)
            row = next(l for l in table.splitlines() if l.startswith(f"| {d.name} |"))
            self.assertIn(f"| {s['u_b_over_u_s']:.3f} ± ", row)
            self.assertIn(f"| {s['l_s']:.2f} ± ", row)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]], verbosity=2)
