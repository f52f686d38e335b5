#!/usr/bin/python3
"""Tests of scripts/flow_rule_report.py: the Froude number of a synthetic summary, the paper's
h_stop law against its inverse, the h_stop bracketing of a synthetic converged / no-flow table
and its bisection, bad summaries refused with the file named, and (with the compiled module) the
DEM table quoting the stored summaries exactly.

    PYTHONPATH=build/python /usr/bin/python3 tests/scripts/test_flow_rule_report.py SOURCE_DIR
    PYTHONPATH=build/python /usr/bin/python3 -m pytest tests/scripts/test_flow_rule_report.py
"""
import importlib.util
import json
import math
import sys
import tempfile
import unittest
from pathlib import Path

_arg = Path(sys.argv[1]) if len(sys.argv) > 1 and Path(sys.argv[1]).is_dir() else None
SRC = (_arg or Path(__file__).resolve().parents[2]).resolve()
spec = importlib.util.spec_from_file_location("flow_rule_report", SRC / "scripts" / "flow_rule_report.py")
fr = importlib.util.module_from_spec(spec)
spec.loader.exec_module(fr)

try:
    import basalt  # noqa: F401
    HAVE_MODULE = True
except ImportError:
    HAVE_MODULE = False

SUMMARY = {"theta_deg": 25, "R_a": 0.25, "h_over_d": 20.0, "u_mean": 9.0, "u_s": 12.0, "hold_up": 11.5}


def write_run(root, name, summary=SUMMARY, kind="lattice", text=None):
    d = Path(root) / name
    (d / "dem").mkdir(parents=True)
    (d / "dem" / "summary.json").write_text(text if text is not None else json.dumps(summary))
    (d / "case.toml").write_text(f'name = "{name}"\n[base]\nkind = "{kind}"\n')
    return d / "dem" / "summary.json"


class Froude(unittest.TestCase):
    def test_synthetic_summary(self):
        with tempfile.TemporaryDirectory() as tmp:
            run = fr.read_dem_summary(write_run(tmp, "synthetic"))
        self.assertAlmostEqual(run["Fr"], 9.0 / math.sqrt(20.0 * math.cos(math.radians(25))), places=12)
        self.assertEqual(run["base"], "lattice")
        self.assertEqual(run["name"], "synthetic")

    def test_refuses_non_positive_thickness(self):
        with self.assertRaises(ValueError):
            fr.froude(1.0, 0.0, 25.0)


class PaperLaw(unittest.TestCase):
    def test_parameters_and_inverse(self):
        hp = fr.read_hstop_parameters(SRC)
        self.assertEqual((hp["A"], hp["theta1_deg"], hp["theta2_deg"]), (1.45, 19.56, 37.24))
        for th in (21.0, 23.0, 25.0, 28.0):
            self.assertAlmostEqual(fr.theta_stop_paper(fr.hstop_paper(th, hp), hp), th, places=10)
        self.assertEqual(fr.hstop_paper(19.0, hp), math.inf)
        self.assertEqual(fr.read_pouliquen_beta(SRC), 0.136)
        # the README of the stored h_stop run quotes eq. 2.2 at 23.7 deg for 5.57 d
        self.assertAlmostEqual(fr.theta_stop_paper(5.567, hp), 23.7, delta=0.05)


class Bracketing(unittest.TestCase):
    H = [1.0, 2.0, 4.0, 8.0, 16.0]

    def test_bracket_between_last_no_flow_and_first_steady(self):
        st = ["no_steady_flow", "no_steady_flow", "converged", "converged", "converged"]
        b = fr.bracket_thinnest(self.H[::-1], st[::-1])  # order of the table does not matter
        self.assertEqual((b["kind"], b["lo"], b["hi"], b["gaps"]), ("bracketed", 2.0, 4.0, 0))

    def test_isolated_thin_steady_point_is_a_gap_not_the_limit(self):
        st = ["converged", "no_steady_flow", "no_steady_flow", "converged", "converged"]
        b = fr.bracket_thinnest(self.H, st)
        self.assertEqual((b["lo"], b["hi"], b["gaps"]), (4.0, 8.0, 1))

    def test_no_limit_none_and_failed(self):
        self.assertEqual(fr.bracket_thinnest(self.H, ["converged"] * 5)["kind"], "below_sweep")
        self.assertEqual(fr.bracket_thinnest(self.H, ["no_steady_flow"] * 5)["kind"], "none")
        self.assertEqual(fr.bracket_thinnest(self.H, ["converged"] * 4 + ["failed"])["kind"], "none_thick")

    def test_bisection_converges_to_the_threshold(self):
        x, sol = fr.bisect_thinnest(lambda h: {"h": h} if h > 3.3 else None, 2.0, 4.0, tol=1e-4)
        self.assertGreater(x, 3.3)
        self.assertLess(x - 3.3, 1e-4)
        self.assertEqual(sol["h"], x)

    def test_hstop_cells_never_invent_a_limit(self):
        self.assertTrue(fr.hstop_cell({"kind": "no_limit", "probe": 0.1}).startswith("none"))
        self.assertIn("below onset", fr.hstop_cell({"kind": "none", "reason": "below the onset of flow"}))


class BadInput(unittest.TestCase):
    def check(self, text=None, summary=SUMMARY, needle=""):
        with tempfile.TemporaryDirectory() as tmp:
            path = write_run(tmp, "bad", summary=summary, text=text)
            with self.assertRaises(fr.ReportError) as e:
                fr.read_dem_runs(tmp)
        self.assertIn(str(path), str(e.exception))
        self.assertIn(needle, str(e.exception))

    def test_garbled_json(self):
        self.check(text='{"theta_deg": 25, "u_mean": ', needle="not valid JSON")

    def test_missing_key_and_null(self):
        self.check(summary={k: v for k, v in SUMMARY.items() if k != "u_mean"}, needle="'u_mean'")
        self.check(summary=dict(SUMMARY, h_over_d=None), needle="'h_over_d'")

    def test_missing_summary(self):
        with tempfile.TemporaryDirectory() as tmp:
            (Path(tmp) / "empty_case" / "dem").mkdir(parents=True)
            with self.assertRaises(fr.ReportError) as e:
                fr.read_dem_runs(tmp)
            self.assertIn(str(Path(tmp) / "empty_case" / "dem" / "summary.json"), str(e.exception))
            self.assertIn("missing", str(e.exception))

    def test_main_exits_with_the_message(self):
        with tempfile.TemporaryDirectory() as tmp:
            write_run(tmp, "bad", text="[1, 2")
            self.assertEqual(fr.main(["--data", tmp, "--out", str(Path(tmp) / "r.md"),
                                      "--figures", tmp]), 2)
            self.assertFalse((Path(tmp) / "r.md").exists())


class StoredRuns(unittest.TestCase):
    def setUp(self):
        if not HAVE_MODULE:
            raise unittest.SkipTest("the compiled module basalt is not importable (PYTHONPATH=build/python)")

    def test_dem_table_quotes_the_stored_summaries(self):
        data = SRC / "cases" / "reference" / "validation"
        runs = fr.read_dem_runs(data)
        hp = fr.read_hstop_parameters(SRC)
        at_scene = fr.models_at_dem_scenes(runs)
        rows = fr.dem_table(runs, at_scene, hp)[2:]
        self.assertEqual(len(rows), len([d for d in data.iterdir() if d.is_dir()]))
        for r, row in zip(runs, rows):
            s = json.loads(r["path"].read_text())
            cells = [c.strip() for c in row.strip("|").split("|")]
            self.assertEqual(cells[0], r["path"].parent.parent.name)
            self.assertEqual(cells[3:9], [f"{s['R_a']:.3f}", f"{s['h_over_d']:.2f}", f"{s['hold_up']:.3f}",
                                          f"{s['u_mean']:.3f}", f"{s['u_s']:.3f}",
                                          f"{s['u_mean'] / math.sqrt(s['h_over_d'] * math.cos(math.radians(s['theta_deg']))):.3f}"])
            self.assertNotIn("nan", row.lower())
            for m, col in (("nonlocal", 10), ("column", 12)):
                rec = at_scene[(r["name"], m)]
                if rec["ok"]:
                    self.assertEqual(cells[col], f"{rec['Fr']:.3f}")
                    self.assertEqual(cells[col + 1], f"{100 * (rec['Fr'] / r['Fr'] - 1):+.1f} %")

    def test_model_hstop_on_a_small_sweep(self):
        # nonlocal: the thinnest steady layer is eq. 2.2's h_stop (its onset rule); column: no limit
        hp = fr.read_hstop_parameters(SRC)
        sweeps = fr.model_sweeps(SRC, thetas=(24.0,), hold_ups=(1.5, 3.0, 6.0))
        res = fr.implied_hstop(sweeps, SRC)
        for ra in fr.MODEL_BASES:
            nl = res[("nonlocal", ra, 24.0)]
            self.assertEqual(nl["kind"], "bracketed")
            self.assertLess(abs(nl["h"] / fr.hstop_paper(24.0, hp) - 1), 0.01)
            self.assertEqual(res[("column", ra, 24.0)]["kind"], "no_limit")


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]], verbosity=2)
