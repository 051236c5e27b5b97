#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, builds tests/install/consumer against it with find_package(ppsim),
# runs it on a shipped model and checks its HDF5 output against `ppsim run` of the same model (same key times).
# Usage: test_install.sh BUILD_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
build=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
test -f "$work/prefix/lib/cmake/ppsim/ppsimConfig.cmake" || { echo "no ppsimConfig.cmake installed"; exit 1; }
test -f "$work/prefix/include/core/config/config.hpp" || { echo "headers not installed"; exit 1; }
test -x "$work/prefix/bin/ppsim" || { echo "ppsim not installed"; exit 1; }
# `ppsim calibrate` execs libexec/ppsim/ppsim-calibrate, found from bin/ (app/cmd_calibrate.cpp): installed, and
# reached from the installed ppsim (a missing tests file is its bad input, exit 2; a missing program would be 127).
test -x "$work/prefix/libexec/ppsim/ppsim-calibrate" || { echo "ppsim-calibrate not installed"; exit 1; }
code=0
"$work/prefix/bin/ppsim" calibrate "$src/configs/hcads.toml" --tests "$work/no_tests.csv" --fit "$src/configs/hcads_calibration.toml" \
  --out "$work/calib.h5" 2>"$work/calibrate.err" || code=$?
[ "$code" -eq 2 ] && grep -q "no_tests.csv" "$work/calibrate.err" ||
  { echo "the installed ppsim calibrate exited $code:"; cat "$work/calibrate.err"; exit 1; }
cmake -S "$src/tests/install/consumer" -B "$work/consumer" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/consumer" >/dev/null
model="$src/configs/examples/staged_release.toml"
out=$("$work/consumer/consumer" "$model" "$work/consumer.h5")
echo "$out"
case "$out" in "consumer: ok "*) ;; *) echo "unexpected output"; exit 1 ;; esac
"$work/prefix/bin/ppsim" run "$model" --out "$work/ppsim.h5" -q
/usr/bin/python3 - "$work/consumer.h5" "$work/ppsim.h5" <<'PY'
import sys, h5py, numpy as np
a, b = (h5py.File(p, "r") for p in sys.argv[1:3])
ta, tb = a["keytimes/time"][()], b["keytimes/time"][()]
assert ta.shape == tb.shape and ta.size > 0, (ta.shape, tb.shape)
assert np.array_equal(ta, tb, equal_nan=True), (ta, tb)
print("consumer and the installed ppsim agree on", ta.size, "key times")
PY
test -f "$work/prefix/share/ppsim/report/make_report.py"
echo "install test passed"
