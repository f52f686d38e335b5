#!/usr/bin/env bash
# Park the unfinished DEM runs of scripts/campaign.sh and scripts/slope_run.sh in the
# repository, so that a run longer than one working stretch survives a fresh checkout (out/ is
# not part of one):
#
#   bash scripts/park.sh            # every stopped, unfinished run under out/
#
# A run whose result is stored in cases/reference/ is finished and not parked. A run is parked as
# cases/in_progress/<kind>/<name>.tar.xz: its work directory (checkpoint,
# series, fields, log; not the lock, snapshots or temporaries) and the REVISION lines of the
# executables that ran it. Stop the runs first (SIGTERM: they checkpoint); a run whose lock is
# held by a live process is refused. The run scripts unpark a run whose work directory has no
# checkpoint, and delete its archive once the run is stored in cases/reference/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
parked=0 running=0
park_one() {  # KIND NAME RUN_DIR REVISION_FILE
  local kind=$1 name=$2 dir=$3 revision=$4 lock dest tmp stored
  stored=cases/reference/$kind/$name/PROVENANCE.md
  [ "$kind" = slope ] && stored=cases/reference/slope_$name/PROVENANCE.md
  if [ -f "$stored" ]; then echo "$dir: stored already (${stored%/PROVENANCE.md}), not parked"; return 0; fi
  lock=$dir/.basalt.lock
  [ -f "$dir/dem/.basalt.lock" ] && lock=$dir/dem/.basalt.lock
  if [ -f "$lock" ] && kill -0 "$(cat "$lock")" 2>/dev/null; then
    echo "park.sh: $dir is still running (pid $(cat "$lock")); stop it first (SIGTERM)" >&2
    running=$((running + 1))
    return 0
  fi
  if [ ! -f "$revision" ]; then  # e.g. a warm-start benchmark's run dir: not a campaign run
    echo "$dir: no $revision (not a run of campaign.sh or slope_run.sh), not parked"
    return 0
  fi
  dest=cases/in_progress/$kind/$name.tar.xz
  mkdir -p "$(dirname "$dest")"
  tmp=$(mktemp -d)
  cp "$revision" "$tmp/REVISION"
  tar -C "$dir" --exclude=.basalt.lock --exclude=snapshots --exclude='*.tmp*' -cf "$tmp/run.tar" .
  tar -C "$tmp" -cf - REVISION run.tar | xz -T1 -6 >"$dest.tmp"
  mv "$dest.tmp" "$dest"
  rm -rf "$tmp"
  echo "parked $dir -> $dest ($(du -h "$dest" | cut -f1))"
  parked=$((parked + 1))
}
shopt -s nullglob
for ck in out/*/*/dem/checkpoint.bin; do  # campaign.sh: WORK/<case>/dem/
  dir=${ck%/dem/checkpoint.bin}
  name=$(basename "$dir")
  kind=validation  # the folder of its case file: validation, sensitivity, ...
  for k in cases/*/; do [ -f "$k$name.toml" ] && kind=$(basename "$k"); done
  revision=$dir/REVISION  # the binaries that ran this case (campaign.sh); older runs: the campaign's
  [ -f "$revision" ] || revision=$(dirname "$dir")/bin/REVISION
  park_one "$kind" "$name" "$dir" "$revision"
done
for ck in out/*/*/checkpoint.bin; do  # slope_run.sh: WORK/<name>/
  dir=${ck%/checkpoint.bin}
  name=$(basename "$dir")
  park_one slope "$name" "$dir" "$(dirname "$dir")/bin-$name/REVISION"
done
echo "$parked run(s) parked; commit cases/in_progress/"
[ "$running" -eq 0 ] || { echo "park.sh: $running run(s) still running, not parked" >&2; exit 1; }
