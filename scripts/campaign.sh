#!/usr/bin/env bash
# The validation campaign (docs/validation-campaign.md): `basalt compare` on every case in
# cases/validation/ (or the cases named, e.g. cases/sensitivity/*.toml), run by WORKERS
# processes at once (one DEM thread each, as the cases ask).
# Each DEM run works in WORK/<case>/dem and checkpoints there every simulated second, so a
# campaign that is stopped (end of a working stretch, SIGTERM) is started again with the same
# command and every run resumes where it stopped; a case whose reference is already stored is
# skipped. A finished case's outputs (profiles, summaries, series, error tables, figures; no
# checkpoints, no particle data) are copied into cases/reference/<kind>/<case>/ (kind: the
# case file's folder) with a provenance file by scripts/store_run.sh. A run parked in the
# repository by scripts/park.sh is unpacked first (scripts/unpark.sh).
#
#   bash scripts/campaign.sh [--workers N] [--work DIR] [CASE.toml ...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
workers=2
work=${BASALT_CAMPAIGN_DIR:-$root/out/campaign}
cases=()
while [ $# -gt 0 ]; do
  case "$1" in
    --workers) workers=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
    *) cases+=("$1"); shift ;;
  esac
done
[ ${#cases[@]} -gt 0 ] || cases=("$root"/cases/validation/*.toml)
mkdir -p "$work/bin"
# A private copy of the executable: rebuilding build/ while the campaign runs must not change
# the code in the middle of a run.
bin=$work/bin/basalt
if [ ! -x "$bin" ] || [ "${BASALT_CAMPAIGN_REFRESH:-0}" = 1 ]; then
  cp "${BASALT_BUILD_DIR:-$root/build}/basalt" "$bin.tmp" && mv "$bin.tmp" "$bin"
  rm -rf "$work/bin/scripts" && cp -r "${BASALT_BUILD_DIR:-$root/build}/scripts" "$work/bin/scripts"  # its plots
  # REVISION keeps one line per binary: which code ran which stretch of a resumed case
  # (the binary's own version, stamped at build time; the checkout may have moved on since)
  rev=$("$bin" --version 2>/dev/null) && rev=${rev#basalt } || rev=unknown
  echo "from $(date -u +%FT%TZ): $rev" >>"$work/bin/REVISION"
fi
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}

run_one() {
  local case=$1 name kind dest dir
  name=$(basename "$case" .toml)
  kind=$(basename "$(dirname "$case")")  # validation, sensitivity, ...
  dest=$root/cases/reference/$kind/$name
  dir=$work/$name
  if [ -f "$dest/PROVENANCE.md" ]; then echo "[$name] stored already, skipped"; return 0; fi
  [ -f "$work/STOP" ] && return 0  # the campaign is being stopped: start nothing new
  mkdir -p "$dir"
  bash "$root/scripts/unpark.sh" "$kind" "$name" "$dir"
  echo "[$name] started $(date -u +%FT%TZ)"
  local rc=0
  local current
  current=$(tail -1 "$work/bin/REVISION")
  echo "== $(date -u +%FT%TZ) $current" >>"$dir/log.txt"
  # the binaries that ran this case, one line each: the campaign's REVISION lists every binary
  # it ever had, most of which never touched this case
  [ "$(tail -1 "$dir/REVISION" 2>/dev/null)" = "$current" ] || echo "$current" >>"$dir/REVISION"
  nice -n 5 "$bin" compare "$case" --out "$dir" --resume --quiet >>"$dir/log.txt" 2>&1 || rc=$?
  [ -f "$work/STOP" ] && { echo "[$name] stopped, resumes on the next start"; return 0; }
  if [ $rc -ne 0 ]; then echo "[$name] basalt compare exited $rc (see $dir/log.txt)"; return 0; fi
  bash "$root/scripts/store_run.sh" "$case" "$dir" "$dir/REVISION" "$work/bin"
}
export -f run_one
export root work bin
# Stopping the campaign (SIGTERM or Ctrl-C to this script) stops every run with a checkpoint
# and starts no further case.
rm -f "$work/STOP"
trap 'touch "$work/STOP"; pkill -TERM -f "$bin compare" || true' TERM INT
printf '%s\n' "${cases[@]}" | xargs -P "$workers" -I{} bash -c 'run_one "$@"' _ {} &
wait $! || true
wait || true
