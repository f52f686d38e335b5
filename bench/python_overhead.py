#!/usr/bin/env python3
"""Cost of calling a solve from Python against the same solve in C++.

The C++ time is the solver's own (the result's wall_time_s, measured inside the library around
the solve); the Python time is the wall time of basalt.solve() around it, which adds the call,
the GIL release, the copy of the profile into numpy arrays and the parsing of summary.json.
Both come from the same calls, alternated, so the ratio is measured in one run.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py [CASE] [--model M] [--n N]
"""
import argparse
import statistics
import time
from pathlib import Path

import basalt

ap = argparse.ArgumentParser()
ap.add_argument("case", nargs="?", default=str(Path(__file__).resolve().parents[1] / "cases" / "validation" / "Ra0.25_th25_H40.toml"))
ap.add_argument("--model", default="column")
ap.add_argument("--n", type=int, default=40)
a = ap.parse_args()

case = basalt.load_case(a.case)
basalt.solve(case, a.model)  # warm caches
py, cpp = [], []
for _ in range(a.n):
    t0 = time.perf_counter()
    r = basalt.solve(case, a.model)
    py.append(time.perf_counter() - t0)
    cpp.append(r.summary["wall_time_s"])
mp, mc = statistics.median(py), statistics.median(cpp)
print(f"case {a.case}, model {a.model}, {a.n} solves, {len(r.profile['u'])} profile rows")
print(f"median C++ solve {mc * 1e3:.3f} ms, median basalt.solve {mp * 1e3:.3f} ms, "
      f"ratio {mp / mc:.4f} (overhead {100 * (mp / mc - 1):.2f} %)")
