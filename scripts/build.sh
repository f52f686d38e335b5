#!/usr/bin/env bash
# Configure and build basalt (Release) into build/. Extra arguments go to cmake --build.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BASALT_BUILD_DIR:-$root/build}
jobs=${BASALT_JOBS:-$(nproc)}
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=${BASALT_BUILD_TYPE:-Release} >/dev/null
cmake --build "$build" -j "$jobs" "$@"
