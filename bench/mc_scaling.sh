#!/usr/bin/env bash
# Memory and time against the number of runs (issue 15: "peak memory flat in the number of runs"): the same
# study at N1 and N2 runs on 2 threads, its wall time, CPU time, runs per second, peak RSS and file size.
# Usage: bench/mc_scaling.sh [build dir, default build] [config] [dispersions] [N1 N2 ...]
#   default: the HCADS study (configs/hcads.toml + configs/hcads_dispersion.toml) at 1000 and 10000 runs,
#   with the default --keep-trajectories (100 kept runs).
# bench/README.md ("Study size") holds the numbers.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
cfg=${2:-configs/hcads.toml}
disp=${3:-configs/hcads_dispersion.toml}
shift $(($# < 3 ? $# : 3))
sizes=("$@")
[ ${#sizes[@]} -eq 0 ] && sizes=(1000 10000)
export OMP_WAIT_POLICY=passive
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "== ppsim mc $cfg --dispersions $disp, 2 threads (machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
for n in "${sizes[@]}"; do
  /usr/bin/time -v -o "$out/time.txt" "$build/bin/ppsim" mc "$cfg" --dispersions "$disp" --runs "$n" --seed 1 \
    --out "$out/study.h5" --threads 2 --progress-seconds 60 >"$out/stdout.txt" 2>&1
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + p[i]; print s}' "$out/time.txt")
  user=$(awk -F': ' '/User time/ {print $2}' "$out/time.txt")
  rss=$(awk -F': ' '/Maximum resident/ {print $2}' "$out/time.txt")
  size=$(stat -c %s "$out/study.h5")
  awk -v n="$n" -v w="$wall" -v u="$user" -v r="$rss" -v s="$size" \
    'BEGIN {printf "%6d runs: %8.1f s wall (%.1f runs/s), %8.1f s user (%.2f ms per run), peak RSS %6.1f MB, file %7.1f MB\n", n, w, n / w, u, 1000 * u / n, r / 1024, s / 1e6}'
  rm -f "$out/study.h5"
done
