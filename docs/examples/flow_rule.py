#!/usr/bin/env python3
"""The flow rule of the nonlocal model in Pouliquen's form, from Python.

Sweeps the hold-up (thickness) at three slopes and two roughnesses and plots the depth-averaged
Froude number u_mean/sqrt(h cos(theta)) against h/d. Writes flow_rule.png and flow_rule.csv.

    PYTHONPATH=build/python /usr/bin/python3 docs/examples/flow_rule.py --out out/flow_rule
"""
import argparse
from pathlib import Path

import numpy as np

import basalt

ROOT = Path(__file__).resolve().parents[2]
ap = argparse.ArgumentParser()
ap.add_argument("--out", default="out/flow_rule")
ap.add_argument("--case", default=str(ROOT / "cases" / "validation" / "Ra0.25_th25.toml"))
a = ap.parse_args()
out = Path(a.out)
out.mkdir(parents=True, exist_ok=True)

case = basalt.load_case(a.case)
table = basalt.sweep(case, {"hold_up_over_d": np.linspace(2.0, 30.0, 15),
                            "theta_deg": [23.0, 25.0, 27.0], "R_a": [0.25, 0.65]},
                     models=["nonlocal"])
t = table if isinstance(table, dict) else {k: table[k].to_numpy() for k in table}
ok = t["status"] == "converged"
fr = np.full(len(ok), np.nan)
fr[ok] = t["u_mean"][ok] / np.sqrt(t["h_over_d"][ok] * np.cos(np.radians(t["theta_deg"][ok])))

with open(out / "flow_rule.csv", "w") as f:
    f.write("R_a,theta_deg,h_over_d,u_mean,froude\n")
    for i in np.flatnonzero(ok):
        f.write(f"{t['R_a'][i]:.6g},{t['theta_deg'][i]:.6g},{t['h_over_d'][i]:.6g},"
                f"{t['u_mean'][i]:.6g},{fr[i]:.6g}\n")

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(6, 4))
for ra, ls in ((0.25, "-"), (0.65, "--")):
    for th, col in ((23.0, "C0"), (25.0, "C1"), (27.0, "C3")):
        sel = ok & (t["R_a"] == ra) & (t["theta_deg"] == th)
        ax.plot(t["h_over_d"][sel], fr[sel], ls, color=col, marker="o", ms=3,
                label=f"R_a = {ra}, θ = {th:g}°")
ax.set_xlabel("h/d")
ax.set_ylabel(r"$\bar u/\sqrt{g h \cos\theta}$")
ax.set_title(f"nonlocal model flow rule ({Path(a.case).name})")
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "flow_rule.png", dpi=120)
print(f"{int(ok.sum())} steady points -> {out / 'flow_rule.png'}")
