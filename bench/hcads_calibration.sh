#!/bin/bash
# The HCADS calibrations of docs/calibrate.md (issue 16, "Speed"), on the 3 illustrative drops of
# data/hcads/drop_tests.csv, one reconstruction per drop (--per-drop):
#   FIT=configs/hcads_calibration_fill.toml (default): the six canopies' fill constants, with the dispersion file
#       of their spread, which `ppsim mc` must accept (a 4-run study);
#   FIT=configs/hcads_calibration.toml: K, D, n of the mains' contact and the mains' fill constants (it stops:
#       these key times do not see the contact, docs/calibrate.md).
# Prints the table, the simulations and wall time per fit (from calib.h5) and the whole wall time.
#   [FIT=…] bench/hcads_calibration.sh [build-dir] [threads]      defaults: build, 2
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
threads=${2:-2}
ppsim=$build/bin/ppsim
fit=${FIT:-$here/configs/hcads_calibration_fill.toml}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
start=$(date +%s.%N)
set +e
"$ppsim" calibrate "$here/configs/hcads.toml" --tests "$here/data/hcads/drop_tests.csv" --fit "$fit" \
  --per-drop --threads "$threads" --out "$work/calib.h5" --write-dispersions "$work/calibrated.disp.toml" >"$work/table.txt"
code=$?
set -e
end=$(date +%s.%N)
cat "$work/table.txt"
if [ "$code" -ne 0 ] && [ "$code" -ne 1 ]; then echo "hcads_calibration: ppsim calibrate exited $code"; exit 1; fi
/usr/bin/python3 - "$work/calib.h5" <<'PY'
import sys, h5py
with h5py.File(sys.argv[1]) as f:
    print("simulations:", f["meta"].attrs["simulations"], "threads:", f["meta"].attrs["threads"])
    for i, name in enumerate(f["fits/names"].asstr()[:]):
        g = f[f"fits/{i}"]
        print(f"fit {name}: {g.attrs['status']}, {g.attrs['iterations']} iterations, {g.attrs['simulations']} simulations, "
              f"{g.attrs['wall_time']:.1f} s")
PY
[ "$code" -eq 0 ] && "$ppsim" mc "$here/configs/hcads.toml" --dispersions "$work/calibrated.disp.toml" --runs 4 --seed 1 --threads "$threads" \
  --out "$work/study.h5" >/dev/null && echo "ppsim mc accepted the dispersion file (4 runs)"
printf 'wall time of the calibration: %.1f s (exit code %d; %d threads)\n' "$(echo "$end - $start" | bc)" "$code" "$threads"
