#!/usr/bin/env bash
# scripts/campaign.sh stores each case with the executables that ran it, and no other: two cases
# run by two campaigns whose binaries differ (the second refreshed with BASALT_CAMPAIGN_REFRESH=1)
# must each name only their own in PROVENANCE.md, and the stored comparison must be redone by
# the binary that ran the case. The campaign's scripts run in a scratch copy of the layout they
# expect (scripts/, cases/<kind>/), with a stand-in for basalt that writes what a finished
# `basalt compare` leaves and says which binary it is.
#   bash tests/scripts/test_campaign_provenance.sh SOURCE_DIR
set -euo pipefail
src=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

mkdir -p "$tmp/scripts" "$tmp/cases/probe"
cp "$src"/scripts/{campaign.sh,store_run.sh,recompare.sh,unpark.sh} "$tmp/scripts/"
for c in A B; do printf 'name = "probe_%s"\n[dem]\nseed = 1\nthreads = 1\n' "$c" >"$tmp/cases/probe/$c.toml"; done
for v in v1 v2; do
  mkdir -p "$tmp/$v/scripts"
  cat >"$tmp/$v/basalt" <<EOF
#!/usr/bin/env bash
case "\$1" in
  --version) echo "basalt 0.1.0+$v"; exit 0 ;;
  compare)
    out=
    while [ \$# -gt 0 ]; do [ "\$1" = --out ] && out=\$2; shift; done
    mkdir -p "\$out/dem" "\$out/column"
    echo "model,status,by" >"\$out/errors.csv"; echo "by $v" >>"\$out/errors.csv"
    echo "# errors" >"\$out/errors.md"; : >"\$out/compare.png"
    echo '{"wall_time_s": 1.5}' >"\$out/dem/run.json"; echo '{}' >"\$out/dem/summary.json"
    echo "z" >"\$out/column/profile.csv"; echo '{}' >"\$out/column/summary.json"
    exit 0 ;;
esac
exit 2
EOF
  chmod +x "$tmp/$v/basalt"
done

BASALT_BUILD_DIR=$tmp/v1 bash "$tmp/scripts/campaign.sh" --workers 1 --work "$tmp/work" "$tmp/cases/probe/A.toml" >/dev/null
BASALT_BUILD_DIR=$tmp/v2 BASALT_CAMPAIGN_REFRESH=1 \
  bash "$tmp/scripts/campaign.sh" --workers 1 --work "$tmp/work" "$tmp/cases/probe/B.toml" >/dev/null

a=$tmp/cases/reference/probe/A/PROVENANCE.md b=$tmp/cases/reference/probe/B/PROVENANCE.md
[ -f "$a" ] && [ -f "$b" ] || fail "a case was not stored"
grep -q "0.1.0+v1" "$a" || fail "A does not name the binary that ran it: $(cat "$a")"
grep -q "0.1.0+v2" "$a" && fail "A names a binary that never ran it: $(cat "$a")"
grep -q "0.1.0+v2" "$b" || fail "B does not name the binary that ran it: $(cat "$b")"
grep -q "0.1.0+v1" "$b" && fail "B names a binary that never ran it: $(cat "$b")"
# the campaign itself keeps both, one line each
[ "$(grep -c "0.1.0+v" "$tmp/work/bin/REVISION")" = 2 ] || fail "the campaign's REVISION: $(cat "$tmp/work/bin/REVISION")"
# the stored comparison is redone from the stored copy by the case's own binary
grep -q "by v2" "$tmp/cases/reference/probe/B/errors.csv" || fail "B's comparison not by its binary"
grep -q "by v1" "$tmp/cases/reference/probe/A/errors.csv" || fail "A's comparison not by its binary"
echo "campaign provenance: ok"
