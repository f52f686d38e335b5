#!/usr/bin/env bash
# Store a finished `basalt compare` run in the repository with its provenance:
#   bash scripts/store_run.sh CASE.toml RUN_DIR REVISION_FILE [BIN_DIR]
# CASE.toml is cases/<kind>/<name>.toml (kind: validation, sensitivity, ...); RUN_DIR the
# --out directory of `basalt compare CASE.toml --out RUN_DIR --resume`; REVISION_FILE the lines
# naming the executables that ran it (one per binary, as scripts/campaign.sh writes them);
# BIN_DIR the folder of the executable that ran it last (default: REVISION_FILE's folder).
# The outputs (profiles, summaries, series, error tables, figures; no checkpoints, no particle
# data) go to cases/reference/<kind>/<name>/ with PROVENANCE.md (code, case, seed, machine,
# wall time); the run's parked archive, if any, is removed. The copy is made beside the
# destination and moved into place, so a stored directory is whole or absent.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
case=$1 dir=$2 revision=$3 bindir=${4:-$(dirname "$3")}
name=$(basename "$case" .toml)
kind=$(basename "$(dirname "$case")")
dest=$root/cases/reference/$kind/$name
[ -f "$dir/errors.csv" ] || { echo "store_run.sh: $dir has no errors.csv (not a finished basalt compare run)" >&2; exit 1; }
mkdir -p "$dest.tmp"
cp "$dir"/errors.csv "$dir"/errors.md "$dir"/compare.png "$dest.tmp"/ 2>/dev/null || true
for m in dem local local_basal column nonlocal; do
  [ -d "$dir/$m" ] || continue
  mkdir -p "$dest.tmp/$m"
  for f in profile.csv summary.json series.csv run.json profile.png; do
    [ -f "$dir/$m/$f" ] && cp "$dir/$m/$f" "$dest.tmp/$m/"
  done
done
# the copy stands two folders deeper: a path in it (dem.start_profile, dem.start_state) is rewritten to name the
# same file from there
python3 - "$case" "$dest.tmp/case.toml" "$dest" <<'PY'
import os, re, sys
src, out, dest = sys.argv[1:4]
base = os.path.dirname(os.path.abspath(src))
def moved(m):
    p = m.group(2)
    if os.path.isabs(p):
        return m.group(0)
    return m.group(1) + os.path.relpath(os.path.normpath(os.path.join(base, p)), dest) + m.group(3)
text = re.sub(r'^((?:start_profile|start_state)\s*=\s*")([^"]+)(")', moved, open(src).read(), flags=re.M)
open(out, "w").write(text)
PY
{
  echo "# $name"
  echo
  echo "- case: cases/$kind/$name.toml (copied here as case.toml)"
  echo "- command: basalt compare cases/$kind/$name.toml --out DIR --resume"
  echo "- code: the git trees the executable was built from, one line per binary:"
  [ -f "$dir/REVISION.earlier" ] && sed 's/^/  - earlier stretch: /' "$dir/REVISION.earlier"
  sed 's/^/  - /' "$revision"
  echo "- seed: $(sed -n 's/^seed *= *\([0-9]*\).*/\1/p' "$case"), threads: $(sed -n 's/^threads *= *\([0-9]*\).*/\1/p' "$case")"
  echo "- machine: $(nproc) cores, $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)"
  echo "- finished: $(date -u +%FT%TZ)"
  echo "- DEM wall time (s, this process; a resumed run counts only its last stretch):" \
    "$(sed -n 's/.*"wall_time_s": *\([0-9.e+-]*\).*/\1/p' "$dir/dem/run.json" | head -1)"
} >"$dest.tmp/PROVENANCE.md"
rm -rf "$dest" && mv "$dest.tmp" "$dest"
rm -f "$root/cases/in_progress/$kind/$name.tar.xz"
# the comparison again from the stored copy by the binary that ran it, so that the outputs name
# the DEM run by its path in the checkout
bash "$root/scripts/recompare.sh" "$bindir" "cases/reference/$kind/$name" >/dev/null
echo "[$name] stored in cases/reference/$kind/$name $(date -u +%FT%TZ)"
