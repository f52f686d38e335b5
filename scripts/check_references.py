#!/usr/bin/env python3
"""Regenerate the continuum side of every stored comparison and diff it against the stored files.

    python3 scripts/check_references.py [--basalt build/basalt] [DIR ...]

A stored comparison is a directory under cases/reference/ holding case.toml, dem/ (a finished DEM
run) and errors.csv: the validation campaign and the sensitivity runs. For each, `basalt compare
DIR/case.toml --reuse DIR/dem` is run into a temporary directory, and every model's profile.csv and
summary.json and the errors.csv and errors.md are compared with the stored ones. Also checked: the
default case's error table (cases/reference/default, a DEM run stored flat) and the depth-averaged
solver's closure table cases/shallow/closures/nonlocal.csv (`basalt shallow-closures`).

What may differ: the code version (`# code:` lines, "code_version"), the command line that wrote
a file (`# command:`), wall times (the "wall_time_s"/"tabulation_time_s" entries and the "wall
time" columns) and the last bit of a number
(numbers agree to 1e-9 relative, or to one unit of the last printed digit for rounded ones).
Anything else is a difference: the script lists each (file, line or key, stored, regenerated) and
exits with status 1. After a deliberate change of a model the stored outputs are refreshed by
scripts/recompare.sh and the closure table by `basalt shallow-closures` (docs/contributing.md).
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODEL_FILES = ("profile.csv", "summary.json")
VOLATILE_KEYS = {"code_version", "wall_time_s", "tabulation_time_s"}
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
REL_TOL = 1e-9


def stored_comparisons():
    base = os.path.join(ROOT, "cases", "reference")
    found = []
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames.sort()
        if {"case.toml", "errors.csv"} <= set(filenames) and "dem" in dirnames:
            found.append(os.path.relpath(dirpath, ROOT))
    return found


def numbers_agree(a, b):
    x, y = float(a), float(b)
    if x == y:
        return True
    if not (math.isfinite(x) and math.isfinite(y)):
        return False
    if abs(x - y) <= REL_TOL * max(abs(x), abs(y)) + 1e-300:
        return True
    # a rounded number (errors.md): one unit of its last printed digit
    mantissa = a.split("e")[0].split("E")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(a.lower().split("e")[1]) if "e" in a.lower() else 0
    return len(mantissa.strip("+-").replace(".", "").lstrip("0")) <= 6 and \
        abs(x - y) <= 1.0001 * 10.0 ** (exponent - decimals)


def tokens(line):
    """Split a line into alternating text and number tokens."""
    out, pos = [], 0
    for m in NUMBER.finditer(line):
        out.append(("text", line[pos:m.start()]))
        out.append(("num", m.group()))
        pos = m.end()
    out.append(("text", line[pos:]))
    return out


def drop_volatile_columns(lines):
    """Remove the wall-time column of a CSV header/rows or a markdown table."""
    result, drop, sep = [], None, None
    for line in lines:
        if line.startswith("#"):
            result.append(line)
            continue
        if "|" in line:
            cells = line.split("|")
            if any("wall time" in c for c in cells):
                drop, sep = [i for i, c in enumerate(cells) if "wall time" in c], "|"
            if drop and sep == "|" and len(cells) > max(drop):
                cells = [c for i, c in enumerate(cells) if i not in drop]
            result.append("|".join(cells))
            continue
        cells = line.split(",")
        if "wall_time_s" in cells:
            drop, sep = [i for i, c in enumerate(cells) if c == "wall_time_s"], ","
        if drop and sep == "," and len(cells) > max(drop):
            cells = [c for i, c in enumerate(cells) if i not in drop]
        result.append(",".join(cells))
    return result


def volatile_line(line):
    """Header lines that name the build, the command line that wrote the file, or a wall time."""
    return line.startswith(("# code:", "# command:", "# tabulation_time_s:"))


def diff_text(stored, new, name):
    with open(stored) as f:
        a = [l.rstrip("\n") for l in f if not volatile_line(l)]
    with open(new) as f:
        b = [l.rstrip("\n") for l in f if not volatile_line(l)]
    a, b = drop_volatile_columns(a), drop_volatile_columns(b)
    if len(a) != len(b):
        return [f"{name}: {len(a)} lines stored, {len(b)} regenerated"]
    problems = []
    for k, (la, lb) in enumerate(zip(a, b), 1):
        ta, tb = tokens(la), tokens(lb)
        same = len(ta) == len(tb) and all(
            x[0] == y[0] and (x[1] == y[1] if x[0] == "text" else numbers_agree(x[1], y[1]))
            for x, y in zip(ta, tb))
        if not same:
            problems.append(f"{name}, line {k}:\n    stored      {la[:160]}\n    regenerated {lb[:160]}")
            if len(problems) >= 5:
                problems.append(f"{name}: further lines not shown")
                break
    return problems


def diff_json(stored, new, name):
    with open(stored) as f:
        a = json.load(f)
    with open(new) as f:
        b = json.load(f)
    problems = []

    def walk(x, y, key):
        if isinstance(x, dict) and isinstance(y, dict):
            for k in sorted(set(x) | set(y)):
                if k in VOLATILE_KEYS:
                    continue
                if k not in x or k not in y:
                    problems.append(f"{name}: key {key}{k} only in the {'regenerated' if k in y else 'stored'} file")
                else:
                    walk(x[k], y[k], f"{key}{k}.")
        elif isinstance(x, (int, float)) and isinstance(y, (int, float)) and \
                not isinstance(x, bool) and not isinstance(y, bool):
            if not numbers_agree(repr(float(x)), repr(float(y))):
                problems.append(f"{name}: {key.rstrip('.')} stored {x!r}, regenerated {y!r}")
        elif x != y:
            problems.append(f"{name}: {key.rstrip('.')} stored {x!r}, regenerated {y!r}")

    walk(a, b, "")
    return problems


def run(cmd):
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"check_references: `{' '.join(cmd)}` failed with status {p.returncode}:\n{p.stderr}")


def check_comparison(basalt, d, work):
    out = os.path.join(work, d.replace(os.sep, "_"))
    run([basalt, "compare", os.path.join(d, "case.toml"), "--reuse", os.path.join(d, "dem"),
         "--out", out, "--quiet"])
    pairs = [(os.path.join(d, f), os.path.join(out, f)) for f in ("errors.csv", "errors.md")]
    for m in sorted(os.listdir(os.path.join(ROOT, d))):
        if os.path.isfile(os.path.join(ROOT, d, m, "summary.json")) and m != "dem":
            pairs += [(os.path.join(d, m, f), os.path.join(out, m, f)) for f in MODEL_FILES]
    for m in sorted(os.listdir(out)):
        if os.path.isdir(os.path.join(out, m)) and m != "dem" and not os.path.isdir(os.path.join(ROOT, d, m)):
            pairs += [(os.path.join(d, m, f), os.path.join(out, m, f)) for f in MODEL_FILES]
    return pairs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--basalt", default=os.path.join(os.environ.get("BASALT_BUILD_DIR", "build"), "basalt"))
    ap.add_argument("dirs", nargs="*", help="stored comparisons (default: every one under cases/reference)")
    a = ap.parse_args()
    basalt = os.path.abspath(os.path.join(ROOT, a.basalt)) if not os.path.isabs(a.basalt) else a.basalt
    if not os.access(basalt, os.X_OK):
        sys.exit(f"check_references: no executable {basalt} (build first, or pass --basalt)")
    dirs = [os.path.relpath(os.path.abspath(x), ROOT) for x in a.dirs] or stored_comparisons()
    problems, checked = [], 0
    with tempfile.TemporaryDirectory(prefix="basalt_references_") as work:
        pairs = []
        for d in dirs:
            pairs += check_comparison(basalt, d, work)
        if not a.dirs:
            default = os.path.join("cases", "reference", "default")
            out = os.path.join(work, "default")
            run([basalt, "compare", os.path.join("cases", "default.toml"), "--reuse", default, "--out", out,
                 "--quiet"])
            pairs += [(os.path.join(default, f), os.path.join(out, f)) for f in ("errors.csv", "errors.md")]
            new_table = os.path.join(work, "nonlocal.csv")
            run([basalt, "shallow-closures", os.path.join("cases", "default.toml"), "--out", new_table])
            pairs.append((os.path.join("cases", "shallow", "closures", "nonlocal.csv"), new_table))
        for stored, new in pairs:
            s = os.path.join(ROOT, stored)
            if not os.path.exists(new):
                problems.append(f"{stored}: not written by the regeneration")
                continue
            if not os.path.exists(s):
                problems.append(f"{stored}: regenerated, but not stored")
                continue
            checked += 1
            problems += (diff_json if s.endswith(".json") else diff_text)(s, new, stored)
    if problems:
        print("\n".join(problems))
        print(f"check_references: {len(problems)} differences in {checked} files "
              f"({len(dirs)} comparisons); after a deliberate model change: scripts/recompare.sh")
        return 1
    print(f"check_references: {checked} files ({len(dirs)} comparisons"
          f"{'' if a.dirs else ', the default case and the closure table'}) regenerate identically")
    return 0


if __name__ == "__main__":
    sys.exit(main())
