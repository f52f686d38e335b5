#!/usr/bin/env bash
# h_stop cross-check (docs/dem-protocols.md, "h_stop against the paper's master curve"):
# the same slope drop in basalt and in LIGGGHTS.
#   bench/slope_hold_liggghts.sh BUILD_DIR CASE.toml THETA T1 T2 OUT_DIR
# Both engines fill the case's scene, flow T1 s at the case's slope, then T2 s at THETA (deg).
# LIGGGHTS runs the deck of `basalt export` (same contact law, parameters, base and fill rule,
# its own random insertion), patched for the slope drop; basalt runs bench/slope_hold.cpp. Then
# scripts/basal_order.py reports the mass flux, the layering and the hexatic order of the last
# half of the second phase for each engine (OUT/{basalt,liggghts}_order.txt).
set -euo pipefail
build=$1 case=$2 theta=$3 t1=$4 t2=$5 out=$6
command -v liggghts >/dev/null || { echo "liggghts not installed (scripts/setup.sh --peers)"; exit 1; }
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
"$build/basalt" export "$case" --engine liggghts --out "$out/deck" >/dev/null
dt=$(sed -n 's/^dt *= *\([0-9.eE+-]*\).*/\1/p' "$case")
d=$(sed -n 's/^d *= *\([0-9.eE+-]*\).*/\1/p' "$case")
/usr/bin/python3 - "$out/deck/in.basalt" "$theta" "$t1" "$t2" "$dt" <<'PY'
import math, sys
path, theta, t1, t2, dt = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
s = open(path).read()
th = math.radians(theta)
drop = (f"run {round(t1 / dt)}\n"
        f"unfix grav\nfix grav flow gravity 9.81 vector {math.sin(th):.15f} 0.0 {-math.cos(th):.15f}\n"
        f"print \"basalt-deck: slope now {theta} deg\"\n"
        f"run {round(t2 / dt)}\n")
assert "run ${run_steps}\n" in s and "\ndump contacts" in s
s = s.replace("run ${run_steps}\n", drop).replace("\ndump contacts", "\n#dump contacts")
open(path.replace("in.basalt", "in.slope_hold"), "w").write(s)
PY
every=$(/usr/bin/python3 -c "print(round(0.5 / $dt))")
frames=$(/usr/bin/python3 -c "print(max(1, round($t2 / 0.5 / 2)))")
( cd "$out/deck" && OMP_NUM_THREADS=1 liggghts -in in.slope_hold -var dump_every "$every" > liggghts.out )
OMP_NUM_THREADS=1 "$build/bench/basalt_slope_hold" "$case" --theta "$theta" --t1 "$t1" --t2 "$t2" --out "$out/basalt"
/usr/bin/python3 "$here/../scripts/basal_order.py" "$out/basalt/particles.dump" --d "$d" --last "$frames" > "$out/basalt_order.txt"
/usr/bin/python3 "$here/../scripts/basal_order.py" "$out/deck/atoms.dump" --d "$d" --last "$frames" > "$out/liggghts_order.txt"
for e in basalt liggghts; do echo "== $e"; grep -v '^n ' "$out/${e}_order.txt"; done
