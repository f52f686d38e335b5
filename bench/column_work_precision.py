#!/usr/bin/python3
"""Work-precision of the column BVP: error against a converged reference versus wall time, for
basalt's mesh settings (initial density x refinement tolerance) and for the independent scipy
implementation (solve_bvp tolerance).

Usage:
  /usr/bin/python3 bench/column_work_precision.py BUILD/bench/column_reference [--png out.png]
The reference is basalt on a uniform mesh of density 512 (about 22 000 nodes) extrapolated with
Richardson (second order) from density 256; it agrees with scipy at tol 1e-10 to ~1e-7.
Error = max relative error over u_b (z = 0.5 d), u_s, h_b and h.
"""
import argparse
import json
import subprocess
import sys
import time

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from column_scipy import Column  # noqa: E402

KEYS = ("u_b", "u_s", "h_b", "h")


def basalt(binary, density, tol, refinements, repeats, case):
    out = subprocess.run([binary, *map(str, case), str(density), str(tol), str(refinements),
                          str(repeats)], capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def error(s, ref):
    return max(abs(s[k] - ref[k]) / abs(ref[k]) for k in KEYS)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--case", nargs=3, type=float, default=[25.0, 0.45, 22.0])
    ap.add_argument("--png", default=None)
    args = ap.parse_args()
    case = args.case
    a = basalt(args.binary, 256, 1e-5, 0, 1, case)
    b = basalt(args.binary, 512, 1e-5, 0, 1, case)
    ref = {k: b[k] + (b[k] - a[k]) / 3.0 for k in KEYS}
    rows = []
    for density, tol in [(1, 5e-5), (1, 2e-5), (1, 1e-5), (1, 5e-6), (1, 2e-6), (1, 1e-6),
                         (1, 3e-7), (1, 1e-7), (1, 3e-8), (1, 1e-8), (1, 1e-9)]:
        r = basalt(args.binary, density, tol, 8, 20, case)
        rows.append(("basalt", f"refine_tol={tol:g}", r["nodes"], r["wall_time_s"], error(r, ref)))
    for density in (1, 2, 4, 8, 16, 32, 64):
        r = basalt(args.binary, density, 1e-5, 0, 5, case)
        rows.append(("basalt", f"uniform density={density}", r["nodes"], r["wall_time_s"],
                     error(r, ref)))
    col = Column(*case)
    for tol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        t0 = time.perf_counter()
        sol = col.solve(tol=tol)
        wall = time.perf_counter() - t0
        s = col.summary(sol)
        rows.append(("scipy", f"tol={tol:g}", s["nodes"], wall, error(s, ref)))
    print(f"case theta={case[0]} R_a={case[1]} M={case[2]}; reference {json.dumps(ref)}")
    print(f"{'code':7s} {'setting':26s} {'nodes':>7s} {'wall [ms]':>10s} {'max rel err':>12s}")
    for code, setting, nodes, wall, err in rows:
        print(f"{code:7s} {setting:26s} {nodes:7d} {wall * 1e3:10.3f} {err:12.2e}")
    if args.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for code, marker, filt in (("basalt", "o", "refine"), ("basalt", "s", "uniform"),
                                   ("scipy", "^", "tol")):
            pts = [(w, e) for c, s, _, w, e in rows if c == code and s.startswith(filt)]
            ax.loglog([p[0] * 1e3 for p in pts], [p[1] for p in pts], marker + "-",
                      label=f"{code} ({filt})")
        ax.set_xlabel("wall time per solve [ms]")
        ax.set_ylabel("max relative error (u_b, u_s, h_b, h)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.png, dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
