#!/usr/bin/env bash
# `ppsim report` end to end on real studies of `ppsim mc` (ctest: Report.CommandLine): the sling study (a
# failed run, a key time some runs miss, no landing) and a small HCADS study (two stages, a landing) with
# the shipped (illustrative) drop tests; then bad input. (No kept trajectories, no events, one ok run:
# analysis/report/tests/test_synthetic.py.) Each report is checked by
# analysis/report/tests/check_report.py: report.html, every <img> a valid PNG, the expected figures shown,
# the others explained.
# The four parts are independent; ctest runs each as a test of its own (Report.CommandLine.Sling, .Hcads, .Sobol,
# .BadInput) so that they run side by side. PART: sling, hcads, sobol, bad or all (the default).
# Usage: test_report.sh PPSIM SOURCE_DIR WORK_DIR [PART]
set -euo pipefail
ppsim=$1 src=$2 work=$3 part=${4:-all}
case "$part" in
  sling | hcads | sobol | bad | all) ;;
  *) echo "test_report.sh: unknown part '$part' (sling, hcads, sobol, bad, all)" >&2; exit 2 ;;
esac
runs() { [ "$part" = all ] || [ "$part" = "$1" ]; }
py=/usr/bin/python3
check() { "$py" "$src/analysis/report/tests/check_report.py" "$@"; }
fail() { echo "test_report.sh: FAILED: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"
export PYTHONDONTWRITEBYTECODE=1

# 1. The sling study: 8 runs, run 6 rejected by the loader, riser_20kN not reached in every run; then
# test data that are not a CSV.
if runs sling; then
"$ppsim" mc "$src/configs/examples/sling_swing.toml" --dispersions "$src/configs/examples/sling_swing.disp.toml" \
  --runs 8 --seed 1 --out "$work/sling.h5" --threads 1 -q
"$ppsim" report "$work/sling.h5" -o "$work/sling" > "$work/sling.out"
grep -qF "report: $work/sling/report.html" "$work/sling.out" || fail "ppsim report did not say where the report is"
check "$work/sling" --expect 1,2,4,5,6,7,8,9 --absent 3
grep -q "triangle inequality" "$work/sling/report.html" || fail "the failed run's reason is not in the report"
grep -q "final position of the cargo 'platform'" "$work/sling/report.html" || fail "no landing event: expected the final position"
echo "not a study" > "$work/notes.txt"
set +e
"$ppsim" report "$work/sling.h5" -o "$work/bad_tests" --tests "$work/notes.txt" > /dev/null 2> "$work/bad_tests.err"
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "bad test data: expected exit code 2, found $rc"
fi

# 2. A small HCADS study (two stages, landing) against the shipped drop tests, which are illustrative.
if runs hcads; then
"$ppsim" mc "$src/configs/hcads.toml" --dispersions "$src/configs/hcads_dispersion.toml" --runs 4 --seed 1 \
  --out "$work/hcads.h5" --threads 1 -q
"$ppsim" report "$work/hcads.h5" -o "$work/hcads" --tests "$src/data/hcads/drop_tests.csv" > /dev/null
if "$py" -c "import h5py, sys; sys.exit(0 if 'phases' in h5py.File(sys.argv[1], 'r') else 1)" "$work/hcads.h5"; then
  check "$work/hcads" --expect 1,2,3,4,5,6,7,8,9 --illustrative
else
  check "$work/hcads" --expect 1,2,4,5,6,7,8,9 --absent 3 --illustrative
fi
grep -q "ILLUSTRATIVE, NOT MEASUREMENTS" "$work/hcads/report.html" || fail "no ILLUSTRATIVE banner"
grep -q "event 'landing'" "$work/hcads/report.html" || fail "the landing scatter does not use the landing event"
# Every event of the shipped drop tests is a key time of the model, and the phases the drops give are compared
# in Figure 3: nothing is left out, so there is no such warning.
if grep -q "not key times of this study (left out)" "$work/hcads/report.html"; then
  fail "the report warns of left-out test-data events: $(grep -o 'left out): [^<]*' "$work/hcads/report.html")"
fi
# Run 0 kept (the default): its 3-D view beside the report, linked from it (ppsim view, docs/view.md).
[ -s "$work/hcads/view_run0.html" ] || fail "no view_run0.html beside the report"
grep -q 'href="view_run0.html"' "$work/hcads/report.html" || fail "the report does not link view_run0.html"
grep -q 'id="ppsim-manifest"' "$work/hcads/view_run0.html" || fail "view_run0.html is not a page of ppsim view"
fi

# 3. A saltelli study with requirements (the bungee model, N = 16 blocks of 5 runs and the nominal run): the
# Sobol indices beside the rank correlations (Figure 8b) and the requirements table with its verdicts.
if runs sobol; then
disp="$work/bungee_req.disp.toml"
cat "$src/tests/configs/mc/bungee_saltelli.disp.toml" > "$disp"
cat >> "$disp" <<'EOF'

[[requirement]]
name = "cord load"
quantity = "cord.peak_tension"
max = 1600
probability = 0.9

[[requirement]]
quantity = "cord_taut - three_metres_down"
within = 0.25
EOF
"$ppsim" mc "$src/tests/configs/mc/bungee_events.toml" --dispersions "$disp" --runs 81 --seed 1 --out "$work/sobol.h5" \
  --threads 1 > "$work/sobol_mc.out"
grep -q "cord load .* 0 of 81 runs violate it" "$work/sobol_mc.out" || fail "ppsim mc did not print the requirement"
"$ppsim" report "$work/sobol.h5" -o "$work/sobol" > /dev/null
check "$work/sobol" --expect 1,8,9
grep -q 'src="fig8_sobol.png"' "$work/sobol/report.html" || fail "no Sobol figure beside the rank correlations"
grep -q 'id="requirements"' "$work/sobol/report.html" || fail "no requirements section"
grep -q "<b>NOT MET</b>" "$work/sobol/report.html" || fail "the hard bound that some runs violate is not NOT MET"
grep -q "cord load" "$work/sobol/report.html" || fail "the named requirement is not in the report"
fi

# 4. Bad input: exit code 2 and one line on stderr, no report directory.
if runs bad; then
echo "not a study" > "$work/notes.txt"
# A file of one `ppsim run` (not a study): the small bungee model of the process tests writes one in a blink.
"$ppsim" run "$src/tests/configs/mc/bungee_fast.toml" --out "$work/one_run.h5" -q
for bad in "$work/missing.h5" "$work/notes.txt" "$work/one_run.h5"; do
  set +e
  "$ppsim" report "$bad" -o "$work/bad" > /dev/null 2> "$work/bad.err"
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "$bad: expected exit code 2, found $rc"
  [ "$(wc -l < "$work/bad.err")" -eq 1 ] || fail "$bad: expected one line on stderr, found: $(cat "$work/bad.err")"
  grep -q "Traceback" "$work/bad.err" && fail "$bad: a traceback"
  [ ! -e "$work/bad" ] || fail "$bad: a report directory was made"
done
fi
echo "test_report.sh: $part: all reports ok"
