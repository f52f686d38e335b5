#!/usr/bin/env bash
# A build with AddressSanitizer and UndefinedBehaviorSanitizer (build-sanitize/, Debug + -O1) and
# the unit, fuzz and CLI tests run under it. Any report fails the run (halt_on_error); the
# DEM's long validation tests and the peer and Python tests are left out (slow or outside the
# sanitized code). docs/contributing.md says when to run it.
#
#   bash scripts/sanitize.sh [ctest -R regex]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BASALT_SANITIZE_DIR:-$root/build-sanitize}
jobs=${BASALT_JOBS:-$(nproc)}
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Debug -DBASALT_BUILD_BENCH=OFF -DBASALT_BUILD_PYTHON=OFF \
  -DCMAKE_CXX_FLAGS="-O1 $flags" -DCMAKE_C_FLAGS="-O1 $flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build "$build" -j "$jobs"
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
regex=${1:-.}
# Excluded: the scipy cross-checks (Python, not sanitized code), peers, the few long DEM runs,
# and the kill -9 test, whose kills 10-150 ms after each start leave a sanitized run (10x
# slower) no time to get past its fill.
ctest --test-dir "$build" -j "$jobs" -R "$regex" \
  -E "Scipy|liggghts|LIGGGHTS|crossval|python|ChuteMomentum|LongRun|kill9" --output-on-failure
