#!/usr/bin/env bash
# Resume under kill -9: kill_resume_test.sh BASALT SOURCE_DIR [MIN_KILLS [MAX_KILLS]]
#
# `basalt run --resume` of a tiny case is started again and again and killed with SIGKILL at
# random moments (10-150 ms after each start: while filling, settling, approaching steady
# state, averaging, writing a checkpoint or the outputs), until one start runs to the end. Its
# outputs must be bitwise those of an uninterrupted run (one thread): profile.csv, series.csv,
# fields.csv, fields_mean.csv, fields_stress.csv and fields_stress_mean.csv, the snapshots, and
# summary.json but for its wall time.
# Checkpoints are written every 200 steps, so that kills land inside checkpoint writes too (a
# `.tmp.<pid>` left beside the checkpoint shows one; they are counted, and the next start,
# holding the directory's lock, removes it). At least MIN_KILLS (default 20) kills, and at
# least one in each of the phases settling, flowing and averaging (from the resume messages);
# after MAX_KILLS (default 400) the next start is let run to its end. On a loaded machine a start
# may get no further than its own start-up within those windows: after 20 starts that resumed at
# the same time the delays are doubled (up to 16 times), so the run moves on through its phases.
set -u
basalt=$1 src=$2 min_kills=${3:-20} max_kills=${4:-400}
work=$(mktemp -d)
trap '[[ -n ${KEEP:-} ]] || rm -rf "$work"' EXIT; echo "work: $work"
fail() { echo "FAIL(kill_resume): $*" >&2; exit 1; }

sed -e 's/^average_time = .*/average_time = 0.3/' -e 's/^checkpoint_interval = .*/checkpoint_interval = 0.002/' \
    -e 's/^plot = false/plot = false\nfields_bin_over_d = 2.0\nfields_interval = 0.01\nfields_stress = true/' \
    "$src/tests/data/cli/tiny_run.toml" >"$work/k.toml"
grep -q "^average_time = 0.3" "$work/k.toml" && grep -q "^checkpoint_interval = 0.002" "$work/k.toml" ||
  fail "the test case has no average_time or checkpoint_interval line to change"
grep -q "^fields_bin_over_d = 2.0" "$work/k.toml" || fail "the test case has no plot line to add the fields after"
grep -q "^threads = 1" "$work/k.toml" || fail "the test case must run on one thread (bitwise comparison)"

"$basalt" run "$work/k.toml" --out "$work/ref" --quiet >/dev/null 2>"$work/err" || fail "reference run exit $?: $(cat "$work/err")"

RANDOM=20261222
kills=0 in_write=0 finished=0 scale=1 stalled=0 last_t=
declare -A phase_kills=()
for _ in $(seq 2000); do
  "$basalt" run "$work/k.toml" --out "$work/k" --quiet --resume >/dev/null 2>"$work/err" &
  pid=$!
  # after max_kills kills the start runs to its end (a slow build, e.g. with sanitizers, would
  # otherwise never get through a start between kills)
  if (( kills >= max_kills )); then wait "$pid"; rc=$?; [[ $rc == 0 ]] || fail "the last start exit $rc: $(cat "$work/err")"; finished=1; break; fi
  ms=$(( (RANDOM % 141 + 10) * scale ))
  sleep "$(( ms / 1000 )).$(printf %03d $(( ms % 1000 )))"
  # the phase this start resumed in is where the previous kill struck
  ph=$(grep -o "resumed at t = [^ ]* s in phase [a-z]*" "$work/err" | awk '{print $NF}')
  [[ -n $ph ]] && phase_kills[$ph]=$(( ${phase_kills[$ph]:-0} + 1 ))
  t=$(grep -o "resumed at t = [^ ]*" "$work/err" | awk '{print $NF}')
  if [[ $t == "$last_t" ]]; then stalled=$((stalled + 1)); else stalled=0 last_t=$t; fi
  if (( stalled >= 20 && scale < 16 )); then scale=$((scale * 2)) stalled=0; fi
  if kill -9 "$pid" 2>/dev/null; then
    wait "$pid" 2>/dev/null
    kills=$((kills + 1))
    [[ -e $work/k/checkpoint.bin.tmp.$pid ]] && in_write=$((in_write + 1))
    continue
  fi
  wait "$pid"; rc=$?
  [[ $rc == 0 ]] || fail "a resumed start exit $rc: $(cat "$work/err")"
  finished=1
  break
done
[[ $finished == 1 ]] || fail "no start ran to the end"
summary="$kills kills (settling ${phase_kills[settling]:-0}, flowing ${phase_kills[flowing]:-0}, averaging ${phase_kills[averaging]:-0}; $in_write inside a checkpoint write; delays x$scale)"
echo "$summary"
(( kills >= min_kills )) || fail "only $summary; want >= $min_kills"
for p in settling flowing averaging; do
  (( ${phase_kills[$p]:-0} >= 1 )) || fail "no kill in phase $p: $summary"
done

left=$(find "$work/k" -name '*.tmp*')
[[ -z $left ]] || fail "temporaries of killed starts left behind: $left"
cmp "$work/ref/profile.csv" "$work/k/profile.csv" || fail "profile.csv differs after $summary"
cmp "$work/ref/series.csv" "$work/k/series.csv" || fail "series.csv differs after $summary"
cmp "$work/ref/fields.csv" "$work/k/fields.csv" || fail "fields.csv differs after $summary"
cmp "$work/ref/fields_mean.csv" "$work/k/fields_mean.csv" || fail "fields_mean.csv differs after $summary"
cmp "$work/ref/fields_stress.csv" "$work/k/fields_stress.csv" || fail "fields_stress.csv differs after $summary"
cmp "$work/ref/fields_stress_mean.csv" "$work/k/fields_stress_mean.csv" ||
  fail "fields_stress_mean.csv differs after $summary"
diff -r "$work/ref/snapshots" "$work/k/snapshots" >/dev/null || fail "snapshots differ after $summary"
diff <(grep -v '"wall_time_s"' "$work/ref/summary.json") <(grep -v '"wall_time_s"' "$work/k/summary.json") ||
  fail "summary.json differs after $summary"
for key in steps t_steady t_flow_start t_average n_flow; do
  a=$(grep "\"$key\"" "$work/ref/run.json") b=$(grep "\"$key\"" "$work/k/run.json")
  [[ -n $a && $a == "$b" ]] || fail "run.json $key: '$a' uninterrupted, '$b' resumed"
done
grep -q '"resumed": true' "$work/k/run.json" || fail "the last start did not resume: $(cat "$work/k/run.json")"
