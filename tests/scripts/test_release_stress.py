#!/usr/bin/python3
"""Tests of scripts/release_stress.py, the longitudinal stress of a DEM release against its
hydrostatic value (docs/validation-shallow.md, "The finite release with ±15 % spheres"): on a
hand-made run the face sums pick the wet, moving and resting faces as documented; on the stored
±15 % release its first row is the one the docs quote; a run without its files is refused.

    /usr/bin/python3 tests/scripts/test_release_stress.py SOURCE_DIR
"""
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from script_runner import SRC, run_script  # noqa: E402


def run(*args):
    return run_script("release_stress.py", *args)


class HandMadeRun(unittest.TestCase):
    def test_faces_are_summed_by_their_state(self):
        # four bins; bin k's face lies between bins k-1 and k (periodic)
        u = [0.0, 0.0, 1.0, 1.0]
        S_hyd = [10.0, 10.0, 10.0, 1.0]
        S_face = [3.0, 5.0, 8.0, 12.0]
        tau, sigma = [-1.0, -1.0, -2.0, -3.0], [4.0, 4.0, 4.0, 0.2]
        with tempfile.TemporaryDirectory() as d:
            d = Path(d)
            with open(d / "fields.csv", "w") as f:
                f.write("# a comment\nt,x_over_d,h_over_d,u_mean,flux,hold_up_over_d\n")
                for k in range(4):
                    f.write(f"1.5,{2 * k + 1},5,{u[k]},{5 * u[k]},3\n")
            with open(d / "fields_stress.csv", "w") as f:
                f.write("t,x_over_d,tau_b,sigma_b,S_face,momentum_flux,S_hydrostatic\n")
                for k in range(4):
                    f.write(f"1.5,{2 * k + 1},{tau[k]},{sigma[k]},{S_face[k]},0,{S_hyd[k]}\n")
            r = run(d)
            self.assertEqual(r.returncode, 0, r.stderr)
            row = r.stdout.strip().splitlines()[-1]
            # faces: 0 between bins 3|0 (S_hyd 5.5, u 0.5: moving), 1 between 0|1 (10, u 0:
            # resting), 2 between 1|2 (10, u 0.5: moving), 3 between 2|3 (5.5, u 1: moving)
            K_wet = (3 + 5 + 8 + 12) / (5.5 + 10 + 10 + 5.5)
            K_moving = (3 + 8 + 12) / (5.5 + 10 + 5.5)
            K_resting = 5 / 10
            mu = 2.0 / 4.0  # the moving bins with sigma_b > 0.5: bin 2 only
            self.assertEqual(row, f"| 1.5 | {K_wet:.3f} | {K_moving:.3f} | {K_resting:.3f} | {mu:.3f} | 4 |")

    def test_a_run_without_its_files_is_refused(self):
        with tempfile.TemporaryDirectory() as d:
            r = run(d)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("output.fields_stress = true", r.stderr)


class StoredRelease(unittest.TestCase):
    def test_first_row_of_the_stored_release_is_the_documented_one(self):
        run_dir = SRC / "cases" / "reference" / "slope_finite_release_spread0.15_stress" / "dem"
        fields = SRC / "cases" / "reference" / "slope_finite_release_spread0.15" / "dem" / "fields.csv"
        r = run(run_dir, "--fields", fields, "--until", "3")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout.strip().splitlines()[-1], "| 2.2 | 0.726 | 0.633 | 0.563 | 0.484 | 23 |")


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]])
