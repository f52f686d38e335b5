#!/usr/bin/env bash
# `basalt export` end to end: export_test.sh BASALT SOURCE_DIR
# Exports the default case as a LIGGGHTS deck (and a LAMMPS deck), checks the files, runs the
# LIGGGHTS deck with the Debian `liggghts` for a few hundred steps when it is on PATH (skipped
# with a message otherwise) and checks that `basalt import` reads its dump (exit 0, profile.csv).
# When `lmp` (Debian `lammps`) is on PATH the LAMMPS deck is run and imported the same way.
set -u
basalt=$1 src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL(export): $*" >&2; exit 1; }

# short runs: a few hundred steps of settling and of flow, a dump every 100 steps
short=(-var settle_min 200 -var settle_max_chunks 1 -var settle_chunk 100 -var run_steps 300
       -var dump_every 100)

for engine in liggghts lammps; do
  d=$work/$engine
  "$basalt" export "$src/cases/default.toml" --engine "$engine" --out "$d" >"$work/$engine.out" 2>&1 ||
    fail "$engine: export exit $?: $(cat "$work/$engine.out")"
  for f in in.basalt base.data README.md; do
    [[ -s $d/$f ]] || fail "$engine: $f missing or empty"
  done
  grep -q "^timestep 1e-05$" "$d/in.basalt" || fail "$engine: no 'timestep 1e-05'"
  grep -q "^fix grav flow gravity 9.81 vector 0.42261826174069" "$d/in.basalt" ||
    fail "$engine: no tilted gravity for 25 deg"
  n_base=$(awk '$2 == "atoms" {print $1; exit}' "$d/base.data")
  [[ $n_base -gt 100 ]] || fail "$engine: base.data has '$n_base' atoms"
done
"$basalt" export "$src/cases/default.toml" --engine mercury --out "$work/bad" 2>/dev/null &&
  fail "an unknown engine was accepted"

run_and_import() {  # ENGINE BINARY
  local engine=$1 bin=$2 d=$work/$1
  (cd "$d" && OMP_NUM_THREADS=1 timeout 600 "$bin" -in in.basalt "${short[@]}" -log log.txt \
     >run.out 2>&1) || fail "$engine run exit $?: $(tail -5 "$d/run.out")"
  grep -q "basalt-deck: done" "$d/run.out" || fail "$engine: the deck did not finish"
  [[ -s $d/atoms.dump ]] || fail "$engine: no atoms.dump"
  frames=$(grep -c "ITEM: TIMESTEP" "$d/atoms.dump")
  [[ $frames -ge 3 ]] || fail "$engine: only $frames dump frames"
  "$basalt" import "$d/atoms.dump" --flow-types 1 --base-types 2 --theta 25 --no-plot \
    --out "$d/profiles" >"$d/import.out" 2>&1 || fail "$engine: import exit $?: $(cat "$d/import.out")"
  [[ -s $d/profiles/profile.csv ]] || fail "$engine: import wrote no profile.csv"
  grep -q "^z_over_d,phi" "$d/profiles/profile.csv" || fail "$engine: profile.csv has no header"
  if [[ $engine == liggghts ]]; then
    # LIGGGHTS names the contact columns c_pc[k]; give them the names `basalt import` expects
    # (README.md of the deck: #1 id1, #2 id2, #4-#6 force on id1)
    sed 's/^ITEM: ENTRIES .*/ITEM: ENTRIES id1 id2 periodic fx fy fz/' "$d/contacts.dump" >"$d/contacts_named.dump"
  else
    # LAMMPS 2021 writes Fn, Ft and the branch separately: the deck's converter sums them
    /usr/bin/python3 "$d/contacts_to_basalt.py" "$d/contacts.dump" "$d/contacts_named.dump" ||
      fail "$engine: contacts_to_basalt.py exit $?"
  fi
  "$basalt" import "$d/atoms.dump" --contacts "$d/contacts_named.dump" --flow-types 1 --base-types 2 \
    --theta 25 --no-plot --out "$d/profiles_c" >"$d/import_c.out" 2>&1 ||
    fail "$engine: import with contacts exit $?: $(cat "$d/import_c.out")"
  [[ -s $d/profiles_c/profile.csv ]] || fail "$engine: import with contacts wrote no profile.csv"
  if [[ $engine == liggghts ]]; then
    # the same contacts by position, without renaming: the profiles must be identical
    "$basalt" import "$d/atoms.dump" --contacts "$d/contacts.dump" --contact-columns '#1,#2,#4,#5,#6' \
      --flow-types 1 --base-types 2 --theta 25 --no-plot --out "$d/profiles_p" >"$d/import_p.out" 2>&1 ||
      fail "$engine: import --contact-columns exit $?: $(cat "$d/import_p.out")"
    cmp -s <(grep -v '^#' "$d/profiles_c/profile.csv") <(grep -v '^#' "$d/profiles_p/profile.csv") ||
      fail "$engine: --contact-columns by position gives another profile than the renamed columns"
    "$basalt" import "$d/atoms.dump" --contacts "$d/contacts.dump" --contact-columns '#1,#2,#4' \
      --no-plot --out "$d/profiles_bad" >"$d/import_bad.out" 2>&1 &&
      fail "$engine: three --contact-columns entries were accepted"
    grep -q "3 entries; expected five" "$d/import_bad.out" ||
      fail "$engine: bad --contact-columns message: $(cat "$d/import_bad.out")"
  fi
  echo "$engine: ran ${short[*]}, $frames frames imported"
}

ran=0
if command -v liggghts >/dev/null 2>&1; then
  run_and_import liggghts liggghts
  ran=$((ran + 1))
else
  echo "skipped: liggghts not installed"
fi
if command -v lmp >/dev/null 2>&1; then
  run_and_import lammps lmp
  ran=$((ran + 1))
else
  echo "skipped: lammps (lmp) not installed"
fi
# The decks were written and checked above; without a peer to run them the test's point is not
# reached, which ctest reports as skipped (SKIP_RETURN_CODE 77), not as passed.
[[ $ran -gt 0 ]] || exit 77
exit 0
