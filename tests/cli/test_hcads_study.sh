#!/usr/bin/env bash
# The main job end to end on a small HCADS study (ctest: Hcads.StudyEndToEnd): ppsim mc (8 runs) -> compare
# against the shipped drop tests -> check against a baseline written from it, then against one whose
# pilot_stretch mean is moved by 50 ms -> report. Each step's exit code and what it wrote are checked.
# Usage: test_hcads_study.sh PPSIM SOURCE_DIR WORK_DIR
set -euo pipefail
ppsim=$1 src=$2 work=$3
py=/usr/bin/python3
fail() { echo "test_hcads_study.sh: FAILED: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"
export PYTHONDONTWRITEBYTECODE=1
study=$work/study.h5

"$ppsim" mc "$src/configs/hcads.toml" --dispersions "$src/configs/hcads_dispersion.toml" --runs 8 --seed 5 \
  --out "$study" --threads 2 -q || fail "ppsim mc exited $?"

# compare: exit 0 without --strict; /comparison holds one row per (drop, quantity) with the phases.
"$ppsim" compare "$study" "$src/data/hcads/drop_tests.csv" > "$work/compare.txt" || fail "ppsim compare exited $?"
grep -q "ILLUSTRATIVE" "$work/compare.txt" || fail "compare did not say the test data are illustrative"
grep -q "verdict:" "$work/compare.txt" || fail "compare printed no verdict"
"$py" - "$study" <<'PY' || fail "the /comparison group is not what compare printed"
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as f:
    c = f["comparison"]
    q = c["quantity"].asstr()[:]
    d = c["drop_id"].asstr()[:]
    assert set(d) == {"T1", "T2", "T3"}, set(d)
    assert "pilot_stretch" in q and "phase:pilot_deployment" in q and "phase:cluster_lead_lag" in q, sorted(set(q))
    assert len(q) == 3 * len(set(q)), (len(q), len(set(q)))  # every quantity for every drop
    inside = c["inside_quantiles"][:]
    lo, hi, v = c["q_lo"][:], c["q_hi"][:], c["test_value"][:]
    assert np.array_equal(inside == 1, (v >= lo) & (v <= hi))
    assert c.attrs["illustrative"] in ("true", b"true")
    # the study's own statistics, unchanged by compare
    assert f["statistics/keytimes/pilot_stretch/n"][()] == 8
PY
strict=0
"$ppsim" compare "$study" "$src/data/hcads/drop_tests.csv" --strict -q > /dev/null || strict=$?
outside=$("$py" -c "import sys,h5py; print(int((h5py.File(sys.argv[1],'r')['comparison/inside_quantiles'][:] == 0).sum()))" "$study")
if [ "$outside" -gt 0 ]; then [ "$strict" -eq 1 ] || fail "--strict exited $strict with $outside values outside"
else [ "$strict" -eq 0 ] || fail "--strict exited $strict with every value inside"; fi

# check: a baseline from this study passes; one with a moved mean fails with MOVED.
"$ppsim" check "$study" --baseline "$work/baseline.toml" --write-baseline > /dev/null || fail "--write-baseline exited $?"
"$ppsim" check "$study" --baseline "$work/baseline.toml" > "$work/check.txt" || fail "check against its own baseline exited $?"
"$py" - "$work/baseline.toml" "$work/moved.toml" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
head, rest = text.split("[keytimes.pilot_stretch]", 1)
body, tail = rest.split("\n[", 1)
body = re.sub(r"^mean = ([0-9.e+-]+)", lambda m: "mean = %r" % (float(m.group(1)) + 0.05), body, count=1, flags=re.M)
open(sys.argv[2], "w").write(head + "[keytimes.pilot_stretch]" + body + "\n[" + tail)
PY
moved=0
"$ppsim" check "$study" --baseline "$work/moved.toml" > "$work/moved.txt" || moved=$?
[ "$moved" -eq 1 ] || fail "check against a moved baseline exited $moved, not 1"
grep "pilot_stretch" "$work/moved.txt" | grep -q "MOVED" || fail "check did not mark pilot_stretch MOVED"

# report: the page and its figures, the comparison table from /comparison.
"$ppsim" report "$study" -o "$work/report" --tests "$src/data/hcads/drop_tests.csv" > /dev/null || fail "ppsim report exited $?"
"$py" "$src/analysis/report/tests/check_report.py" "$work/report" --expect 1,2,3,4,5,6,7,8,9 --illustrative \
  || fail "the report is incomplete"
echo "test_hcads_study.sh: mc -> compare -> check -> report passed ($outside test values outside the quantile envelope)"
