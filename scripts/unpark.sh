#!/usr/bin/env bash
# Unpark a run parked by scripts/park.sh into its work directory, if that has no checkpoint:
#   bash scripts/unpark.sh KIND NAME RUN_DIR
# The parked executables' REVISION lines are appended to RUN_DIR/REVISION.earlier, which the
# run scripts' PROVENANCE.md lists. Nothing to unpark is not an error.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
kind=$1 name=$2 dir=$3
archive=$root/cases/in_progress/$kind/$name.tar.xz
[ -f "$archive" ] || exit 0
if [ -f "$dir/checkpoint.bin" ] || [ -f "$dir/dem/checkpoint.bin" ]; then exit 0; fi
mkdir -p "$dir"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
xz -dc "$archive" | tar -C "$tmp" -xf -
tar -C "$dir" -xf "$tmp/run.tar"
cat "$tmp/REVISION" >>"$dir/REVISION.earlier"
echo "[$name] unparked from cases/in_progress/$kind/$name.tar.xz"
