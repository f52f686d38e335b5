#!/usr/bin/env bash
# End-to-end tests of the basalt command line: cli_test.sh BASALT SOURCE_DIR TEST_NAME
# Each test asserts exit status, files written and the content of messages.
set -u
basalt=$1 src=$2 name=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL($name): $*" >&2; exit 1; }
. "$(dirname "$0")/default_case.sh"  # default_case

# refused PATTERN CMD...: CMD exits with status 2 (bad input) and its message matches PATTERN.
refused() {
  local pattern=$1 rc
  shift
  "$@" 2>"$work/err"; rc=$?
  [[ $rc == 2 ]] || fail "$*: exit $rc, want 2"
  grep -q -- "$pattern" "$work/err" || fail "message: $(cat "$work/err")"
}

# refit_shipped GLOB TABLE: every shipped parameter file matching GLOB is what its recorded
# command makes of the stored runs: the same [[TABLE]] values, line for line. Prints the count.
refit_shipped() {
  local glob=$1 table=$2 n=0 file cmd want got i
  for file in $glob; do
    cmd=$(sed -n 's/^# command: basalt //p' "$file")
    [[ -n $cmd ]] || fail "no command in $file"
    read -r -a args <<<"$cmd"
    for i in "${!args[@]}"; do [[ ${args[$i]} == cases/* ]] && args[$i]=$src/${args[$i]}; done
    for i in "${!args[@]}"; do [[ ${args[$i]} == --out ]] && args[$((i + 1))]=$work/refit.toml; done
    (cd "$src" && "$basalt" "${args[@]}") >"$work/out" 2>"$work/err" || fail "$(basename "$file"): exit $?: $(cat "$work/err")"
    want=$(sed -n "/^\\[\\[$table\\]\\]/,/^\$/{/^#/d;p}" "$file")
    got=$(sed -n "/^\\[\\[$table\\]\\]/,/^\$/{/^#/d;p}" "$work/refit.toml")
    [[ -n $want && $want == "$got" ]] || fail "$(basename "$file"): refit gives
$got
shipped
$want"
    n=$((n + 1))
  done
  echo "$n"
}

case $name in
check_accepts_default)
  out=$("$basalt" check "$src/cases/default.toml") || fail "exit $?"
  grep -q "steps per contact" <<<"$out" || fail "no steps per contact in: $out"
  grep -q "derived R_a" <<<"$out" || fail "no derived R_a"
  ;;
version_names_the_built_tree)
  # The version is taken at build time: it must name the tree the tests run against, not the
  # commit the build directory was first configured at.
  git -C "$src" rev-parse --git-dir >/dev/null 2>&1 || { echo "skipped: $src is not a git checkout"; exit 77; }
  want="0.1.0+$(git -C "$src" describe --always --dirty --tags)"
  got=$("$basalt" --version) || fail "exit $?"
  [[ $got == "basalt $want" ]] || fail "--version says '$got', the tree is $want"
  "$basalt" solve "$src/cases/default.toml" --model local --out "$work/o" --no-plot >/dev/null || fail "solve exit $?"
  grep -q "\"code_version\": \"$want\"" "$work/o/summary.json" || fail "summary: $(grep code_version "$work/o/summary.json")"
  ;;
check_refuses_bad_case)
  printf 'name = "x"\n[particles]\nd = -0.005\n' >"$work/bad.toml"
  "$basalt" check "$work/bad.toml" 2>"$work/err"; rc=$?
  [[ $rc == 2 ]] || fail "exit $rc, want 2"
  grep -q "bad.toml:3: particles.d = -0.005" "$work/err" || fail "message: $(cat "$work/err")"
  ! grep -qi "terminate\|abort\|stack" "$work/err" || fail "crash text"
  ;;
check_refuses_missing_file)
  "$basalt" check "$work/nope.toml" 2>"$work/err"; rc=$?
  [[ $rc == 2 ]] || fail "exit $rc"
  grep -q "nope.toml" "$work/err" || fail "message does not name the file"
  ;;
solve_local_writes_schema)
  "$basalt" solve "$src/cases/default.toml" --model local --out "$work/o" --no-plot >/dev/null || fail "exit $?"
  [[ -f $work/o/profile.csv && -f $work/o/summary.json ]] || fail "files missing"
  grep -q '^z_over_d,phi,u,gammadot,T,P,tau,mu,I$' "$work/o/profile.csv" || fail "header"
  for k in case model theta_deg R_a H_over_d h_over_d u_b u_s u_b_over_u_s l_s u_b_over_sqrt_T_b h_b_over_d u_mean wall_time_s; do
    grep -q "\"$k\":" "$work/o/summary.json" || fail "summary lacks $k"
  done
  grep -q '"model": "local"' "$work/o/summary.json" || fail "model"
  ;;
solve_all_models_with_plot)
  [[ -x /usr/bin/python3 ]] || { echo "skipped: no /usr/bin/python3"; exit 77; }
  "$basalt" solve "$src/cases/default.toml" --model local --model local_basal --out "$work/o" >/dev/null || fail "exit $?"
  for m in local local_basal; do [[ -s $work/o/$m/profile.png ]] || fail "no $m plot"; done
  [[ -s $work/o/profiles.png ]] || fail "no combined plot"
  ;;
solve_no_steady_flow)
  default_case | sed -e 's/^theta_deg = .*/theta_deg = 18.0/' >"$work/slow.toml"
  "$basalt" solve "$work/slow.toml" --model local --out "$work/o" 2>"$work/err" >/dev/null; rc=$?
  [[ $rc == 3 ]] || fail "exit $rc, want 3"
  grep -q "no steady flow" "$work/err" || fail "message: $(cat "$work/err")"
  [[ ! -f $work/o/profile.csv ]] || fail "a profile was written for a scene without steady flow"
  ;;
solve_unknown_model)
  "$basalt" solve "$src/cases/default.toml" --model nonsense --out "$work/o" 2>"$work/err"; rc=$?
  [[ $rc == 2 ]] || fail "exit $rc"
  grep -q "nonsense" "$work/err" || fail "message"
  ;;
closures_json)
  out=$("$basalt" closures --phi 0.5 --e-n 0.8 --mu-p 0.5) || fail "exit $?"
  /usr/bin/python3 -c 'import json,sys; d=json.loads(sys.stdin.read()); assert abs(d["e_eff"]-0.6326523798886776)<1e-9, d["e_eff"]; assert abs(d["g0"]-11.864197530864203)<1e-8' <<<"$out" || fail "json: $out"
  "$basalt" closures --phi 0.7 2>/dev/null; [[ $? == 2 ]] || fail "phi = 0.7 accepted"
  ;;
fit_recovers_local_model_laws)
  # Profiles of the local model with the paper's slip law (local_wall = "paper") are built from
  # mu(I), phi(I), sqrt(T) = alpha gammadot d and the Navier slip law; basalt fit must give those
  # laws back.
  mk() {  # theta R_a dir
    default_case | sed -e "s/^theta_deg = .*/theta_deg = $1/" -e "s/^H_over_d = .*/H_over_d = 40.0/" \
      -e 's/^\[continuum\]$/[continuum]\nlocal_wall = "paper"/' >"$work/c.toml"
    grep -q '^local_wall = "paper"$' "$work/c.toml" || fail "no [continuum] table to set local_wall in"
    if [[ $2 == 0 ]]; then
      /usr/bin/python3 - "$work/c.toml" <<'PY'
import re, sys
p = sys.argv[1]; s = open(p).read()
s = re.sub(r'kind = "lattice"\n(size_ratio|spacing)[^\n]*\n(size_ratio|spacing)[^\n]*\n', 'kind = "flat"\n', s)
open(p, "w").write(s)
PY
    else
      sed -i "s/^spacing = .*/roughness = $2/" "$work/c.toml"
    fi
    "$basalt" solve "$work/c.toml" --model local --out "$work/in/$3" --no-plot >/dev/null || fail "solve $1 $2"
  }
  for th in 21.5 23 24 25 26; do mk $th 0 flat$th; done
  for ra in 0.2 0.4 0.5; do mk 25 $ra r$ra; done
  "$basalt" fit "$work"/in/*/profile.csv --out "$work/fit" --no-plot >/dev/null || fail "fit exit $?"
  /usr/bin/python3 - "$work/fit/fits.json" <<'PY' || fail "fitted laws differ"
import json, sys
f = json.load(open(sys.argv[1]))
want = {"alpha_alpha": 0.72, "muI_mu_s": 0.36, "muI_mu_inf": 0.98, "muI_I0": 0.90,
        "phiI_linear_phi_c": 0.58, "phiI_linear_kappa": 0.14,
        "slip_flat_a": 2.09, "slip_flat_b": 0.42, "slip_flat_c": 1.05, "slip_Ra_R_a_cr": 0.6}
bad = {k: (f.get(k), v) for k, v in want.items() if f.get(k) is None or abs(f[k] - v) > 2e-3 * abs(v)}
assert not bad, bad
PY
  ;;
compare_reuse_against_itself)
  # A model compared with its own profile as the reference must show zero error, and the
  # table must name every model of the case.
  default_case | sed -e "s/^H_over_d = .*/H_over_d = 40.0/" >"$work/c.toml"
  "$basalt" solve "$work/c.toml" --model local --out "$work/ref" --no-plot >/dev/null || fail "solve"
  sed -i 's/^\[output\]$/[output]\nplot = false/' "$work/c.toml"
  grep -q '^plot = false' "$work/c.toml" || fail "case edit"
  "$basalt" compare "$work/c.toml" --reuse "$work/ref" --out "$work/cmp" >/dev/null || fail "compare exit $?"
  [[ -f $work/cmp/errors.csv && -f $work/cmp/errors.md ]] || fail "no error table"
  /usr/bin/python3 - "$work/cmp/errors.csv" <<'PY' || fail "self-comparison not exact: $(cat "$work/cmp/errors.csv")"
import csv, sys
rows = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#")))
models = {r["model"]: r for r in rows}
assert set(models) == {"local", "local_basal", "column", "nonlocal"}, models.keys()
loc = models["local"]
assert loc["status"] == "ok", loc
for k in ("u_bulk_L2", "phi_bulk_L2", "T_bulk_L2", "u_basal_L2", "u_b_rel", "T_b_rel", "u_s_rel", "u_mean_rel"):
    assert abs(float(loc[k])) < 1e-8, (k, loc[k])
# a different model is measurably different
assert float(models["local_basal"]["phi_bulk_L2"]) > 1e-3, models["local_basal"]
PY
  ;;
sweep_hstop_brackets_the_law)
  # The local model has eq. 2.2 built in: the h_stop the sweep extracts must bracket it.
  "$basalt" sweep "$src/cases/sweeps/hstop_local.toml" --out "$work/sw" --no-plot >/dev/null || fail "sweep exit $?"
  /usr/bin/python3 - "$work/sw/local_hstop.csv" <<'PY' || fail "h_stop: $(cat "$work/sw/local_hstop.csv")"
import csv, math, sys
rows = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#")))
assert len(rows) == 5, rows
t1, t2 = math.tan(math.radians(19.56)), math.tan(math.radians(37.24))
for r in rows:
    t = math.tan(math.radians(float(r["theta_deg"])))
    law = 1.45 * (t2 - t) / (t - t1)
    upper = float(r["h_stop_upper"])
    step = (float(r["hold_up_over_d_upper"]) - float(r["hold_up_over_d_lower"])) / 0.5  # hold-up step over phi >= 0.5
    assert upper - step <= law <= upper + 1e-9, (r, law)
PY
  ;;
sweep_draws_its_figures)
  # The figures of a thickness-by-slope sweep, under the names the user guide gives them; a plot
  # script that fails (a bad argument from basalt, a figure that cannot be drawn) is reported on stderr.
  [[ -x /usr/bin/python3 ]] || { echo "skipped: no /usr/bin/python3"; exit 77; }
  "$basalt" sweep "$src/cases/sweeps/hstop_local.toml" --out "$work/sw" >/dev/null 2>"$work/err" || fail "sweep exit $?"
  ! grep -q "plots not written" "$work/err" || fail "$(cat "$work/err")"
  for f in local_ub_us local_flow_rule local_hstop; do [[ -s $work/sw/$f.png ]] || fail "no $f.png"; done
  ;;
sweep_refuses_bad_axis)
  abs=$(cd "$src" && pwd)/cases/default.toml
  printf 'case = "%s"\n[[axis]]\nparameter = "R_a"\nvalues = [0.2, 1.5]\n' "$abs" >"$work/s.toml"
  refused "s.toml:4: axis\[0\].values = 1.5" "$basalt" sweep "$work/s.toml" --out "$work/o"
  printf 'case = "%s"\n[[axis]]\nparamter = "R_a"\n' "$abs" >"$work/s.toml"
  refused "paramter" "$basalt" sweep "$work/s.toml" --out "$work/o"
  ;;
run_writes_snapshots)
  # A tiny DEM run with output.snapshot_interval = 0.05 s (5000 steps): one VTU per 5000 steps
  # from t = 0, each a ParaView-readable unstructured grid, all listed in snapshots.pvd.
  [[ -x /usr/bin/python3 ]] || { echo "skipped: no /usr/bin/python3"; exit 77; }
  "$basalt" run "$src/tests/data/cli/tiny_run.toml" --out "$work/o" --quiet >/dev/null 2>"$work/err" || fail "exit $?: $(cat "$work/err")"
  [[ -z $(find "$work/o/snapshots" -name '*.tmp*') ]] || fail "temporary files left"
  /usr/bin/python3 - "$work/o" <<'PY' || fail "snapshots"
import json, os, sys, xml.etree.ElementTree as ET
out = sys.argv[1]; snaps = os.path.join(out, "snapshots")
run = json.load(open(os.path.join(out, "run.json")))
every = 5000
want = ["snap_%09d.vtu" % (every * k) for k in range(run["steps"] // every + 1)]
files = sorted(f for f in os.listdir(snaps) if f.endswith(".vtu"))
assert files == want, (files, want)
assert run["snapshots"] == len(want), run["snapshots"]
sets = ET.parse(os.path.join(snaps, "snapshots.pvd")).getroot().find("Collection").findall("DataSet")
assert [d.get("file") for d in sets] == want, [d.get("file") for d in sets]
for k, d in enumerate(sets):
    assert abs(float(d.get("timestep")) - 0.05 * k) < 1e-9, (k, d.get("timestep"))
n_flow, n_base = run["n_flow"], run["n_base"]
# snapshots of the fill (before the cut at H, t < t_flow_start) hold the inserted packing
for k, f in enumerate(want):
    if 0.05 * k < run["t_flow_start"] - 1e-9:
        continue
    grid = ET.parse(os.path.join(snaps, f)).getroot().find("UnstructuredGrid")
    piece = grid.find("Piece")
    n = int(piece.get("NumberOfPoints"))
    assert n == n_flow + n_base and int(piece.get("NumberOfCells")) == n, (f, n, n_flow, n_base)
    arrays = {a.get("Name"): a for a in piece.find("PointData").findall("DataArray")}
    for name, comps in (("id", 1), ("type", 1), ("radius", 1), ("mass", 1), ("velocity", 3), ("angular_velocity", 3)):
        a = arrays[name]
        assert int(a.get("NumberOfComponents", "1")) == comps, name
        assert len(a.text.split()) == n * comps, (f, name)
    types = [int(t) for t in arrays["type"].text.split()]
    assert types.count(1) == n_flow and types.count(2) == n_base, f
    assert len(piece.find("Points").find("DataArray").text.split()) == 3 * n
    cells = {a.get("Name"): a.text.split() for a in piece.find("Cells").findall("DataArray")}
    assert set(cells["types"]) == {"1"} and len(cells["offsets"]) == n, f
    assert all(float(r) > 0 for r in arrays["radius"].text.split())
PY
  ;;
run_refuses_a_second_run_into_its_directory)
  # Two runs into one output directory would overwrite each other's checkpoint: the second is
  # refused, naming the first's pid, and the first completes untouched.
  "$basalt" run "$src/tests/data/cli/tiny_run.toml" --out "$work/o" --quiet >/dev/null 2>"$work/err1" &
  first=$!
  for _ in $(seq 100); do [[ -s "$work/o/.basalt.lock" ]] && break; sleep 0.05; done
  "$basalt" run "$src/tests/data/cli/tiny_run.toml" --out "$work/o" --quiet >/dev/null 2>"$work/err2"; rc=$?
  wait $first || fail "first run exit $?: $(cat "$work/err1")"
  [[ $rc == 1 ]] || fail "second run exit $rc, want 1"
  grep -q "is being written by another basalt process (pid $first)" "$work/err2" || fail "message: $(cat "$work/err2")"
  [[ -f "$work/o/profile.csv" ]] || fail "the first run's profile is missing"
  # once the first has ended, the directory is free again (the lock dies with its process)
  "$basalt" run "$src/tests/data/cli/tiny_run.toml" --out "$work/o" --quiet --resume >/dev/null 2>"$work/err3" || fail "resume exit $?: $(cat "$work/err3")"
  ;;
run_refuses_a_checkpoint_of_another_case)
  # A checkpoint carries its scene: resuming it under another slope (or material, base, box, dt,
  # seed) is refused naming what differs; t_max may change on a resume.
  "$basalt" run "$src/tests/data/cli/tiny_run.toml" --out "$work/o" --quiet >/dev/null 2>"$work/err" || fail "exit $?: $(cat "$work/err")"
  sed 's/^theta_deg = .*/theta_deg = 23.0/' "$src/tests/data/cli/tiny_run.toml" >"$work/other.toml"
  "$basalt" run "$work/other.toml" --out "$work/o" --quiet --resume >/dev/null 2>"$work/err"; rc=$?
  [[ $rc == 1 ]] || fail "exit $rc, want 1"
  grep -q "belongs to another scene (checkpoint theta_deg=24 against theta_deg=23)" "$work/err" || fail "message: $(cat "$work/err")"
  sed 's/^t_max = .*/t_max = 3.0/' "$src/tests/data/cli/tiny_run.toml" >"$work/longer.toml"
  grep -q "^t_max = 3.0" "$work/longer.toml" || fail "the test case has no t_max line to change"
  "$basalt" run "$work/longer.toml" --out "$work/o" --quiet --resume >/dev/null 2>"$work/err" || fail "a longer t_max was refused: $(cat "$work/err")"
  ;;
run_resume_keeps_steady_state)
  # Resuming a finished run: the checkpoint holds the protocol and the averaging window, so
  # steady state is kept (not detected again), nothing is stepped, and the outputs are those of
  # the first run. Resumed with a longer average_time, the window goes on to the new length
  # and gives bitwise the profile of an uninterrupted run with that average_time (one thread).
  [[ -x /usr/bin/python3 ]] || { echo "skipped: no /usr/bin/python3"; exit 77; }
  "$basalt" run "$src/tests/data/cli/tiny_run.toml" --out "$work/o" --quiet >/dev/null 2>"$work/err" || fail "exit $?: $(cat "$work/err")"
  cp "$work/o/run.json" "$work/first.json"
  cp "$work/o/series.csv" "$work/first_series.csv"
  cp "$work/o/profile.csv" "$work/first_profile.csv"
  "$basalt" run "$src/tests/data/cli/tiny_run.toml" --out "$work/o" --quiet --resume >/dev/null 2>"$work/err" || fail "resume exit $?: $(cat "$work/err")"
  grep -q "in phase averaging; steady state and the averaging window are kept (0.1 s of average_time = 0.1 s averaged)" "$work/err" || fail "message: $(cat "$work/err")"
  cmp "$work/first_series.csv" "$work/o/series.csv" || fail "the series changed on resuming a finished run"
  cmp "$work/first_profile.csv" "$work/o/profile.csv" || fail "the profile changed on resuming a finished run"
  /usr/bin/python3 - "$work/first.json" "$work/o/run.json" "$work/o/snapshots/snapshots.pvd" <<'PY' || fail "resume: $(cat "$work/o/run.json")"
import json, sys, xml.etree.ElementTree as ET
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert a["resumed"] is False and a["resumed_at"] is None and a["averaged_before_resume"] == 0, a
assert b["resumed"] is True and b["resumed_phase"] == "averaging" and b["protocol_restored"] is True, b
assert b["t_steady"] == a["t_steady"] and b["t_flow_start"] == a["t_flow_start"], (a, b)
assert abs(b["resumed_at"] - a["steps"] * 1e-5) < 1e-9, (b["resumed_at"], a["steps"])
assert b["steps"] == a["steps"] and b["t_average"] == a["t_average"] == b["averaged_before_resume"], b
files = [d.get("file") for d in ET.parse(sys.argv[3]).getroot().iter("DataSet")]
assert files == ["snap_%09d.vtu" % (5000 * k) for k in range(b["steps"] // 5000 + 1)], files
PY
  sed 's/^average_time = .*/average_time = 0.25/' "$src/tests/data/cli/tiny_run.toml" >"$work/longer.toml"
  grep -q "^average_time = 0.25" "$work/longer.toml" || fail "the test case has no average_time line to change"
  "$basalt" run "$work/longer.toml" --out "$work/o" --quiet --resume >/dev/null 2>"$work/err" || fail "longer resume exit $?: $(cat "$work/err")"
  "$basalt" run "$work/longer.toml" --out "$work/l" --quiet >/dev/null 2>"$work/err" || fail "longer run exit $?: $(cat "$work/err")"
  cmp "$work/l/profile.csv" "$work/o/profile.csv" || fail "a window extended on resume differs from an uninterrupted one"
  cmp "$work/l/series.csv" "$work/o/series.csv" || fail "series of the extended window"
  grep -q '"t_average": 0.25' "$work/o/run.json" || fail "run.json: $(grep t_average "$work/o/run.json")"
  ;;
run_stops_at_target_error)
  # dem.target_error: averaging in 0.5 s chunks stops once every bin's errors of u and T are
  # below it. A first run with an unreachable target averages the whole average_time and logs
  # the errors after each chunk; the same run (bitwise: one thread, same seed) with the target
  # just above the first chunk's errors must stop after that chunk.
  [[ -x /usr/bin/python3 ]] || { echo "skipped: no /usr/bin/python3"; exit 77; }
  sed -e 's/^average_time = .*/average_time = 1.0/' -e 's/^t_max = .*/t_max = 2.0/' -e 's/^snapshot_interval = .*/snapshot_interval = 0.0/' \
      -e 's/^threads = 1/threads = 1\ntarget_error = 1.0e-9/' "$src/tests/data/cli/tiny_run.toml" >"$work/a.toml"
  "$basalt" run "$work/a.toml" --out "$work/a" --quiet >/dev/null 2>"$work/err" || fail "exit $?: $(cat "$work/err")"
  target=$(/usr/bin/python3 - "$work/a" <<'PY'
import csv, json, sys
d = sys.argv[1]
rows = list(csv.DictReader(l for l in open(d + "/error_vs_time.csv") if not l.startswith("#")))
assert [float(r["t_average"]) for r in rows] == [0.5, 1.0], rows
for r in rows:
    assert 0 < float(r["u_err_max"]) < 10 and 0 < float(r["T_err_max"]) < 10 and r["errors_converged"] in "01", r
run = json.load(open(d + "/run.json"))
assert run["target_error_met"] is False and abs(run["t_average"] - 1.0) < 1e-12, run
print(1.01 * max(float(rows[0]["u_err_max"]), float(rows[0]["T_err_max"])))
PY
) || fail "first run: $target"
  sed -e "s/^target_error = .*/target_error = $target/" "$work/a.toml" >"$work/b.toml"
  "$basalt" run "$work/b.toml" --out "$work/b" --quiet >/dev/null 2>"$work/err" || fail "exit $?: $(cat "$work/err")"
  /usr/bin/python3 - "$work/b" <<'PY' || fail "second run: $(cat "$work/b/run.json")"
import json, sys
run = json.load(open(sys.argv[1] + "/run.json"))
assert run["target_error_met"] is True and abs(run["t_average"] - 0.5) < 1e-12, run
PY
  ;;
hstop_resumes_where_it_stopped)
  # basalt hstop on the tiny scene with coarse steps (4 deg, 0.05 s holds): it finds the stop;
  # resumed from its last interval checkpoint (inside a hold) it repeats the remaining holds
  # bitwise (one thread), so the stage table and the result are the same bytes. A checkpoint of
  # h_stop is refused by basalt run, and a bad [hstop] key by the case check.
  sed -e 's/^t_max = .*/t_max = 4.0/' -e 's/^snapshot_interval = .*/snapshot_interval = 0.0/' \
      "$src/tests/data/cli/tiny_run.toml" >"$work/h.toml"
  printf '\n[hstop]\nhold_time = 0.05\nstep_deg = 4.0\n' >>"$work/h.toml"
  # (at the scalar contact laws: on this scene the stop comes close to t_max, which another
  # realisation of the flow, such as an FMA level's, may pass)
  export BASALT_SIMD=scalar
  "$basalt" hstop "$work/h.toml" --out "$work/o" --quiet >"$work/out1" 2>"$work/err" || fail "exit $?: $(cat "$work/err")"
  grep -q "found = true" "$work/out1" || fail "not found: $(cat "$work/out1")"
  [[ -f $work/o/checkpoint.bin ]] || fail "no interval checkpoint"
  cp "$work/o/hstop_stages.csv" "$work/stages1"; cp "$work/o/hstop.json" "$work/json1"
  n1=$(($(wc -l <"$work/stages1") - 1))
  (( n1 >= 3 )) || fail "only $n1 stages"
  "$basalt" hstop "$work/h.toml" --out "$work/o" --quiet --resume >"$work/out2" 2>"$work/err" || fail "resume exit $?: $(cat "$work/err")"
  grep -q "basalt hstop: resumed at t = .* in phase hstop, theta = .* deg, .* stages done" "$work/err" || fail "message: $(cat "$work/err")"
  cmp -s "$work/stages1" "$work/o/hstop_stages.csv" || fail "stages differ: $(diff "$work/stages1" "$work/o/hstop_stages.csv")"
  cmp -s "$work/json1" "$work/o/hstop.json" || fail "result differs"
  "$basalt" run "$work/h.toml" --out "$work/o" --quiet --resume >/dev/null 2>"$work/err"; rc=$?
  [[ $rc != 0 ]] || fail "basalt run resumed an h_stop checkpoint"
  grep -q "checkpoint of basalt hstop (phase hstop); basalt run resumes only its own checkpoints" "$work/err" || fail "message: $(cat "$work/err")"
  sed -e 's/^step_deg = .*/step_deg = 30.0/' "$work/h.toml" >"$work/bad.toml"
  "$basalt" check "$work/bad.toml" 2>"$work/err"; rc=$?
  [[ $rc == 2 ]] || fail "bad step_deg: exit $rc"
  grep -q "bad.toml:.*hstop.step_deg = 30.*must be in (0, flow.theta_deg = 24)" "$work/err" || fail "message: $(cat "$work/err")"
  unset BASALT_SIMD
  ;;
run_continuum_start_checks_impact_speed)
  # dem.start = "column" on a scene the column model levitates: the predicted state would
  # collide faster than the time step was checked for, so the run starts from rest and says so.
  "$basalt" run "$src/tests/data/cli/tiny_column_start.toml" --out "$work/o" --quiet >/dev/null 2>"$work/err" ||
    fail "exit $?: $(tail -3 "$work/err")"
  grep -q "start from model column predicts neighbour impacts of about .* m/s .* beyond the 3 m/s the time step was checked for; starting from rest" "$work/err" ||
    fail "message: $(cat "$work/err")"
  grep -q '"start": "rest"' "$work/o/run.json" || fail "run.json start: $(grep start "$work/o/run.json")"
  ;;
calibrate_reproduces_the_shipped_closure)
  # The shipped closure (cases/calibration/nonlocal.toml) is what `basalt calibrate` makes of its
  # training runs, and the model's compiled defaults (as `basalt check` resolves them) are its values.
  file=$src/cases/calibration/nonlocal.toml
  runs=$(sed -n 's/^training = \[\(.*\)\]$/\1/p' "$file" | tr -d '",')
  [[ -n $runs ]] || fail "no training list in $file"
  args=(); for r in $runs; do args+=("$src/cases/reference/validation/$r"); done
  "$basalt" calibrate "${args[@]}" --out "$work/cal.toml" >"$work/out" 2>"$work/err" || fail "exit $?: $(cat "$work/err")"
  "$basalt" check "$src/cases/default.toml" >"$work/check" || fail "check exit $?"
  for k in A wall_slip_factor critical_roughness wall_fluidity_rough wall_fluidity_slip; do
    want=$(sed -n "/^\[nonlocal\]/,/^\[/s/^$k = //p" "$file")
    got=$(sed -n "/^\[nonlocal\]/,/^\[/s/^$k = //p" "$work/cal.toml")
    default=$(sed -n "s/^ *nonlocal\.$k  *\([^ ]*\).*/\1/p" "$work/check")
    [[ -n $want && -n $got && -n $default ]] || fail "$k: file '$want', refit '$got', default '$default'"
    awk -v a="$want" -v b="$got" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-4 * (a < 0 ? -a : a)) }' ||
      fail "$k: refit $got, shipped $want"
    awk -v a="$want" -v b="$default" 'BEGIN { exit !(a == b) }' || fail "$k: compiled default $default, shipped $want"
  done
  ;;
calibrate_refuses_incomplete_run)
  mkdir -p "$work/run/dem"; default_case >"$work/run/case.toml"
  "$basalt" calibrate "$work/run" --out "$work/cal.toml" 2>"$work/err"; rc=$?
  [[ $rc != 0 ]] || fail "exit 0 on a run without DEM profile"
  grep -q "training run .*run: .*dem/profile.csv is missing" "$work/err" || fail "message: $(cat "$work/err")"
  [[ ! -e $work/cal.toml ]] || fail "a parameter file was written"
  ;;
calibrate_softness_refuses_runs_it_cannot_use)
  # --softness measures a node's roughness at another softness: a run whose roughness has no
  # node, one at its node's own softness, and --softness with another model are refused, and no
  # parameter file is written.
  v=$src/cases/reference/validation s=$src/cases/reference/sensitivity
  "$basalt" calibrate --model column_wall "$v/Ra0.25_th25" --softness "$s/Ra0.55_th25_E5e6" \
    --out "$work/a.toml" >/dev/null 2>"$work/err" && fail "exit 0 with a softness run at R_a 0.55 and no node there"
  grep -q "softness run Ra0.55_th25_E5e6 has roughness 0.55.*which no training run has" "$work/err" ||
    fail "message: $(cat "$work/err")"
  "$basalt" calibrate --model column_wall "$v/Ra0.25_th25" --softness "$v/Ra0.25_th25" \
    --out "$work/b.toml" >/dev/null 2>"$work/err" && fail "exit 0 with a softness run of the node's own softness"
  grep -q "has the softness of run Ra0.25_th25.*needs another softness" "$work/err" || fail "message: $(cat "$work/err")"
  "$basalt" calibrate "$v/Ra0.25_th25" --softness "$s/Ra0.25_th25_E5e8" --out "$work/c.toml" \
    >/dev/null 2>"$work/err"; rc=$?
  [[ $rc == 2 ]] || fail "--softness with the nonlocal model: exit $rc"
  grep -q "for --model column_wall only" "$work/err" || fail "message: $(cat "$work/err")"
  [[ ! -e $work/a.toml && ! -e $work/b.toml && ! -e $work/c.toml ]] || fail "a parameter file was written"
  ;;
calibrate_pouliquen_reproduces_the_shipped_files)
  # Each cases/calibration/pouliquen_*.toml is what its recorded command makes of the stored runs
  # (and h_stop runs). --hstop with another model is refused without writing a file.
  n=$(refit_shipped "$src/cases/calibration/pouliquen_*.toml" stretch) || exit 1
  [[ $n -ge 2 ]] || fail "only $n pouliquen files"
  "$basalt" calibrate "$src/cases/reference/validation/Ra0.25_th25" --hstop "$src/cases/reference/hstop/Ra0.75_H6_spread0.15" \
    --out "$work/x.toml" >/dev/null 2>"$work/err"; rc=$?
  [[ $rc == 2 ]] || fail "--hstop with the nonlocal model: exit $rc"
  grep -q "for --model pouliquen only" "$work/err" || fail "message: $(cat "$work/err")"
  [[ ! -e $work/x.toml ]] || fail "a parameter file was written"
  ;;
calibrate_development_reproduces_the_shipped_files)
  # Each cases/calibration/development_*.toml is what its recorded command makes of the stored
  # development runs. --friction with another model is refused without writing a file.
  n=$(refit_shipped "$src/cases/calibration/development_*.toml" development) || exit 1
  [[ $n -ge 1 ]] || fail "no development file"
  "$basalt" calibrate --model pouliquen "$src/cases/reference/validation/Ra0.25_th25" \
    --friction "$src/cases/calibration/pouliquen_Ra0.25.toml" --out "$work/x.toml" >/dev/null 2>"$work/err"; rc=$?
  [[ $rc == 2 ]] || fail "--friction with the pouliquen model: exit $rc"
  grep -q "for --model development only" "$work/err" || fail "message: $(cat "$work/err")"
  [[ ! -e $work/x.toml ]] || fail "a parameter file was written"
  ;;
calibrate_kinetic_reproduces_the_shipped_phi_c)
  # cases/calibration/kinetic.toml is what `basalt calibrate --model kinetic` makes of its
  # training runs, and the case default continuum.kinetic_phi_c is its value.
  file=$src/cases/calibration/kinetic.toml
  runs=$(sed -n 's/^training = \[\(.*\)\]$/\1/p' "$file" | tr -d '",')
  [[ -n $runs ]] || fail "no training list in $file"
  args=(); for r in $runs; do args+=("$src/cases/reference/validation/$r"); done
  "$basalt" calibrate --model kinetic "${args[@]}" --out "$work/k.toml" >"$work/out" 2>"$work/err" || fail "exit $?: $(cat "$work/err")"
  want=$(sed -n '/^\[kinetic\]/,/^\[/s/^phi_c = //p' "$file")
  got=$(sed -n '/^\[kinetic\]/,/^\[/s/^phi_c = //p' "$work/k.toml")
  default=$("$basalt" check "$src/cases/default.toml" | sed -n 's/^ *kinetic_phi_c  *\([^ ]*\).*/\1/p')
  [[ -n $want && -n $got && -n $default ]] || fail "file '$want', refit '$got', default '$default'"
  awk -v a="$want" -v b="$got" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-6) }' || fail "refit $got, shipped $want"
  awk -v a="$want" -v b="$default" 'BEGIN { exit !(a == b) }' || fail "case default $default, shipped $want"
  ;;
calibrate_column_wall_reproduces_the_shipped_table)
  # cases/calibration/column_wall.toml is what `basalt calibrate --model column_wall` makes of its
  # training runs, and the column's compiled wall table (as `basalt check` prints it) is its values.
  file=$src/cases/calibration/column_wall.toml
  runs=$(sed -n 's/^training = \[\(.*\)\]$/\1/p' "$file" | tr -d '",')
  [[ -n $runs ]] || fail "no training list in $file"
  args=(); for r in $runs; do args+=("$src/cases/reference/validation/$r"); done
  # the softness slope's runs: the nodes' cases with other particles, in cases/reference/sensitivity/
  soft=$(sed -n 's/^softness = \[\(.*\)\]$/\1/p' "$file" | tr -d '",')
  [[ -n $soft ]] || fail "no softness list in $file"
  args+=(--softness); for r in $soft; do args+=("$src/cases/reference/sensitivity/$r"); done
  "$basalt" calibrate --model column_wall "${args[@]}" --out "$work/w.toml" >"$work/out" 2>"$work/err" ||
    fail "exit $?: $(cat "$work/err")"
  "$basalt" check "$src/cases/default.toml" >"$work/check" || fail "check exit $?"
  for k in R_a dilation slip_factor base_slip_coefficient layer_work_dissipated softness:softness_R_a softness:dilation_per_softness softness:reference_softness; do
    section=column_wall key=$k name=$k
    [[ $k == softness:* ]] && { section=softness; key=${k#softness:}; name=${key}; }
    [[ $k == softness:softness_R_a ]] && key=R_a
    want=$(sed -n "/^\[$section\]/,/^\[/s/^$key = //p" "$file")
    got=$(sed -n "/^\[$section\]/,/^\[/s/^$key = //p" "$work/w.toml")
    default=$(sed -n "s/^ *column\.wall_$name  *\([^ ]*\( [^ #][^ ]*\)*\) *#.*/\1/p" "$work/check")
    [[ -n $want && -n $got && -n $default ]] || fail "$k: file '$want', refit '$got', default '$default'"
    paste <(tr -d '[] ' <<<"$want" | tr ',' '\n') <(tr -d '[] ' <<<"$got" | tr ',' '\n') |
      awk '{ d = $1 - $2; if (d < 0) d = -d; s = $1 < 0 ? -$1 : $1; if (d > 1e-4 * s + 1e-6) bad = 1 } END { exit bad }' ||
      fail "$k: refit $got, shipped $want"
    [[ $want == "$default" ]] || fail "$k: compiled default $default, shipped $want"
  done
  ;;
sweep_nonlocal_matches_solve)
  # A roughness sweep of the algebraic models: every row is the model it names, the same numbers
  # `basalt solve` gives for that scene and model.
  abs=$(cd "$src" && pwd)/cases/default.toml
  printf 'case = "%s"\nmodels = ["nonlocal", "local", "local_basal"]\n[[axis]]\nparameter = "R_a"\nvalues = [0.15, 0.6]\n' "$abs" >"$work/s.toml"
  "$basalt" sweep "$work/s.toml" --out "$work/o" --no-plot >/dev/null 2>"$work/err" || fail "sweep exit $?: $(cat "$work/err")"
  for ra in 0.15 0.6; do
    default_case | sed -e "s/^spacing = .*/roughness = $ra/" >"$work/c$ra.toml"
    for m in nonlocal local local_basal; do
      "$basalt" solve "$work/c$ra.toml" --model $m --out "$work/$m$ra" --no-plot >/dev/null || fail "solve $m $ra exit $?"
    done
  done
  /usr/bin/python3 - "$work/o/table.csv" "$work" <<'PY' || fail "table: $(cat "$work/o/table.csv")"
import csv, json, sys
rows = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#")))
by = {(r["model"], round(float(r["R_a"]), 6)): r for r in rows}
assert set(m for m, _ in by) == {"nonlocal", "local", "local_basal"}, by.keys()
assert all(r["status"] == "converged" for r in rows), [r["status"] for r in rows]
for (m, ra), row in by.items():
    solved = json.load(open(f"{sys.argv[2]}/{m}{ra:g}/summary.json"))
    for k in ("u_s", "u_mean", "u_b"):
        a, b = float(row[k]), solved[k]
        assert abs(a - b) <= 1e-7 * abs(b), (m, ra, k, a, b)  # the table prints 8 digits
PY
  ;;
run_starts_from_the_nonlocal_model)
  # dem.start = "nonlocal" on the tiny scene: the run starts from the nonlocal model's profile
  # (its impacts are within the checked speed), says so in run.json, and reaches its end.
  sed -e 's/^start = "column"/start = "nonlocal"/' "$src/tests/data/cli/tiny_column_start.toml" >"$work/n.toml"
  "$basalt" run "$work/n.toml" --out "$work/o" --quiet >/dev/null 2>"$work/err" || fail "exit $?: $(tail -3 "$work/err")"
  ! grep -q "starting from rest" "$work/err" || fail "fell back to rest: $(cat "$work/err")"
  grep -q '"start": "nonlocal"' "$work/o/run.json" || fail "run.json start: $(grep start "$work/o/run.json")"
  [[ -f $work/o/profile.csv ]] || fail "no profile"
  ;;
run_starts_from_another_base_s_particles)
  # dem.start = "state": the tiny layer of the R_a = 0.75 lattice, re-seated with its particles on
  # the epsilon = 0.35 lattice that fits the same box: run.json names the source and the shift,
  # the particles are the source's, the layer keeps its motion (the first sample's kinetic energy
  # near the source's last, not a start from rest nor the burst of overlapping grains). A box
  # smaller than the source's, and a source without its state, are refused.
  sed -e 's/^L_over_d = 5.0/L_over_d = 6.75/' -e 's/^snapshot_interval = .*/snapshot_interval = 0.0/' \
    "$src/tests/data/cli/tiny_run.toml" >"$work/a.toml"
  "$basalt" run "$work/a.toml" --out "$work/a" --quiet >/dev/null 2>"$work/err" || fail "source run: exit $?: $(tail -3 "$work/err")"
  mkdir -p "$work/src/dem" && cp "$work/a.toml" "$work/src/case.toml" && cp "$work/a/checkpoint.bin" "$work/src/dem/state.bin"
  sed -e 's/^roughness = 0.75/spacing = 0.35/' -e 's/^W_over_d = 5.0/W_over_d = 5.85/' -e 's/^t_max = 1.0/t_max = 0.6/' \
    -e 's|^checkpoint_interval = 0.05|checkpoint_interval = 0.05\nstart = "state"\nstart_state = "src"|' "$work/a.toml" >"$work/b.toml"
  "$basalt" run "$work/b.toml" --out "$work/b" --quiet >/dev/null 2>"$work/err" || fail "exit $?: $(tail -3 "$work/err")"
  python3 - "$work" <<'PY' || fail "the re-seated layer"
import json, sys
w = sys.argv[1]
a, b = json.load(open(f"{w}/a/run.json")), json.load(open(f"{w}/b/run.json"))
assert b["start"] == "state" and b["start_state"] == "src", b["start"]
assert b["n_flow"] == a["n_flow"], (b["n_flow"], a["n_flow"])
assert b["start_state_scale_x"] == 1 and b["start_state_scale_y"] == 1
assert 0 < b["start_state_shift_z_over_d"] < 1, b["start_state_shift_z_over_d"]  # lifted off the deeper pockets
rows = lambda r: [l.split(",") for l in open(f"{w}/{r}/series.csv") if l[0].isdigit()]
ke_source, ke_first = float(rows("a")[-1][1]), float(rows("b")[0][1])
assert 0.5 < ke_first / ke_source < 2, (ke_first, ke_source)
PY
  sed -e 's/^W_over_d = 5.85/W_over_d = 5.0/' "$work/b.toml" >"$work/c.toml"
  "$basalt" run "$work/c.toml" --out "$work/c" --quiet >/dev/null 2>"$work/err" && fail "a smaller box was accepted"
  grep -q "must be the source's" "$work/err" || fail "message: $(cat "$work/err")"
  rm "$work/src/dem/state.bin"
  "$basalt" check "$work/b.toml" >/dev/null 2>"$work/err"; rc=$?
  [[ $rc == 2 ]] || fail "a source without its state: exit $rc"
  grep -q "start_state.*has no dem/state.bin" "$work/err" || fail "message: $(cat "$work/err")"
  ;;
run_starts_from_a_stored_profile)
  # dem.start = "profile": a run of the tiny scene started from the profile of another run of it
  # (the nonlocal start's result): run.json names the profile, and the first sample of the flow
  # carries the stored profile's mass flux (same hold-up, so no scaling), where a start from rest
  # carries none.
  # (run a at the scalar contact laws: at the FMA levels this scene's dilute top bin comes out
  # with a coarse-grained T < 0, which a start profile may not have)
  sed -e 's/^start = "column"/start = "nonlocal"/' "$src/tests/data/cli/tiny_column_start.toml" >"$work/n.toml"
  "$basalt" run "$work/n.toml" --out "$work/a" --quiet >/dev/null 2>"$work/err" || fail "exit $?: $(tail -3 "$work/err")"
  sed -e 's|^start = "column"|start = "profile"\nstart_profile = "a/profile.csv"|' \
    "$src/tests/data/cli/tiny_column_start.toml" >"$work/p.toml"
  "$basalt" run "$work/p.toml" --out "$work/b" --quiet >/dev/null 2>"$work/err" || fail "exit $?: $(tail -3 "$work/err")"
  ! grep -q "starting from rest" "$work/err" || fail "fell back to rest: $(cat "$work/err")"
  grep -q '"start": "profile"' "$work/b/run.json" || fail "run.json start: $(grep start "$work/b/run.json")"
  grep -q '"start_profile": "a/profile.csv"' "$work/b/run.json" || fail "run.json start_profile missing"
  sed -e 's/^start = "column"/start = "rest"/' "$src/tests/data/cli/tiny_column_start.toml" >"$work/r.toml"
  "$basalt" run "$work/r.toml" --out "$work/c" --quiet >/dev/null 2>"$work/err" || fail "exit $?: $(tail -3 "$work/err")"
  python3 - "$work" <<'PY' || fail "mass flux of the first sample"
import json, sys
w = sys.argv[1]
def first_flux(run):  # the first sample after the fill (the series holds the fill too)
    t0 = json.load(open(f"{run}/run.json"))["t_flow_start"]
    rows = [l.split(",") for l in open(f"{run}/series.csv") if l[0].isdigit()]
    return next(float(r[3]) for r in rows if float(r[0]) > t0 + 1e-9)
# the stored profile's flux per unit width: rho_p d sqrt(g d) sum(phi u dz), dz = 1 d bins
d, rho = 0.005, 2650.0
rows = [l.split(",") for l in open(f"{w}/a/profile.csv") if l[0].isdigit()]
head = [l for l in open(f"{w}/a/profile.csv") if l.startswith("z_over_d")][0].strip().split(",")
iphi, iu = head.index("phi"), head.index("u")
q = rho * d * (9.81 * d) ** 0.5 * sum(float(r[iphi]) * float(r[iu]) for r in rows)
warm, rest = first_flux(f"{w}/b"), first_flux(f"{w}/c")
print(f"profile flux {q:.4g}, first sample: profile start {warm:.4g}, rest {rest:.4g}")
assert abs(warm / q - 1) < 0.25, (warm, q)
assert abs(rest) < 0.1 * q, (rest, q)
PY
  ;;
export_writes_the_lammps_deck)
  # Without LAMMPS installed: the deck is written, with the contact converter the binary finds
  # beside itself (the script of coupling/scripts/, executable, valid Python).
  "$basalt" export "$src/cases/default.toml" --engine lammps --out "$work/deck" >/dev/null 2>"$work/err" ||
    fail "exit $?: $(tail -3 "$work/err")"
  for f in in.basalt base.data README.md contacts_to_basalt.py; do [[ -s $work/deck/$f ]] || fail "no $f"; done
  cmp -s "$work/deck/contacts_to_basalt.py" "$src/coupling/scripts/contacts_to_basalt.py" || fail "converter differs"
  [[ -x $work/deck/contacts_to_basalt.py ]] || fail "converter not executable"
  python3 -m py_compile "$work/deck/contacts_to_basalt.py" || fail "converter does not compile"
  ;;
shear_writes_the_rheology)
  # a short rheometer run of a shipped case: every quantity with a finite value and error, the series
  sed -e 's/^particles = 2000/particles = 300/' -e 's/^strain_develop = 8.0/strain_develop = 1.0/' \
      -e 's/^strain_average = 30.0/strain_average = 3.0/' "$src/cases/rheometer/phi0.560.toml" >"$work/s.toml"
  "$basalt" shear "$work/s.toml" --out "$work/o" --quiet || fail "exit $?"
  [[ -f $work/o/shear.json && -f $work/o/series.csv ]] || fail "files missing"
  for k in P p_mean tau T mu I alpha P_over_rho_T viscosity N1 N2 asymmetry contacts sliding spin_over_T; do
    grep -Eq "\"$k\": [0-9.e+-]+,$" "$work/o/shear.json" || fail "no finite $k: $(grep "\"$k\"" "$work/o/shear.json")"
    grep -Eq "\"${k}_err\": [0-9.e+-]+,$" "$work/o/shear.json" || fail "no finite ${k}_err"
  done
  grep -q '"solid_fraction": 0.56,' "$work/o/shear.json" || fail "solid fraction"
  grep -q '^strain,S_xx,S_yy,P,tau,T,mu,contacts,sliding,max_overlap$' "$work/o/series.csv" || fail "series header"
  # samples fall on whole steps, every round(0.05/(gammadot dt)) = 256 steps (a strain of 0.0499)
  n=$(grep -c '^[0-9]' "$work/o/series.csv")
  (( n >= 59 && n <= 61 )) || fail "$n samples over a strain of 3 every 0.05"
  ;;
shear_refuses_bad_case)
  refused "phi0.560.toml:[0-9]*: shear = (table): this is a rheometer case" "$basalt" check "$src/cases/rheometer/phi0.560.toml"
  sed 's/^solid_fraction = 0.560/solid_fraction = 0.7/' "$src/cases/rheometer/phi0.560.toml" >"$work/b.toml"
  refused "b.toml:[0-9]*: shear.solid_fraction = 0.7: must be in (0.05, 0.66)" "$basalt" shear "$work/b.toml" --out "$work/o"
  printf 'name = "x"\n[particles]\nd = 0.005\ndensity = 2650.0\nyoungs_modulus = 5e7\npoisson_ratio = 0.4\nrestitution = 0.8\nfriction = 0.5\n[shear]\nsolid_fraction = 0.5\nshear_rat = 10\n' >"$work/c.toml"
  refused "shear.shear_rat = 10: unknown key in \[shear\]; did you mean 'shear.shear_rate'?" "$basalt" shear "$work/c.toml" --out "$work/o"
  [[ ! -e $work/o/shear.json ]] || fail "wrote a result for a refused case"
  sed 's/^dt = 1.0e-5/dt = 5.0e-5/' "$src/cases/rheometer/phi0.560.toml" >"$work/d.toml"
  refused "d.toml:[0-9]*: shear.dt = 5.0e-5: resolves a collision of the smallest grains at 5 gammadot d = 0.487 m/s in [0-9.]* steps; it needs at least 10" \
    "$basalt" shear "$work/d.toml" --out "$work/o"
  ;;
wall_shear_writes_the_walls_state)
  # a short run of a shipped case: the stresses on both walls, the bulk, each wall's state with its
  # error, the two profiles in the chute's schema and the series
  sed -e 's/^particles = 1600 .*/particles = 300/' -e 's/^L_over_d = 10.0/L_over_d = 5.0/' -e 's/^W_over_d = 10.0/W_over_d = 5.0/' \
      -e 's/^t_develop = 3.0/t_develop = 0.35/' -e 's/^t_average = 5.0/t_average = 0.1/' -e 's/^sample_interval = 0.005/sample_interval = 0.002/' \
      "$src/cases/wall_shear/Ra0.55_mu25.toml" >"$work/w.toml"
  "$basalt" wall-shear "$work/w.toml" --out "$work/o" --quiet || fail "exit $?"
  for f in wall_shear.json profile_bottom.csv profile_top.csv series.csv; do [[ -s $work/o/$f ]] || fail "no $f"; done
  for k in wall_speed gap_over_d P_lid P_bottom mu_lid mu_bottom bulk_I bulk_phi bottom_u_b bottom_T_b bottom_phi_b \
           bottom_l_s top_u_b top_T_b top_l_s wall_u_b wall_T_b wall_l_s wall_u_b_over_sqrt_T_b; do
    grep -Eq "\"$k\": [0-9.e+-]+,$" "$work/o/wall_shear.json" || fail "no finite $k: $(grep "\"$k\"" "$work/o/wall_shear.json")"
    grep -Eq "\"${k}_err\": [0-9.e+-]+,$" "$work/o/wall_shear.json" || fail "no finite ${k}_err"
  done
  grep -q '"R_a": 0.55' "$work/o/wall_shear.json" || fail "R_a"
  grep -q '^z_over_d,phi,phi_err,u,u_err,gammadot' "$work/o/profile_top.csv" || fail "profile schema"
  grep -q '^t,wall_speed,gap_over_d,lid_fx,lid_fz,bottom_fx,bottom_fz,kinetic_energy,max_overlap$' "$work/o/series.csv" || fail "series header"
  n=$(grep -c '^[0-9]' "$work/o/series.csv")
  (( n >= 224 && n <= 226 )) || fail "$n samples over 0.45 s every 0.002 s"
  ;;
wall_shear_resumes_after_a_signal)
  # SIGINT writes the checkpoint and stops; --resume then gives the uninterrupted run's outputs,
  # bitwise (the wall time aside); a resume with a longer t_average extends the averaging
  sed -e 's/^particles = 1600 .*/particles = 300/' -e 's/^L_over_d = 10.0/L_over_d = 5.0/' -e 's/^W_over_d = 10.0/W_over_d = 5.0/' \
      -e 's/^t_develop = 3.0/t_develop = 0.35/' -e 's/^t_average = 5.0/t_average = 0.1/' -e 's/^sample_interval = 0.005/sample_interval = 0.002/' \
      -e 's/^seed = 1/seed = 1\ncheckpoint_interval = 0.05/' "$src/cases/wall_shear/Ra0.55_mu25.toml" >"$work/w.toml"
  grep -q '^checkpoint_interval = 0.05' "$work/w.toml" || fail "case edit"
  "$basalt" wall-shear "$work/w.toml" --out "$work/whole" --quiet || fail "exit $?"
  [[ -s $work/whole/checkpoint.bin ]] || fail "no checkpoint at the end"
  "$basalt" wall-shear "$work/w.toml" --out "$work/cut" --quiet &
  pid=$!
  for _ in $(seq 600); do [[ -e $work/cut/checkpoint.bin ]] && break; sleep 0.05; done
  kill -INT "$pid"
  wait "$pid" && fail "the interrupted run exited 0"
  [[ ! -e $work/cut/wall_shear.json ]] || fail "an interrupted run wrote its result"
  "$basalt" wall-shear "$work/w.toml" --out "$work/cut" --resume 2>"$work/err" >/dev/null || fail "resume: exit $?"
  grep -q "resumed from .*checkpoint.bin" "$work/err" || fail "no resume line: $(cat "$work/err")"
  for f in series.csv profile_bottom.csv profile_top.csv; do cmp -s "$work/whole/$f" "$work/cut/$f" || fail "$f differs"; done
  diff <(grep -v wall_time_s "$work/whole/wall_shear.json") <(grep -v wall_time_s "$work/cut/wall_shear.json") >/dev/null \
    || fail "wall_shear.json differs"
  sed 's/^t_average = 0.1/t_average = 0.14/' "$work/w.toml" >"$work/x.toml"
  "$basalt" wall-shear "$work/x.toml" --out "$work/cut" --resume --quiet || fail "extension: exit $?"
  n=$(grep -c '^[0-9]' "$work/cut/series.csv")
  (( n >= 244 && n <= 246 )) || fail "$n samples over 0.49 s every 0.002 s"
  sed 's/^pressure = .*/pressure = 1500.0/' "$work/w.toml" >"$work/y.toml"
  "$basalt" wall-shear "$work/y.toml" --out "$work/cut" --resume --quiet 2>"$work/err" && fail "resumed another cell's checkpoint"
  grep -q "belongs to another cell (wall_shear.pressure 1419.000000 there, 1500.000000 here" "$work/err" || fail "message: $(cat "$work/err")"
  ;;
wall_shear_refuses_bad_case)
  refused "Ra0.55_mu25.toml:[0-9]*: wall_shear = (table): this is a case of the rheometer with walls" \
    "$basalt" check "$src/cases/wall_shear/Ra0.55_mu25.toml"
  sed 's/^wall_friction = .*/&\nstretch = { from_x_over_d = 5.0, roughness = 0.25 }/' "$src/cases/wall_shear/Ra0.55_mu25.toml" >"$work/b.toml"
  grep -q '^stretch' "$work/b.toml" || fail "the test's case has no stretch"
  refused 'b.toml:[0-9]*: base.stretch = .*not allowed: the walls are one base each' "$basalt" wall-shear "$work/b.toml" --out "$work/o"
  sed 's/^mu = 0.466308 .*/mu = 2.5/' "$src/cases/wall_shear/Ra0.55_mu25.toml" >"$work/c.toml"
  refused "c.toml:[0-9]*: wall_shear.mu = 2.5: must be in (0, 2)" "$basalt" wall-shear "$work/c.toml" --out "$work/o"
  sed 's/^t_hold = 0.3/t_hold = 5.0/' "$src/cases/wall_shear/Ra0.55_mu25.toml" >"$work/d.toml"
  refused "d.toml:[0-9]*: wall_shear.t_hold = 5.0: t_hold = 5 s must not exceed t_develop = 3 s" "$basalt" wall-shear "$work/d.toml" --out "$work/o"
  sed 's/^dt = 1.0e-5/dt = 5.0e-5/' "$src/cases/wall_shear/Ra0.55_mu25.toml" >"$work/e.toml"
  refused "e.toml:[0-9]*: wall_shear.dt = 5.0e-5: dt = 5e-05 s resolves a collision of the smallest grains at 3 m/s" \
    "$basalt" wall-shear "$work/e.toml" --out "$work/o"
  [[ ! -e $work/o/wall_shear.json ]] || fail "wrote a result for a refused case"
  ;;
*) fail "unknown test" ;;
esac
echo "ok $name"
