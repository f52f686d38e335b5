#!/usr/bin/env bash
# A DEM scene along the slope (cases/slope/*.toml: the finite release, the roughness-step chute;
# docs/dem-protocols.md "Scenes along the slope"), run resumably and stored with its provenance:
#
#   bash scripts/slope_run.sh [--work DIR] CASE.toml     # default DIR: out/slope
#
# The run works in DIR/<name> with a private copy of the executable (DIR/bin-<name>/basalt, so
# that rebuilding build/ does not change the code of a run in progress) and checkpoints there;
# stopped (SIGTERM, end of a working stretch), the same command resumes it. A finished run's
# outputs (fields.csv, fields_mean.csv or front.csv, series.csv, run.json; no checkpoint) are
# copied with the case and a provenance file into cases/reference/<name>/, its DEM output in
# cases/reference/<name>/dem/. A scene stored already is skipped; a run parked in the repository
# by scripts/park.sh is unpacked first (scripts/unpark.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=$root/out/slope
case_file=
while [ $# -gt 0 ]; do
  case "$1" in
    --work) work=$2; shift 2 ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
    *) case_file=$1; shift ;;
  esac
done
[ -n "$case_file" ] || { echo "usage: slope_run.sh [--work DIR] CASE.toml" >&2; exit 2; }
name=$(basename "$case_file" .toml)
dest=$root/cases/reference/slope_$name
dir=$work/$name
if [ -f "$dest/PROVENANCE.md" ]; then echo "[$name] stored already, skipped"; exit 0; fi
bindir=$work/bin-$name
mkdir -p "$bindir" "$dir"
bash "$root/scripts/unpark.sh" slope "$name" "$dir"
if [ ! -x "$bindir/basalt" ]; then
  cp "${BASALT_BUILD_DIR:-$root/build}/basalt" "$bindir/basalt.tmp" && mv "$bindir/basalt.tmp" "$bindir/basalt"
  rm -rf "$bindir/scripts" && cp -r "${BASALT_BUILD_DIR:-$root/build}/scripts" "$bindir/scripts"  # its plots
  echo "from $(date -u +%FT%TZ): $("$bindir/basalt" --version | sed 's/^basalt //')" >>"$bindir/REVISION"
fi
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
echo "== $(date -u +%FT%TZ) $(tail -1 "$bindir/REVISION")" >>"$dir/log.txt"
rc=0
nice -n 5 "$bindir/basalt" run "$case_file" --out "$dir" --resume --quiet >>"$dir/log.txt" 2>&1 || rc=$?
if [ $rc -ne 0 ]; then echo "[$name] basalt run exited $rc (see $dir/log.txt)"; exit $rc; fi
mkdir -p "$dest.tmp/dem"
for f in fields.csv fields_mean.csv fields_stress_mean.csv front.csv series.csv run.json profile.csv summary.json; do
  [ -f "$dir/$f" ] && cp "$dir/$f" "$dest.tmp/dem/"
done
# fields_stress.csv (the momentum balance's terms at every row) is kept for a release, whose result
# it is; a steady chute's result is its mean over the steady window, fields_stress_mean.csv
[ -f "$dir/fields_stress.csv" ] && [ -f "$dir/front.csv" ] && cp "$dir/fields_stress.csv" "$dest.tmp/dem/"
cp "$case_file" "$dest.tmp/case.toml"
{
  echo "# slope_$name"
  echo
  echo "- case: $case_file (copied here as case.toml)"
  echo "- command: basalt run $case_file --out DIR --resume (scripts/slope_run.sh)"
  echo "- code: the git trees the executable was built from, one line per binary:"
  [ -f "$dir/REVISION.earlier" ] && sed 's/^/  - earlier stretch: /' "$dir/REVISION.earlier"
  sed 's/^/  - /' "$bindir/REVISION"
  echo "- seed: $(sed -n 's/^seed *= *\([0-9]*\).*/\1/p' "$case_file"), threads: 1"
  echo "- machine: $(nproc) cores, $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)"
  echo "- finished: $(date -u +%FT%TZ)"
  echo "- DEM wall time (s, this process; a resumed run counts only its last stretch):" \
    "$(sed -n 's/.*"wall_time_s": *\([0-9.e+-]*\).*/\1/p' "$dir/run.json" | head -1)"
} >"$dest.tmp/PROVENANCE.md"
rm -rf "$dest" && mv "$dest.tmp" "$dest"
rm -f "$root/cases/in_progress/slope/$name.tar.xz"
echo "[$name] stored in cases/reference/slope_$name $(date -u +%FT%TZ)"
