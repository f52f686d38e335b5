#!/usr/bin/python3
"""Tests of scripts/steady_fields_error.py (docs/validation-shallow.md, "Where the bases meet"):
the model's outputs in the last T are averaged bin by bin and compared with the DEM's steady
fields; outputs before the span do not count; missing files are refused.

    /usr/bin/python3 tests/scripts/test_steady_fields_error.py SOURCE_DIR
"""
import math
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from script_runner import run_script  # noqa: E402


def run(*args):
    return run_script("steady_fields_error.py", *args)


class HandMade(unittest.TestCase):
    def test_mean_of_the_last_outputs_against_the_dem(self):
        with tempfile.TemporaryDirectory() as d:
            d = Path(d)
            (d / "dem").mkdir()
            (d / "model").mkdir()
            (d / "dem" / "fields_mean.csv").write_text(
                "# c\nx_over_d,h_over_d,h_err,u_mean,u_err,flux,flux_err,hold_up_over_d,hold_up_err\n"
                "1,4,0,2,0,8,0,2,0\n3,4,0,2,0,8,0,2,0\n")
            rows = ["t,x_over_d,h_over_d,u_mean,flux,hold_up_over_d"]
            # t = 0 (outside a last span of 5) is wild; t = 8 and 10 average to h = (5, 3), u = (3, 1)
            for t, h1, h2, u1, u2 in ((0, 100, 100, 100, 100), (8, 6, 2, 4, 0), (10, 4, 4, 2, 2)):
                rows += [f"{t},1,{h1},{u1},{h1 * u1},{h1}", f"{t},3,{h2},{u2},{h2 * u2},{h2}"]
            (d / "model" / "fields.csv").write_text("\n".join(rows) + "\n")
            r = run(d / "dem", d / "model", "--last", 5)
            self.assertEqual(r.returncode, 0, r.stderr)
            e_h = math.sqrt((1 + 1) / (16 + 16))
            e_u = math.sqrt((1 + 1) / (4 + 4))
            self.assertEqual(r.stdout.strip(), f"h_L2 {e_h:.3f} u_L2 {e_u:.3f} u_mean model 2.00 dem 2.00 "
                             "(model averaged over its last 5 sqrt(d/g), 2 outputs)")

    def test_missing_files_are_refused(self):
        with tempfile.TemporaryDirectory() as d:
            r = run(d, d)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("fields_mean.csv", r.stderr)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]])
