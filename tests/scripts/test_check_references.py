#!/usr/bin/python3
"""Tests of scripts/check_references.py: its comparison finds a changed number, a changed word and
a missing key, and lets through only what it says it lets through (the build, the command line,
wall times, the last bit, the last printed digit of a rounded number). Then the check itself: every
stored comparison regenerates identically with the built basalt.

    /usr/bin/python3 tests/scripts/test_check_references.py SOURCE_DIR BASALT_EXE
"""
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

SRC = Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
EXE = sys.argv[2] if len(sys.argv) > 2 else str(SRC / "build" / "basalt")
spec = importlib.util.spec_from_file_location("check_references", SRC / "scripts" / "check_references.py")
cr = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cr)


class Comparison(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.dir.cleanup()

    def write(self, name, text):
        p = os.path.join(self.dir.name, name)
        with open(p, "w") as f:
            f.write(text)
        return p

    def json_pair(self, a, b):
        return self.write("a.json", json.dumps(a)), self.write("b.json", json.dumps(b))

    def test_json_number_changed_in_the_seventh_digit_is_a_difference(self):
        a, b = self.json_pair({"u_s": 25.27008161, "n": 3}, {"u_s": 25.27008161 * (1 + 1e-7), "n": 3})
        problems = cr.diff_json(a, b, "x/summary.json")
        self.assertEqual(len(problems), 1)
        self.assertIn("u_s", problems[0])

    def test_json_last_bit_build_and_wall_time_are_not(self):
        a, b = self.json_pair({"u_s": 0.1 + 0.2, "code_version": "0.1.0+aaa", "wall_time_s": 0.003},
                              {"u_s": 0.3, "code_version": "0.1.0+bbb", "wall_time_s": 9.0})
        self.assertEqual(cr.diff_json(a, b, "x"), [])

    def test_json_missing_key_and_changed_text(self):
        a, b = self.json_pair({"status": "ok", "T_b": 1.0}, {"status": "failed"})
        problems = cr.diff_json(a, b, "x")
        self.assertEqual(len(problems), 2)
        self.assertTrue(any("T_b" in p for p in problems))
        self.assertTrue(any("status" in p for p in problems))

    def test_csv_ignores_code_line_and_wall_time_column_only(self):
        head = "# case: c\n# code: basalt {v}\nmodel,status,u_s_rel,wall_time_s\n"
        a = self.write("a.csv", head.format(v="1") + 'column,"ok",0.0050249,0.0036\n')
        b = self.write("b.csv", head.format(v="2") + 'column,"ok",0.0050249,0.0099\n')
        self.assertEqual(cr.diff_text(a, b, "errors.csv"), [])
        c = self.write("c.csv", head.format(v="2") + 'column,"ok",0.0050251,0.0036\n')
        self.assertEqual(len(cr.diff_text(a, c, "errors.csv")), 1)

    def test_markdown_rounded_numbers_may_move_by_one_printed_unit_not_two(self):
        head = "| model | u_s | wall time (s) |\n|---|---|---|\n"
        a = self.write("a.md", head + "| column | +0.00502 | 0.0037 |\n")
        b = self.write("b.md", head + "| column | +0.00503 | 2.1 |\n")
        c = self.write("c.md", head + "| column | +0.00504 | 0.0037 |\n")
        self.assertEqual(cr.diff_text(a, b, "errors.md"), [])
        self.assertEqual(len(cr.diff_text(a, c, "errors.md")), 1)

    def test_a_full_precision_number_gets_no_printed_digit_allowance(self):
        a = self.write("a.csv", "z,u\n0,9.974909775\n")
        b = self.write("b.csv", "z,u\n0,9.974909776\n")  # 1e-10 relative: within REL_TOL
        c = self.write("c.csv", "z,u\n0,9.974909875\n")  # 1e-8 relative
        self.assertEqual(cr.diff_text(a, b, "p.csv"), [])
        self.assertEqual(len(cr.diff_text(a, c, "p.csv")), 1)

    def test_line_count_mismatch(self):
        a = self.write("a.csv", "z,u\n0,1\n1,2\n")
        b = self.write("b.csv", "z,u\n0,1\n")
        self.assertEqual(len(cr.diff_text(a, b, "p.csv")), 1)


class StoredReferences(unittest.TestCase):
    def test_every_stored_comparison_regenerates_identically(self):
        if not os.access(EXE, os.X_OK):
            self.skipTest(f"no basalt executable at {EXE}")
        p = subprocess.run([sys.executable, str(SRC / "scripts" / "check_references.py"), "--basalt", EXE],
                           capture_output=True, text=True)
        print(p.stdout[-4000:], p.stderr[-2000:])
        self.assertEqual(p.returncode, 0, p.stdout[-4000:] + p.stderr[-2000:])
        self.assertIn("regenerate identically", p.stdout)
        self.assertGreaterEqual(len(cr.stored_comparisons()), 19)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]], verbosity=2)
