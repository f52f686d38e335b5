#!/usr/bin/env bash
# basalt vs LIGGGHTS 3.8 and LAMMPS on the paper's scene: the same developed
# state (written by basalt as a LAMMPS data file), the same number of steps, one thread, runs
# alternated. Reports CPU seconds of the stepping loop (robust on a shared machine): basalt's own
# timer; for the peers, user time of a STEPS run minus that of a 0-step run of the same deck.
#   bench/dem_compare.sh BUILD_DIR [H=20] [STEPS=2000] [REPEATS=3] [STATE=(fill anew)]
# Needs BUILD_DIR/.../basalt_dem_scene_bench, `liggghts` and `lmp` on PATH (Debian packages
# liggghts, lammps); a missing peer is skipped.
set -euo pipefail
build=${1:?build dir}; H=${2:-20}; steps=${3:-2000}; repeats=${4:-3}; state=${5:-}
here=$(cd "$(dirname "$0")" && pwd)
exe=$(realpath "$(find "$build" -name basalt_dem_scene_bench -type f -perm -u+x | head -1)")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [[ -z "$state" ]]; then
  state="$work/state_H$H"
  "$exe" --H "$H" --steps 10 --threads 1 --develop 0.5 --state "$state" > /dev/null
fi
cd "$work"
"$exe" --H "$H" --state "$state" --lammps-data peer.data
export OMP_NUM_THREADS=1
peer_cpu() {  # $1 = binary, $2 = deck
  local a b
  a=$( { /usr/bin/time -f "%U" "$1" -in "$2" -var DATA peer.data -var STEPS "$steps" -log none > /dev/null; } 2>&1 | tail -1)
  b=$( { /usr/bin/time -f "%U" "$1" -in "$2" -var DATA peer.data -var STEPS 0 -log none > /dev/null; } 2>&1 | tail -1)
  echo "$a - $b" | bc -l
}
for r in $(seq 1 "$repeats"); do
  line="run $r:"
  if command -v liggghts > /dev/null; then line="$line LIGGGHTS $(peer_cpu liggghts "$here/dem_liggghts.in") s;"; fi
  if command -v lmp > /dev/null; then line="$line LAMMPS $(peer_cpu lmp "$here/dem_lammps.in") s;"; fi
  out=$("$exe" --H "$H" --state "$state" --steps "$steps" --threads 1)
  on=$(echo "$out" | grep -A1 "energy 1" | grep "cpu time" | awk '{print $3}')
  off=$(echo "$out" | grep -A1 "energy 0" | grep "cpu time" | awk '{print $3}')
  echo "$line basalt $on s (energy ledger on), $off s (off); load $(cut -d' ' -f1 /proc/loadavg)"
done
