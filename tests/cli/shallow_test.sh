#!/usr/bin/env bash
# End-to-end tests of `basalt shallow`: shallow_test.sh BASALT SOURCE_DIR TEST_NAME
set -u
basalt=$1 src=$2 name=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL($name): $*" >&2; exit 1; }

case $name in
shallow_writes_fields_front_and_summary)
  "$basalt" shallow "$src/cases/shallow/finite_release.toml" --out "$work/o" --no-plot >/dev/null || fail "exit $?"
  for f in fields.csv front.csv summary.json; do [[ -s $work/o/$f ]] || fail "no $f"; done
  [[ ! -e $work/o/spacetime.png ]] || fail "--no-plot wrote a figure"
  grep -q '^t,x_over_d,h_over_d,u_mean,flux$' "$work/o/fields.csv" || fail "fields header"
  grep -q '^t,x_front_over_d,x_rear_over_d$' "$work/o/front.csv" || fail "front header"
  ! grep -qi 'nan\|inf' "$work/o/fields.csv" || fail "NaN or inf in fields.csv"
  # a closed scene: the mass at the end is the mass at the start, to round-off
  /usr/bin/python3 - "$work/o/summary.json" <<'PY' || fail "summary: $(cat "$work/o/summary.json")"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["model"] == "shallow" and s["steps"] > 0 and s["has_front"] is True
assert abs(s["mass_end"] - s["mass_start"]) <= 1e-12 * s["mass_start"], s
assert abs(s["mass_balance_error"]) <= 1e-12, s
PY
  ;;
shallow_spacetime_figure)
  /usr/bin/python3 -c "import matplotlib, numpy" 2>/dev/null || { echo "skipped: no matplotlib"; exit 77; }
  "$basalt" shallow "$src/cases/shallow/roughness_step.toml" --out "$work/o" >/dev/null || fail "exit $?"
  [[ -s $work/o/spacetime.png ]] || fail "no spacetime.png"
  [[ ! -e $work/o/front.csv ]] || fail "a front.csv for a periodic layer without front"
  ;;
shallow_refuses_bad_case)
  sed -e 's/^upstream = .*/upstream = "wal"/' "$src/cases/shallow/finite_release.toml" >"$work/bad.toml"
  "$basalt" shallow "$work/bad.toml" --out "$work/o" 2>"$work/err"; rc=$?
  [[ $rc == 2 ]] || fail "exit $rc, want 2"
  grep -q 'bad.toml:[0-9]*: domain.upstream = "wal": must be one of' "$work/err" || fail "message: $(cat "$work/err")"
  [[ ! -e $work/o/fields.csv ]] || fail "fields written for a bad case"
  ;;
*) fail "unknown test" ;;
esac
