#!/usr/bin/env bash
# The column model under each base energy condition against every stored campaign DEM run
# (docs/validation-base-energy.md, "Across the campaign"):
#   bash scripts/base_energy_variants.sh [BUILD_DIR] [OUT_DIR]
# For each case in cases/reference/validation/ and each of base_energy = reconstructed_richman,
# maxwellian_bumpy with frictional_base_restitution off and on, runs `basalt compare --reuse` on
# the stored DEM (column model only; about 1 s per run), then prints a Markdown table of the
# column's u_mean error and its base energy input Q_base and dissipation D_base beside the DEM's.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build} out=${2:-$root/out/base_energy_variants}
for d in "$root"/cases/reference/validation/Ra*/; do
  c=$(basename "$d")
  for v in reconstructed_richman maxwellian_bumpy; do
    for fr in false true; do
      o=$out/$c/$v-$fr
      mkdir -p "$o"
      { sed 's/^models = .*/models = ["column"]/' "$d/case.toml"
        printf '\n[continuum.column]\nbase_condition = "energy_flux"\nbase_energy = "%s"\nfrictional_base_restitution = %s\n' "$v" "$fr"; } >"$o/case.toml"
      "$build/basalt" compare "$o/case.toml" --reuse "$d/dem" --out "$o/out" --quiet >"$o/log.txt" 2>&1 \
        || { echo "$c $v $fr: basalt compare failed (see $o/log.txt)" >&2; exit 1; }
    done
  done
done
/usr/bin/python3 - "$root/cases/reference/validation" "$out" <<'PY'
import csv, json, sys
from pathlib import Path
data, out = Path(sys.argv[1]), Path(sys.argv[2])
variants = [("reconstructed_richman", "false"), ("reconstructed_richman", "true"),
            ("maxwellian_bumpy", "false"), ("maxwellian_bumpy", "true")]
print("| case | DEM Q_base | DEM D_base | " + " | ".join(
    f"{v}{' + e_w,eff' if fr == 'true' else ''}: u_mean, Q_base, D_base" for v, fr in variants) + " |")
print("|---|---|---|" + "---|" * len(variants))
for d in sorted(p for p in data.iterdir() if (p / "dem" / "summary.json").exists()):
    dem = json.loads((d / "dem" / "summary.json").read_text())
    cells = []
    for v, fr in variants:
        o = out / d.name / f"{v}-{fr}" / "out"
        err = next(csv.DictReader(l for l in (o / "errors.csv").read_text().splitlines() if not l.startswith("#")))
        if err["status"] != "ok":
            cells.append("no steady solution")
            continue
        s = json.loads((o / "column" / "summary.json").read_text())
        cells.append(f"{float(err['u_mean_rel']) * 100:+.0f} %, {s['Q_base']:.3g}, {s['D_base']:.3g}")
    print(f"| {d.name} | {dem['Q_base']:.3g} ± {dem['Q_base_err']:.2g} | {dem['D_base']:.3g} | " + " | ".join(cells) + " |")
PY
