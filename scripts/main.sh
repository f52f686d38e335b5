#!/usr/bin/env bash
# One command: install what is missing, build, and run the main job on the default case: the DEM
# and every continuum model side by side (`basalt compare`). Output goes to out/default (or the
# directory given as the first argument); a progress line shows the DEM's simulated time and ETA.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/default}
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh" --target basalt
# Threads that wait passively at barriers: on a shared machine spinning threads slow the DEM
# down many times (docs/performance.md).
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
"${BASALT_BUILD_DIR:-$root/build}/basalt" compare "$root/cases/default.toml" --out "$out"
echo "main job written to $out (errors.md, compare.png, dem/, local/, local_basal/, column/, nonlocal/)"
