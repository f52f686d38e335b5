#!/usr/bin/env bash
# One command: install what is missing, build, run the whole test suite under ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"
cd "${BASALT_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j "$(nproc)" "$@"
