#!/usr/bin/env python3
"""The local model's measured wall reads the stored cells: the compiled table
(continuum/src/measured_wall_cells.cpp) is what scripts/wall_cells_table.py makes of
cases/reference/wall_shear/, and the script's report of the cells (scripts/wall_shear_report.py)
runs on them."""
import os
import subprocess
import sys
import tempfile

root = sys.argv[1]
made = subprocess.run([sys.executable, os.path.join(root, "scripts", "wall_cells_table.py"),
                       os.path.join(root, "cases", "reference", "wall_shear")],
                      check=True, capture_output=True, text=True).stdout
with open(os.path.join(root, "continuum", "src", "measured_wall_cells.cpp")) as f:
    compiled = f.read()
if made != compiled:
    sys.exit("continuum/src/measured_wall_cells.cpp is not the table of cases/reference/wall_shear/: regenerate it "
             "with scripts/wall_cells_table.py")
rows = [l for l in compiled.splitlines() if l.strip().startswith("{") and "//" in l]
if len(rows) < 8:
    sys.exit(f"only {len(rows)} stored cells in the table")
with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "r.md")
    subprocess.run([sys.executable, os.path.join(root, "scripts", "wall_shear_report.py"), "--cells",
                    os.path.join(root, "cases", "reference", "wall_shear"), "--chute",
                    os.path.join(root, "cases", "reference", "validation"), "--out", out],
                   check=True, capture_output=True, text=True)
    text = open(out).read()
    if "cell / chute − 1" not in text or "| Ra0.25_mu25 | Ra0.25_th25 |" not in text:
        sys.exit("the report did not pair the R_a = 0.25, 25 deg cell with its chute run")
print(f"{len(rows)} cells; the table and the report follow the stored runs")
