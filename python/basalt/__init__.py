"""basalt from Python: the continuum solvers, closures, sweeps, profiles and the DEM.

Units (as in every basalt file): lengths in particle diameters d, velocities in sqrt(g d),
temperatures T in g d, stresses in rho_p g d, shear rates in sqrt(g/d).

    import basalt
    case = basalt.load_case("cases/default.toml", **{"flow.theta_deg": 26})
    res = basalt.solve(case, model="nonlocal")
    res.profile["u"], res.summary["u_s"]

Errors in a case (or an override) raise basalt.CaseError, a ValueError that carries file, line,
key, value and problem; a scene without a steady flow in the model raises basalt.NoSteadyFlow.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import signal
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from . import _basalt

__all__ = [
    "Case", "CaseError", "NoSteadyFlow", "Result", "load_case", "solve", "sweep", "closures",
    "read_profile", "read_summary", "run", "shear", "wall_shear", "import_dumps", "fit", "version", "MODELS",
]

CaseError = _basalt.CaseError
NoSteadyFlow = _basalt.NoSteadyFlow
Case = _basalt.Case
MODELS = ("local", "local_basal", "column", "nonlocal")


def version() -> str:
    """The code version of the compiled core (git describe at build time)."""
    return _basalt.version()


def _toml_literal(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string is a JSON string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_literal(key, v) for v in value) + "]"
    raise TypeError(f"override {key}: {type(value).__name__} is not a TOML value "
                    "(bool, int, float, str or a list of them)")


def load_case(path: str | os.PathLike, **overrides: Any) -> Case:
    """Reads and validates a case file exactly as `basalt check` does.

    Overrides replace keys by their dotted path before validation, e.g.
    ``load_case(p, **{"flow.theta_deg": 26.0, "continuum.models": ["column"]})``; a double
    underscore may stand for the dot: ``load_case(p, flow__theta_deg=26.0)``. Raises CaseError.
    """
    ov = [(k.replace("__", "."), _toml_literal(k, v)) for k, v in overrides.items()]
    return _basalt.load_case(os.fspath(path), ov)


def _frame(columns: Mapping[str, np.ndarray]):
    try:
        import pandas as pd
    except ImportError:
        return dict(columns)
    return pd.DataFrame(dict(columns))


class Result:
    """One solved continuum model.

    profile: the profile columns (z_over_d, phi, u, gammadot, T, P, tau, mu, I) as numpy arrays,
    a pandas DataFrame when pandas is installed; summary: summary.json as a dict (the CLI's
    content); extras: the model's own scalars. write(dir) writes the CLI's files.
    """

    def __init__(self, solution):
        self._s = solution
        self.model: str = solution.model
        self.profile = _frame(solution.profile)
        self.summary: dict = json.loads(solution.summary_json)
        self.extras: dict = dict(solution.extras)

    def write(self, directory: str | os.PathLike, plot: bool = False) -> None:
        """Writes profile.csv and summary.json (and profile.png with plot) into directory."""
        self._s.write(os.fspath(directory), plot)

    def __repr__(self) -> str:
        s = self.summary
        return (f"Result(model={self.model!r}, h={s.get('h_over_d')}, u_b={s.get('u_b')}, "
                f"u_s={s.get('u_s')}, u_mean={s.get('u_mean')})")


def solve(case: Case, model: str = "nonlocal") -> Result:
    """Solves one continuum model (local, local_basal, column, nonlocal) on the case.

    Same solver and settings as `basalt solve CASE --model MODEL`; releases the GIL.
    """
    if model not in MODELS:
        raise ValueError(f"unknown model {model!r} (allowed: {', '.join(MODELS)})")
    return Result(_basalt.solve(case, model))


def _parse_table(text: str):
    lines = [l for l in text.splitlines() if l and not l.startswith("#")]
    import csv
    rows = list(csv.reader(lines))
    names, body = rows[0], rows[1:]
    cols: dict[str, Any] = {}
    for i, name in enumerate(names):
        vals = [r[i] if i < len(r) else "" for r in body]
        try:
            cols[name] = np.array([float(v) if v != "" else np.nan for v in vals])
        except ValueError:
            cols[name] = np.array(vals, dtype=object)
    return cols


def sweep(case: Case, axes: Mapping[str, Iterable[float]], models: Sequence[str] = ("column",),
          threads: int = 0):
    """A continuum parameter study, as `basalt sweep` runs it.

    axes: parameter -> values, in order; the first axis is the continuation direction (each
    column solve starts from its neighbour's solution), the others span independent paths solved
    in parallel (threads; 0 = all cores). Parameters: R_a, theta_deg, hold_up_over_d, H_over_d,
    e_n, mu_p, e_n_base. Returns table.csv's columns (a DataFrame with pandas). Releases the GIL.
    """
    ax = [(str(k), [float(v) for v in vals]) for k, vals in axes.items()]
    return _frame(_parse_table(_basalt.sweep_table(case, ax, list(models), int(threads))))


def closures(phi, e_n=0.8, mu_p=0.5, phi_c: float | None = None, berzi_lambda: bool = True):
    """The kinetic-theory closures, vectorised: g0, J, X, f1..f4 and, for homogeneous shear,
    mu, I and T/(d gammadot)^2, at every phi (numpy broadcasting over phi, e_n, mu_p).

    phi_c defaults to the calibrated 0.5916 that the case files use (the paper's is 0.58).
    """
    p, e, m = np.broadcast_arrays(np.asarray(phi, float), np.asarray(e_n, float),
                                  np.asarray(mu_p, float))
    shape = p.shape
    pc = _basalt.calibrated_kinetic_phi_c if phi_c is None else float(phi_c)
    out = _basalt.kinetic_closures(np.ascontiguousarray(p.ravel()), np.ascontiguousarray(e.ravel()),
                                   np.ascontiguousarray(m.ravel()), pc, bool(berzi_lambda))
    return {k: v.reshape(shape) for k, v in out.items()}


def read_profile(path: str | os.PathLike):
    """Reads a profile.csv (any model, DEM or imported). Returns (columns, header): columns as
    numpy arrays (a DataFrame with pandas; empty fields read as NaN), header the '# key: value'
    lines."""
    cols, header = _basalt.read_profile(os.fspath(path))
    return _frame(cols), dict(header)


def read_summary(path: str | os.PathLike) -> dict:
    """Reads a summary.json into a dict."""
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def import_dumps(dumps: Sequence[str | os.PathLike], out: str | os.PathLike, *,
                 contacts: Sequence[str | os.PathLike] = (), name: str = "imported",
                 flow_types: Sequence[int] = (), base_types: Sequence[int] = (),
                 rho_p: float = 0.0, z_base: float | None = None,
                 first_step: int | None = None, last_step: int | None = None, stride: int = 1,
                 bin: float = 1.0, theta_deg: float | None = None, R_a: float | None = None,
                 contact_columns: str = "", force_on_second: bool = False, plot: bool = False):
    """LAMMPS/LIGGGHTS dumps -> a DEM profile, as `basalt import` (same options, SI units in the
    dumps). Writes profile.csv and summary.json (and profile.png with plot) into out and returns
    read_profile(out/profile.csv). Raises RuntimeError with the reason on a malformed dump or an
    origin it cannot determine (give z_base)."""
    first = -(2 ** 63) if first_step is None else int(first_step)
    last = 2 ** 63 - 1 if last_step is None else int(last_step)
    rc = _basalt.import_dumps([os.fspath(d) for d in dumps], os.fspath(out),
                              [os.fspath(c) for c in contacts], name, list(flow_types),
                              list(base_types), float(rho_p), z_base, first, last, int(stride),
                              float(bin), theta_deg, R_a, contact_columns, bool(force_on_second),
                              bool(plot))
    if rc != 0:
        raise RuntimeError(f"basalt import exited {rc}")
    return read_profile(Path(out) / "profile.csv")


def fit(profiles: Sequence[str | os.PathLike], out: str | os.PathLike, plot: bool = False) -> dict:
    """The paper's laws fitted to profile.csv files (each with its summary.json beside it), as
    `basalt fit`; writes fits.json and one CSV per law into out and returns fits.json as a dict."""
    rc = _basalt.fit_profiles([os.fspath(p) for p in profiles], os.fspath(out), bool(plot))
    if rc != 0:
        raise RuntimeError(f"basalt fit exited {rc}")
    return read_summary(Path(out) / "fits.json")


@contextlib.contextmanager
def _python_signal_handlers_kept():
    """The DEM commands install basalt's SIGINT/SIGTERM handlers (a stop with a checkpoint);
    Python's own come back afterwards."""
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in saved.items():
            signal.signal(s, h)


def shear(path: str | os.PathLike, out: str | os.PathLike, progress: bool = False) -> dict:
    """Runs the DEM rheometer case at path (name, [particles], [shear]; docs/dem-simple-shear.md)
    into out, as `basalt shear`, and returns its shear.json as a dict (P, tau, T, mu, I, alpha,
    P_over_rho_T, viscosity, ... each with _err). Releases the GIL. Raises CaseError for a bad case,
    before anything runs."""
    rc = _basalt.shear_case(os.fspath(path), os.fspath(out), bool(progress))
    if rc != 0:
        raise RuntimeError(f"basalt shear exited {rc}")
    return read_summary(Path(out) / "shear.json")


def wall_shear(path: str | os.PathLike, out: str | os.PathLike, progress: bool = False,
               resume: bool = False) -> dict:
    """Runs the case of the rheometer with walls at path (name, [particles], [base], [wall_shear];
    docs/dem-wall-shear.md) into out, as `basalt wall-shear`, and returns its wall_shear.json as a
    dict (wall_speed, gap_over_d, the stresses on both walls, bulk_I, and each wall's u_b, T_b, phi_b,
    l_s, ... each with _err). Releases the GIL. Raises CaseError for a bad case, before anything runs.

    Ctrl-C (SIGINT) or SIGTERM stops the run with a checkpoint (out/checkpoint.bin), as in the CLI,
    and then raises KeyboardInterrupt; wall_shear(..., resume=True) continues it, or lengthens a
    finished run's averaging when the case's t_average was raised."""
    with _python_signal_handlers_kept():
        rc, stopped, message = _basalt.wall_shear_case(os.fspath(path), os.fspath(out), bool(progress),
                                                       bool(resume))
    if stopped:
        raise KeyboardInterrupt(f"basalt {message}; resume with wall_shear(path, out, resume=True)")
    if rc != 0:
        raise RuntimeError(f"basalt wall-shear exited {rc}")
    return read_summary(Path(out) / "wall_shear.json")


def run(case: Case, out: str | os.PathLike, resume: bool = False, progress: Any = True,
        every_s: float = 2.0) -> int:
    """Runs the DEM protocol of the case (fill, steady state, averaging) into out, as `basalt run`.

    progress: True for the CLI's progress line on stderr, False for none, "tqdm" for a tqdm bar
    (when tqdm is installed), or a callable that receives a dict (phase, t, t_end, steps_per_s,
    eta_s, steady, steady_measure, steady_expected_t: the estimated time of steady state, NaN
    while there is none) at most every every_s seconds of wall time; if it raises, the
    run stops with a checkpoint and the exception propagates.

    Releases the GIL. Ctrl-C (SIGINT) or SIGTERM stops the run with a checkpoint, as in the CLI,
    and then raises KeyboardInterrupt; run(..., resume=True) continues it. Returns 0, or 1 when
    steady state was not reached within dem.t_max (series and checkpoint written, no profile).
    """
    callback, bar = None, None
    if progress == "tqdm":
        try:
            from tqdm import tqdm
        except ImportError:
            progress = True
        else:
            bar = tqdm(unit="s sim", bar_format="{desc} {n:.2f}/{total:.2f} s sim [{elapsed}<{remaining}]")

            def callback(p):
                bar.set_description(p["phase"])
                bar.total = p["t_end"]
                bar.n = p["t"]
                bar.refresh()
    elif callable(progress):
        callback = progress
    try:
        with _python_signal_handlers_kept():
            rc, stopped, message = _basalt.run_dem(case, os.fspath(out), bool(resume),
                                                   progress is True, callback, float(every_s))
    finally:
        if bar is not None:
            bar.close()
    if stopped:
        raise KeyboardInterrupt(f"basalt run {message}; resume with run(case, out, resume=True)")
    return rc
