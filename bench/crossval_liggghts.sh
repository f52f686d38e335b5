#!/usr/bin/env bash
# Cross-validation of basalt's DEM against LIGGGHTS on the same scene:
#   bench/crossval_liggghts.sh BUILD_DIR CASE.toml BASALT_RUN_DIR OUT_DIR [NP]
# exports the case as a LIGGGHTS deck, runs it for the same simulated time as the basalt run
# (t_steady + average_time after the tilt), imports the frames of basalt's averaging window and
# compares the profiles row by row (z-scores of u, phi, T with both standard errors).
set -euo pipefail
build=$1 case=$2 ref=$3 out=$4 np=${5:-2}
basalt=$build/basalt
command -v liggghts >/dev/null || { echo "liggghts not installed (scripts/setup.sh --peers)"; exit 1; }
mkdir -p "$out"
"$basalt" export "$case" --engine liggghts --out "$out/deck" >/dev/null
# Window from the basalt run: flow time after the tilt until steady, then the averaging time.
read -r t_start t_steady t_avg dt < <(/usr/bin/python3 - "$ref/run.json" "$case" <<'PY'
import json, sys, re
r = json.load(open(sys.argv[1]))
dt = float(re.search(r"^dt\s*=\s*([0-9.eE+-]+)", open(sys.argv[2]).read(), re.M).group(1))
print(r["t_flow_start"], r["t_steady"], r["t_average"], dt)
PY
)
steps=$(/usr/bin/python3 -c "print(round(($t_steady - $t_start + $t_avg) / $dt))")
first=$(/usr/bin/python3 -c "print(round(($t_steady - $t_start) / $dt))")
sed -i 's/^dump contacts/#dump contacts/' "$out/deck/in.basalt"   # u, phi, T need no contacts
( cd "$out/deck" && mpirun --allow-run-as-root -np "$np" liggghts -in in.basalt -var run_steps "$steps" > liggghts.out )
# LIGGGHTS counts steps from the start of the deck; the flow starts after the settle.
flow0=$(grep -E "^ITEM: TIMESTEP" -A1 "$out/deck/atoms.dump" | sed -n 2p)
"$basalt" import "$out/deck/atoms.dump" --flow-types 1 --base-types 2 --theta "$(grep -E '^theta_deg' "$case" | sed 's/.*= *//; s/ .*//')" \
  --first-step $((flow0 + first)) --name liggghts --out "$out/liggghts" --no-plot
/usr/bin/python3 "$(dirname "$0")/crossval_compare.py" "$ref/profile.csv" "$out/liggghts/profile.csv"
