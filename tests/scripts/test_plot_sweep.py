#!/usr/bin/python3
"""Tests of coupling/scripts/plot_sweep.py, the figures of `basalt sweep`: the flow rule in
Pouliquen's scaling is Fr = u_mean/sqrt(h) against h/h_stop with the model's own h_stop where the
sweep found one and the paper's elsewhere, points without a steady solution are gaps and are
counted, regimes map to their categories, captions never cut a $...$ in two, and a table gives
the four figures under their names with and without the arguments basalt passes.

    /usr/bin/python3 tests/scripts/test_plot_sweep.py SOURCE_DIR
"""
import importlib.util
import math
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

SRC = Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
SCRIPT = SRC / "coupling" / "scripts" / "plot_sweep.py"
spec = importlib.util.spec_from_file_location("plot_sweep", SCRIPT)
ps = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ps)

AXES = ["R_a", "theta_deg", "hold_up_over_d"]
HEADER = ("R_a,theta_deg,hold_up_over_d,model,status,h_over_d,u_b,u_s,u_b_over_u_s,l_s,u_b_over_sqrt_T_b,"
          "h_b_over_d,u_mean,R_a_effective,regime,newton_iterations,wall_time_s,message")


def row(ra, th, m, status="converged", h="", u="", ratio="", regime=""):
    return {"axes": (ra, th, m), "status": status, "h_over_d": h, "u_mean": u, "u_b_over_u_s": ratio,
            "regime": regime}


def table_text(rows):
    lines = ["# sweep: synthetic.toml", "# case: synthetic_case", "# code: basalt test",
             "# units: velocities in sqrt(g d), lengths in d", HEADER]
    for r in rows:
        ra, th, m = r["axes"]
        msg = '"no steady flow: test"' if r["status"] != "converged" else ""
        lines.append(f"{ra:g},{th:g},{m:g},local,{r['status']},{r['h_over_d']},1,2,{r['u_b_over_u_s']},1,1,1,"
                     f"{r['u_mean']},{ra:g},{r['regime']},3,0.01,{msg}")
    return "\n".join(lines) + "\n"


def synthetic_rows():
    """Two roughnesses, two slopes, four hold-ups; at (0.5, 23) the thinnest layer stops."""
    rows = []
    for ra in (0.25, 0.5):
        for th in (23.0, 25.0):
            for m in (2.0, 4.0, 6.0, 8.0):
                if ra == 0.5 and th == 23.0 and m == 2.0:
                    rows.append(row(ra, th, m, status="no_steady_flow"))
                    continue
                h = m / 0.6
                u = 0.1 * h * (th - 20) * (1 + ra)
                ratio = 0.3 - 0.4 * ra
                rows.append(row(ra, th, m, h=f"{h:.8g}", u=f"{u:.8g}", ratio=f"{ratio:.8g}",
                                regime="slip" if ratio >= 0.15 else "transition"))
    return rows


class FlowRule(unittest.TestCase):
    def setUp(self):
        self.rows = synthetic_rows()
        self.model_hstop = {(0.5, 23.0): 4.0 / 0.6}
        self.paper = {23.0: 7.0, 25.0: 3.8}

    def test_froude_number_and_scaled_thickness(self):
        series, _ = ps.flow_rule_series(AXES, self.rows, self.model_hstop, self.paper)
        s = series[(0.25, 25.0)]
        self.assertEqual(s["source"], "paper")
        self.assertEqual(s["h_stop"], 3.8)
        for h, x, y in zip(s["h"], s["x"], s["y"]):
            self.assertAlmostEqual(x, h / 3.8, places=12)
            self.assertAlmostEqual(y, 0.1 * h * 5 * 1.25 / math.sqrt(h), places=6)
        self.assertEqual(s["h"], sorted(s["h"]))

    def test_the_models_own_h_stop_wins_over_the_papers(self):
        series, _ = ps.flow_rule_series(AXES, self.rows, self.model_hstop, self.paper)
        own, other = series[(0.5, 23.0)], series[(0.25, 23.0)]
        self.assertEqual((own["source"], own["h_stop"]), ("model", 4.0 / 0.6))
        self.assertEqual((other["source"], other["h_stop"]), ("paper", 7.0))
        self.assertAlmostEqual(own["x"][1], 1.0, places=7)  # the thinnest steady layer is h_stop

    def test_points_without_steady_solution_are_gaps_and_counted(self):
        series, left_out = ps.flow_rule_series(AXES, self.rows, self.model_hstop, self.paper)
        self.assertEqual(left_out, {"no_steady_flow": 1})
        s = series[(0.5, 23.0)]
        self.assertTrue(math.isnan(s["x"][0]) and math.isnan(s["y"][0]))
        self.assertTrue(all(math.isfinite(v) for v in s["y"][1:]))

    def test_a_slope_without_any_h_stop_is_not_placed(self):
        series, _ = ps.flow_rule_series(AXES, self.rows, {}, {25.0: 3.8})
        self.assertIsNone(series[(0.25, 23.0)]["h_stop"])
        self.assertIsNone(series[(0.25, 23.0)]["x"])

    def test_single_paper_h_stop_serves_a_sweep_without_theta_axis(self):
        axes = ["R_a", "H_over_d"]
        rows = [{"axes": (0.3, H), "status": "converged", "h_over_d": str(H), "u_mean": "2"}
                for H in (10.0, 20.0)]
        series, _ = ps.flow_rule_series(axes, rows, {}, {25.0: 3.8})
        self.assertEqual(series[(0.3,)]["h_stop"], 3.8)


class Helpers(unittest.TestCase):
    def test_regime_categories(self):
        self.assertEqual(ps.regime_of({"status": "converged", "regime": "no-slip"}), "no-slip")
        self.assertEqual(ps.regime_of({"status": "converged", "regime": ""}), "u_b/u_s undefined")
        self.assertEqual(ps.regime_of({"status": "no_steady_flow", "regime": ""}), "no steady flow")
        self.assertEqual(ps.regime_of({"status": "failed", "regime": ""}), "failed")

    def test_panels_are_spread_evenly_and_keep_both_ends(self):
        keys = list(range(25))
        chosen, note = ps.pick_panels(keys)
        self.assertEqual((chosen, note), (keys, ""))
        old = ps.MAX_PANELS
        try:
            ps.MAX_PANELS = 6
            chosen, note = ps.pick_panels(keys)
        finally:
            ps.MAX_PANELS = old
        self.assertEqual(chosen, [0, 5, 10, 14, 19, 24])
        self.assertIn("6 of 25", note)

    def test_caption_wrap_keeps_mathtext_whole(self):
        text = r"a long caption with $\bar u$ and $Fr = 0.136\,h/h_{stop}$ in it, " * 3
        for width in range(12, 60, 7):
            for line in ps.wrap(text, width):
                self.assertEqual(line.count("$") % 2, 0, line)

    def test_axis_values_as_a_reader_writes_them(self):
        self.assertEqual(ps.value_text("H_over_d", 20.0), "$H$ = 20 d")
        self.assertEqual(ps.value_text("theta_deg", 23.5), r"$\theta$ = 23.5°")


class Figures(unittest.TestCase):
    def run_script(self, out, *extra):
        r = subprocess.run(["/usr/bin/python3", str(SCRIPT), "--out", str(out), *extra, str(out / "table.csv")],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return r

    def check_pngs(self, out, names):
        for n in names:
            p = out / n
            self.assertTrue(p.exists(), n)
            self.assertEqual(p.read_bytes()[:8], b"\x89PNG\r\n\x1a\n", n)

    def test_four_figures_with_and_without_basalts_arguments(self):
        names = ["local_ub_us.png", "local_regimes.png", "local_flow_rule.png", "local_hstop.png"]
        with tempfile.TemporaryDirectory() as d:
            out = Path(d)
            (out / "table.csv").write_text(table_text(synthetic_rows()))
            (out / "local_hstop.csv").write_text(
                "# h_stop implied by model local\nR_a,theta_deg,hold_up_over_d_lower,hold_up_over_d_upper,"
                "h_stop_upper\n0.5,23,2,4,6.6666667\n")
            self.run_script(out, "--paper-hstop", "23=7.0358,25=3.838", "--pouliquen-beta", "0.136",
                            "--regime-bounds", "0.02,0.15")
            self.check_pngs(out, names)
            for n in names:
                (out / n).unlink()
            self.run_script(out)
            self.check_pngs(out, names)

    def test_a_sweep_of_one_axis_and_no_steady_point(self):
        with tempfile.TemporaryDirectory() as d:
            out = Path(d)
            text = ("# case: c\nR_a,model,status,h_over_d,u_b,u_s,u_b_over_u_s,l_s,u_b_over_sqrt_T_b,h_b_over_d,"
                    "u_mean,hold_up_over_d,R_a_effective,regime,newton_iterations,wall_time_s,message\n"
                    '0.1,column,no_steady_flow,,,,,,,,,10,0.1,,,,"x"\n'
                    '0.2,column,no_steady_flow,,,,,,,,,10,0.2,,,,"x"\n')
            (out / "table.csv").write_text(text)
            self.run_script(out)
            self.check_pngs(out, ["column_ub_us.png"])


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])
