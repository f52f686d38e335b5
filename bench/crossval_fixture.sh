#!/usr/bin/env bash
# Generates the LIGGGHTS cross-validation fixture of tests/data/crossval/:
#   bench/crossval_fixture.sh BUILD_DIR WORK_DIR [LIGGGHTS_SECONDS] [BASALT_SECONDS] [INSTALL]
# 1. basalt: fill and 20 s of flow of tests/data/crossval/scene.toml (basalt_dem_steps prepare):
#    state.bin (basalt checkpoint) and the same particles as a LIGGGHTS data file + deck;
# 2. LIGGGHTS 3.8 (one process) continues that state for LIGGGHTS_SECONDS (default 150) with a
#    dump every 0.01 s; `basalt import` of the first 20 s (the frames at steps 1000 ... 2000000,
#    the samples the CI test takes in basalt) gives the fixture's profile.csv and summary.json,
#    an import of the whole record (L/import_record/) the long-run comparison;
# 3. per-sample series of both codes (basalt_cg_series: LIGGGHTS's dump, and basalt continuing
#    the same state for BASALT_SECONDS, default 150) and the standard deviation of the mean over
#    the test's window (2000 samples = 20 s) from each (bench/crossval_window_stats.py);
# 4. with INSTALL = 1, copies the small files into tests/data/crossval/.
# Needs liggghts on PATH and /usr/bin/python3 with numpy. Single-threaded throughout.
set -euo pipefail
build=$1 work=$2 tl=${3:-150} tb=${4:-150} install=${5:-0}
src=$(cd "$(dirname "$0")/.." && pwd)
scene=$src/tests/data/crossval/scene.toml
window=2000  # samples of the CI test's window (20 s at 0.01 s)
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=PASSIVE
command -v liggghts >/dev/null || { echo "liggghts not installed (scripts/setup.sh --peers)"; exit 1; }
mkdir -p "$work/S" "$work/L" "$work/B"
"$build/bench/basalt_dem_steps" prepare "$scene" --out "$work/S" --develop 20
# LIGGGHTS: the exported deck reading state.data; a dump every 1000 steps in place of the
# deck's untimed warm-up run.
cp "$work/S/state.data" "$work/L/"
sed 's|^run 50   # warm-up.*|dump d1 all custom 1000 atoms.dump id type x y z vx vy vz radius mass|' \
  "$work/S/in.liggghts" > "$work/L/in.liggghts"
steps=$(/usr/bin/python3 -c "print(round($tl / 1e-5))")
( cd "$work/L" && liggghts -in in.liggghts -var run_steps "$steps" > liggghts.out )
last=$((window * 1000))
"$build/basalt" import "$work/L/atoms.dump" --flow-types 1 --base-types 2 --theta 25 --R-a 0.25 \
  --first-step 1000 --last-step $last --name crossval_small_liggghts --out "$work/L/import" --no-plot
"$build/basalt" import "$work/L/atoms.dump" --flow-types 1 --base-types 2 --theta 25 --R-a 0.25 \
  --first-step 1000 --name crossval_small_liggghts_record --out "$work/L/import_record" --no-plot
"$build/bench/basalt_cg_series" dump "$work/L/atoms.dump" --first-step 1000 --out "$work/L/series.csv" --rows 10
"$build/bench/basalt_cg_series" state "$scene" --state "$work/S/state.bin" --time "$tb" \
  --out "$work/B/series.csv" --rows 10
{
  echo "{"
  /usr/bin/python3 "$src/bench/crossval_window_stats.py" "$work/L/series.csv" --window $window --prefix liggghts
  /usr/bin/python3 "$src/bench/crossval_window_stats.py" "$work/B/series.csv" --window $window --prefix basalt
  echo "  \"sample_interval_s\": 0.01"
  echo "}"
} > "$work/window_stats.json"
if [ "$install" = 1 ]; then
  dst=$src/tests/data/crossval
  cp "$work/S/state.bin" "$dst/state.bin"
  cp "$work/S/prepare.json" "$dst/prepare.json"
  cp "$work/L/import/profile.csv" "$dst/liggghts_profile.csv"
  cp "$work/L/import/summary.json" "$dst/liggghts_summary.json"
  cp "$work/window_stats.json" "$dst/window_stats.json"
fi
echo "fixture in $work (window_stats.json, L/import/, S/state.bin)"
