"""pytest suite of the Python module: every function against the CLI that shares its code.

Run by ctest (python.pytest) with PYTHONPATH=<build>/python and BASALT_EXE=<build>/basalt.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import basalt

ROOT = Path(__file__).resolve().parents[2]
EXE = os.environ.get("BASALT_EXE", str(ROOT / "build" / "basalt"))
DEFAULT = ROOT / "cases" / "default.toml"


def cli(*args, **kw):
    return subprocess.run([EXE, *map(str, args)], check=True, capture_output=True, text=True, **kw)


def strip_timing(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if "wall_time" not in k}


def columns(profile):
    return profile if isinstance(profile, dict) else {k: profile[k].to_numpy() for k in profile}


# ---- cases ---------------------------------------------------------------------------------
def test_load_case_is_basalt_check():
    case = basalt.load_case(DEFAULT)
    assert case.name == "default"
    assert case.describe() == cli("check", DEFAULT).stdout


def test_overrides_replace_keys_and_are_validated():
    case = basalt.load_case(DEFAULT, **{"flow.theta_deg": 26.5}, continuum__models=["column"])
    assert case.scene()["theta_deg"] == 26.5
    assert case.models == ["column"]
    with pytest.raises(basalt.CaseError) as e:
        basalt.load_case(DEFAULT, **{"flow.theta_deg": 95})
    err = e.value
    assert isinstance(err, ValueError)
    assert (err.key, err.value, err.line) == ("flow.theta_deg", "95", 0)
    assert err.file.endswith("default.toml (override)")
    assert "(0, 90)" in err.problem
    with pytest.raises(basalt.CaseError, match="did you mean 'flow.theta_deg'"):
        basalt.load_case(DEFAULT, flow__theta_dg=25)
    with pytest.raises(TypeError):
        basalt.load_case(DEFAULT, **{"flow.theta_deg": {"a": 1}})


def test_case_errors_name_file_line_key_and_value(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(DEFAULT.read_text().replace("theta_deg = 25.0", "theta_deg = -3.0"))
    with pytest.raises(basalt.CaseError) as e:
        basalt.load_case(bad)
    assert e.value.file == str(bad)
    assert e.value.key == "flow.theta_deg" and e.value.value == "-3.0"
    assert e.value.line == next(i for i, l in enumerate(bad.read_text().splitlines(), 1)
                                if l.startswith("theta_deg"))


# ---- solve ---------------------------------------------------------------------------------
SHIPPED = sorted([DEFAULT, *(ROOT / "cases" / "validation").glob("*.toml")])


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
@pytest.mark.parametrize("model", basalt.MODELS)
def test_solve_writes_the_cli_files(model, path, tmp_path):
    case = basalt.load_case(path)
    ran = subprocess.run([EXE, "solve", path, "--model", model, "--out", tmp_path / "cli",
                          "--no-plot"], capture_output=True, text=True)
    if ran.returncode != 0:  # no steady flow in this model: Python must say so too
        assert "no steady" in (ran.stdout + ran.stderr).lower(), ran.stderr
        with pytest.raises(basalt.NoSteadyFlow):
            basalt.solve(case, model)
        return
    res = basalt.solve(case, model)
    res.write(tmp_path / "py")
    py_csv = (tmp_path / "py" / "profile.csv").read_bytes()
    assert py_csv == (tmp_path / "cli" / "profile.csv").read_bytes()
    py_sum = json.loads((tmp_path / "py" / "summary.json").read_text())
    cli_sum = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert strip_timing(py_sum) == strip_timing(cli_sum)
    assert strip_timing(res.summary) == strip_timing(cli_sum)
    # the in-memory profile is the written one (the file has 10 significant digits or more)
    written = columns(basalt.read_profile(tmp_path / "py" / "profile.csv")[0])
    for name, values in columns(res.profile).items():
        ok = np.isfinite(written[name])
        np.testing.assert_allclose(values[ok], written[name][ok], rtol=1e-8, atol=1e-12)


def test_solve_refuses_unknown_models_and_reports_no_steady_flow():
    case = basalt.load_case(DEFAULT)
    with pytest.raises(ValueError, match="unknown model"):
        basalt.solve(case, "bagnold")
    steep = basalt.load_case(DEFAULT, **{"flow.theta_deg": 50.0})
    with pytest.raises(basalt.NoSteadyFlow):
        basalt.solve(steep, "local")


# ---- sweep ---------------------------------------------------------------------------------
def test_sweep_of_100_points_is_the_cli_table(tmp_path):
    case = basalt.load_case(DEFAULT)
    ra = [round(0.05 + 0.07 * i, 6) for i in range(10)]
    th = [round(22.0 + 0.5 * i, 6) for i in range(10)]
    table = basalt.sweep(case, {"R_a": ra, "theta_deg": th}, models=["nonlocal"])
    t = columns(table)
    assert len(t["u_s"]) == 100
    assert set(t["status"]) <= {"converged", "no_steady_flow"}
    spec = tmp_path / "s.toml"
    spec.write_text(f'case = "{DEFAULT}"\nmodels = ["nonlocal"]\n'
                    f'[[axis]]\nparameter = "R_a"\nvalues = {ra}\n'
                    f'[[axis]]\nparameter = "theta_deg"\nvalues = {th}\n')
    cli("sweep", spec, "--out", tmp_path / "out", "--no-plot")
    ref = basalt._parse_table((tmp_path / "out" / "table.csv").read_text())
    for name in ref:
        if name in ("wall_time_s", "message"):
            continue
        a, b = np.asarray(t[name]), np.asarray(ref[name])
        if a.dtype == object:
            assert list(a) == list(b), name
        else:
            np.testing.assert_array_equal(a, b, err_msg=name)


def test_sweep_refuses_unknown_axes():
    case = basalt.load_case(DEFAULT)
    with pytest.raises(ValueError, match="unknown sweep parameter"):
        basalt.sweep(case, {"slope": [20, 25]})


# ---- closures ------------------------------------------------------------------------------
def test_closures_are_the_cli_closures_and_broadcast():
    phi = np.array([[0.3, 0.45], [0.55, 0.57]])
    c = basalt.closures(phi, e_n=0.8, mu_p=0.5, phi_c=0.58)
    assert c["f1"].shape == (2, 2)
    ref = json.loads(cli("closures", "--phi", 0.55, "--e-n", 0.8, "--mu-p", 0.5).stdout)
    # the CLI prints 10 significant digits
    for key, cli_key in (("g0", "g0"), ("J", "J"), ("X", "X"), ("f1", "f1_pressure"),
                         ("f2", "f2_shear"), ("f3", "f3_dissipation"), ("f4", "f4_conductivity"),
                         ("mu", "mu_kinetic_theory"), ("I", "I_kinetic_theory"),
                         ("T_over_gammadot2", "T_over_d2_gammadot2")):
        assert c[key][1, 0] == pytest.approx(ref[cli_key], rel=2e-9), key
    # broadcasting over e_n: more dissipation, lower T/(d gammadot)^2
    t = basalt.closures(0.55, e_n=[0.5, 0.8, 0.95])["T_over_gammadot2"]
    assert t.shape == (3,) and np.all(np.diff(t) > 0)


# ---- files ---------------------------------------------------------------------------------
def test_read_profile_and_summary_of_a_stored_dem_run():
    run = ROOT / "cases" / "reference" / "default"
    cols, header = basalt.read_profile(run / "profile.csv")
    cols = columns(cols)
    assert header["model"] == "dem"
    import csv
    rows = list(csv.DictReader(l for l in (run / "profile.csv").read_text().splitlines()
                               if not l.startswith("#")))
    for name in ("z_over_d", "u", "u_err", "phi", "T"):
        want = np.array([float(r[name]) if r[name] != "" else np.nan for r in rows])
        np.testing.assert_array_equal(cols[name], want, err_msg=name)
    s = basalt.read_summary(run / "summary.json")
    assert s["u_s"] == pytest.approx(13.00873019)


# ---- DEM -----------------------------------------------------------------------------------
TINY = {"flow.H_over_d": 3.0, "flow.L_over_d": 8.0, "flow.W_over_d": 5.0,
        "dem.t_max": 3.0, "dem.steady_window": 0.5, "dem.average_time": 0.5,
        "dem.threads": 1, "dem.checkpoint_interval": 0.05, "output.snapshot_interval": 0.0,
        "dem.steady_tolerance": 0.99}

def interrupted_at_first_checkpoint(command, out, env):
    """Runs command, sends it SIGINT once out/checkpoint.bin is there, returns its stdout, stderr."""
    p = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (out / "checkpoint.bin").exists() and time.time() < deadline and p.poll() is None:
        time.sleep(0.05)
    assert p.poll() is None, p.communicate()
    p.send_signal(signal.SIGINT)
    return p.communicate(timeout=120)


RUNNER = """
import os, sys, basalt
case = basalt.load_case(sys.argv[1], **{k: float(v) if '.' in v else int(v)
                                        for k, v in (a.split('=') for a in sys.argv[3:])})
try:
    rc = basalt.run(case, sys.argv[2], resume=os.environ.get('RESUME') == '1', progress=False)
    print('rc', rc)
except KeyboardInterrupt as e:
    print('interrupted', e)
"""


def test_dem_run_interrupted_and_resumed(tmp_path):
    args = [f"{k}={v}" for k, v in TINY.items()]
    out = tmp_path / "run"
    script = tmp_path / "runner.py"
    script.write_text(RUNNER)
    env = dict(os.environ)
    stdout, stderr = interrupted_at_first_checkpoint([sys.executable, script, DEFAULT, out, *args], out, env)
    assert "interrupted" in stdout, (stdout, stderr)
    assert (out / "checkpoint.bin").exists()
    assert not (out / "profile.csv").exists()
    env["RESUME"] = "1"
    r = subprocess.run([sys.executable, script, DEFAULT, out, *args], env=env,
                       capture_output=True, text=True, timeout=600)
    assert "rc 0" in r.stdout, (r.stdout, r.stderr)
    assert json.loads((out / "run.json").read_text())["resumed"] is True
    cols, header = basalt.read_profile(out / "profile.csv")
    assert header["model"] == "dem" and len(columns(cols)["u"]) > 0
    assert basalt.read_summary(out / "summary.json")["u_s"] > 0


# ---- the example in docs/ ------------------------------------------------------------------
def test_flow_rule_example_runs(tmp_path):
    r = subprocess.run([sys.executable, ROOT / "docs" / "examples" / "flow_rule.py", "--out", tmp_path],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "flow_rule.png").stat().st_size > 10000
    rows = (tmp_path / "flow_rule.csv").read_text().splitlines()[1:]
    froude = np.array([float(l.split(",")[4]) for l in rows])
    assert len(rows) >= 60 and np.all(np.isfinite(froude)) and np.all(froude > 0)
    # Bagnold-like: at fixed slope and roughness the Froude number grows with the depth
    by = {}
    for l in rows:
        ra, th, h, _, f = map(float, l.split(","))
        by.setdefault((ra, th), []).append((h, f))
    for key, pts in by.items():
        pts.sort()
        assert pts[-1][1] > pts[0][1], key


def test_dem_progress_callback_reports_and_can_stop_the_run(tmp_path):
    case = basalt.load_case(DEFAULT, **TINY)
    seen = []

    class Enough(Exception):
        pass

    def on_progress(p):
        seen.append(p)
        if p["t"] > 0.3:
            raise Enough()

    with pytest.raises(Enough):
        basalt.run(case, tmp_path / "run", progress=on_progress, every_s=0.0)
    assert seen and {"phase", "t", "t_end", "eta_s", "steady", "steady_expected_t"} <= set(seen[0])
    assert all(b["t"] >= a["t"] for a, b in zip(seen, seen[1:]))
    assert (tmp_path / "run" / "checkpoint.bin").exists()  # stopped as on Ctrl-C
    # the callback's stop leaves no stop request behind: the resumed run completes
    assert basalt.run(case, tmp_path / "run", resume=True, progress=False) == 0


# ---- import and fit ------------------------------------------------------------------------
FLAT_DUMP = """ITEM: TIMESTEP
{step}
ITEM: NUMBER OF ATOMS
3
ITEM: BOX BOUNDS pp pp fm
0 0.0125
0 0.0125
0 0.05
ITEM: ATOMS id type x y z vx vy vz radius density
1 1 0.003 0.003 0.00249995 0.10 0 0 0.0025 2500
2 1 0.009 0.006 0.0075 0.20 0 0.01 0.0025 2500
3 1 0.006 0.010 0.0125 0.30 0 0 0.0025 2500
"""


def test_import_is_basalt_import(tmp_path):
    dump = tmp_path / "flat.dump"
    dump.write_text(FLAT_DUMP.format(step=100) + FLAT_DUMP.format(step=200))
    cols, header = basalt.import_dumps([dump], tmp_path / "py", theta_deg=25.0)
    cli("import", dump, "--out", tmp_path / "cli", "--theta", 25, "--no-plot")
    assert (tmp_path / "py" / "profile.csv").read_bytes() == (tmp_path / "cli" / "profile.csv").read_bytes()
    assert header["model"] == "dem" and np.all(np.isfinite(columns(cols)["u"]))
    # a dump whose flow floats above zlo and has no base particles: the origin is refused
    floating = tmp_path / "floating.dump"
    floating.write_text(FLAT_DUMP.format(step=100).replace("0.00249995", "0.0040"))
    with pytest.raises(RuntimeError, match="give --z-base"):
        basalt.import_dumps([floating], tmp_path / "f")
    basalt.import_dumps([floating], tmp_path / "f", z_base=0.0)


def test_fit_is_basalt_fit(tmp_path):
    runs = [ROOT / "cases" / "reference" / "validation" / c / "dem" / "profile.csv"
            for c in ("Ra0.00_th25", "Ra0.25_th25", "Ra0.45_th25", "Ra0.75_th25")]
    fits = basalt.fit(runs, tmp_path / "py")
    cli("fit", *runs, "--out", tmp_path / "cli", "--no-plot")
    ref = json.loads((tmp_path / "cli" / "fits.json").read_text())
    drop = lambda d: {k: v for k, v in d.items() if k not in ("code_version", "wall_time_s")}
    assert drop(fits) == drop(ref)


# ---- the rheometer -------------------------------------------------------------------------
def test_shear_is_the_cli_and_refuses_a_bad_case(tmp_path):
    src = (ROOT / "cases" / "rheometer" / "phi0.560.toml").read_text()
    short = (src.replace("particles = 2000", "particles = 300").replace("strain_develop = 8.0", "strain_develop = 1.0")
             .replace("strain_average = 30.0", "strain_average = 2.0"))
    case = tmp_path / "short.toml"
    case.write_text(short)
    r = basalt.shear(case, tmp_path / "py")
    cli("shear", case, "--out", tmp_path / "cli", "--quiet")
    c = json.loads((tmp_path / "cli" / "shear.json").read_text())
    assert strip_timing(r) == strip_timing(c)  # the same run, bitwise
    assert 0.3 < r["mu"] < 0.8 and r["I"] > 0 and r["mu_err"] > 0
    bad = tmp_path / "bad.toml"
    bad.write_text(short.replace("solid_fraction = 0.560", "solid_fraction = 0.7"))
    with pytest.raises(basalt.CaseError) as e:
        basalt.shear(bad, tmp_path / "bad")
    assert e.value.key == "shear.solid_fraction" and e.value.value == "0.7"
    assert not (tmp_path / "bad" / "shear.json").exists()


WALL_SHEAR_RUNNER = """
import os, sys, basalt
try:
    r = basalt.wall_shear(sys.argv[1], sys.argv[2], resume=os.environ.get('RESUME') == '1')
    print('done', r['wall_speed'])
except KeyboardInterrupt as e:
    print('interrupted', e)
"""


def test_wall_shear_interrupted_and_resumed(tmp_path):
    src = (ROOT / "cases" / "wall_shear" / "Ra0.55_mu25.toml").read_text()
    short = (src.replace("particles = 1600", "particles = 300").replace("L_over_d = 10.0", "L_over_d = 5.0")
             .replace("W_over_d = 10.0", "W_over_d = 5.0").replace("t_develop = 3.0", "t_develop = 0.35")
             .replace("t_average = 5.0", "t_average = 0.1").replace("sample_interval = 0.005", "sample_interval = 0.002")
             .replace("seed = 1", "seed = 1\ncheckpoint_interval = 0.05"))
    assert "checkpoint_interval = 0.05" in short
    case = tmp_path / "short.toml"
    case.write_text(short)
    whole = basalt.wall_shear(case, tmp_path / "whole")
    script = tmp_path / "runner.py"
    script.write_text(WALL_SHEAR_RUNNER)
    out = tmp_path / "cut"
    env = dict(os.environ)
    stdout, stderr = interrupted_at_first_checkpoint([sys.executable, script, case, out], out, env)
    assert "interrupted" in stdout and "resume with wall_shear" in stdout, (stdout, stderr)
    assert not (out / "wall_shear.json").exists()
    env["RESUME"] = "1"
    r = subprocess.run([sys.executable, script, case, out], env=env, capture_output=True, text=True, timeout=600)
    assert "done" in r.stdout, (r.stdout, r.stderr)
    resumed = json.loads((out / "wall_shear.json").read_text())
    assert strip_timing(resumed) == strip_timing(whole)  # bitwise the uninterrupted run
    for f in ("series.csv", "profile_bottom.csv", "profile_top.csv"):
        assert (out / f).read_text() == (tmp_path / "whole" / f).read_text(), f


def test_wall_shear_is_the_cli_and_refuses_a_bad_case(tmp_path):
    src = (ROOT / "cases" / "wall_shear" / "Ra0.55_mu25.toml").read_text()
    short = (src.replace("particles = 1600", "particles = 250").replace("L_over_d = 10.0", "L_over_d = 5.0")
             .replace("W_over_d = 10.0", "W_over_d = 5.0").replace("t_develop = 3.0", "t_develop = 0.35")
             .replace("t_average = 5.0", "t_average = 0.1").replace("sample_interval = 0.005", "sample_interval = 0.002"))
    case = tmp_path / "short.toml"
    case.write_text(short)
    r = basalt.wall_shear(case, tmp_path / "py")
    cli("wall-shear", case, "--out", tmp_path / "cli", "--quiet")
    c = json.loads((tmp_path / "cli" / "wall_shear.json").read_text())
    assert strip_timing(r) == strip_timing(c)  # the same run, bitwise
    assert r["wall_speed"] > 0 and r["P_lid"] > 0 and r["wall_u_b_err"] > 0
    bad = tmp_path / "bad.toml"
    bad.write_text(short.replace("mu = 0.466308", "mu = 2.5"))
    with pytest.raises(basalt.CaseError) as e:
        basalt.wall_shear(bad, tmp_path / "bad")
    assert e.value.key == "wall_shear.mu" and e.value.value == "2.5"
    assert not (tmp_path / "bad" / "wall_shear.json").exists()
