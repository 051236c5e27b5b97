#!/bin/bash
# Sobol indices of the HCADS drop (issue 17 §3): a saltelli study of configs/hcads.toml over three inputs whose
# effect on the pilot's key times the physics fixes (tests/configs/mc/hcads_saltelli.disp.toml), and the checks
# a small study cannot make fast enough for ctest (the test suite checks the same estimator on the bungee model,
# tests/analysis/test_sobol.cpp):
#   - pilot_inflated = pilot_stretch + the time to fly the filling distance n D0: its dominant input (largest
#     first-order and total index) is the pilot's fill_constant;
#   - the main bags' break tie acts from main_deploy_start on: its total index for pilot_stretch is 0 (to the
#     integrator's tolerance) and for pilot_inflated below 0.05;
#   - every quantity's first-order indices sum to at most 1 + 0.1.
#   bench/hcads_sobol.sh [build-dir] [blocks N] [threads]     defaults: build, 64 (5 N + 1 = 321 runs), 2
# Prints the indices of the pilot's key times and phases; exit 0 when every check holds, 1 otherwise.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
N=${2:-64}
threads=${3:-2}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/bin/ppsim" mc "$here/configs/hcads.toml" --dispersions "$here/tests/configs/mc/hcads_saltelli.disp.toml" \
  --runs $((5 * N + 1)) --seed 1 --threads "$threads" --keep-trajectories none --out "$work/study.h5" -q
/usr/bin/python3 - "$work/study.h5" <<'PY'
import sys
import h5py
import numpy as np

f = h5py.File(sys.argv[1], "r")
g = f["statistics/sobol"]
q = list(g["quantities"].asstr()[:])
p = list(g["parameters"].asstr()[:])
first, total = g["first"][:], g["total"][:]
fci, tci = g["first_ci"][:], g["total_ci"][:]
short = [s.split(".")[-1] if "fill" in s else s.split("]")[-2].split("[")[-1] + s.split("]")[-1] for s in p]
print(f"HCADS saltelli study: N = {g.attrs['base_rows']} blocks, inputs {', '.join(p)}")
for name in ("pilot_stretch", "pilot_inflated", "phase:pilot_deployment", "phase:pilot_inflation", "main_deploy_start"):
    if name not in q:
        continue
    i = q.index(name)
    cells = "; ".join(f"{p[j]}: S {first[i, j]:.3f} [{fci[i, j, 0]:.2f}, {fci[i, j, 1]:.2f}], "
                      f"ST {total[i, j]:.3f} [{tci[i, j, 0]:.2f}, {tci[i, j, 1]:.2f}]" for j in range(len(p)))
    print(f"  {name} ({int(g['blocks'][i])} blocks): {cells}")
fails = []
i = q.index("pilot_inflated")
if int(np.argmax(first[i])) != 0 or int(np.argmax(total[i])) != 0:
    fails.append(f"pilot_inflated: the dominant input is not the pilot's fill_constant (S {first[i]}, ST {total[i]})")
if total[i, 2] >= 0.05:
    fails.append(f"pilot_inflated: the break tie's total index {total[i, 2]:.3f} is not below 0.05")
k = q.index("pilot_stretch")
if abs(total[k, 2]) > 1e-6 or abs(total[k, 0]) > 1e-6:
    fails.append(f"pilot_stretch: the fill constant or the break tie has a total index ({total[k, 0]}, {total[k, 2]})")
for j, name in enumerate(q):
    if np.all(np.isfinite(first[j])) and first[j].sum() > 1.1:
        fails.append(f"{name}: the first-order indices sum to {first[j].sum():.3f} > 1.1")
for m in fails:
    print("FAIL:", m)
print("hcads_sobol: " + ("all checks hold" if not fails else f"{len(fails)} check(s) failed"))
sys.exit(1 if fails else 0)
PY
