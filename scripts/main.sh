#!/usr/bin/env bash
# One command: install what is missing, build, and run the main job on the default case.
# Output goes to out/default (or the directory given as the first argument).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/default}
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh" --target basalt
"${BASALT_BUILD_DIR:-$root/build}/coupling/basalt" solve "$root/cases/default.toml" --model local --out "$out"
echo "main job written to $out"
