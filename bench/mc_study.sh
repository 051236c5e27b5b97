#!/usr/bin/env bash
# Whole-study timing of `ppsim mc` with 1 and 2 threads (bench/README.md, "Dispersion studies").
# Usage: bench/mc_study.sh [build dir, default build] [repetitions, default 3]
# Prints per case the best wall time of each thread count (and /usr/bin/time -v's peak memory) and the
# speed-up, measured and estimated from CPU times (serial CPU + the busiest thread's CPU: the wall time the
# study would take on otherwise idle cores, a number that other work on the machine barely moves).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
reps=${2:-3}
ppsim=$build/bin/ppsim
# Waiting threads sleep instead of spinning, so their CPU time is work (the estimate below relies on it;
# on a machine shared with other jobs it also leaves them the cycles).
export OMP_WAIT_POLICY=passive
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

run_case() {  # name config dispersions runs extra-args...
  local name=$1 cfg=$2 disp=$3 runs=$4
  shift 4
  declare -A best bestc
  for t in 1 2; do
    best[$t]=1e9
    for r in $(seq "$reps"); do
      rm -f "$out/$name.$t.h5"
      /usr/bin/time -v -o "$out/time.txt" "$ppsim" mc "$cfg" --dispersions "$disp" --runs "$runs" --seed 1 \
        --out "$out/$name.$t.h5" --threads "$t" --progress-seconds 1000 "$@" >"$out/stdout.txt" 2>/dev/null
      # The CPU-time estimate of the wall time on idle cores: the serial CPU plus the busiest thread's.
      est=$(awk '/^  CPU:/ {s = $2; m = 0; for (i = 7; i < NF; i++) if ($i + 0 > m) m = $i + 0; print s + m}' "$out/stdout.txt")
      wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + p[i]; print s}' "$out/time.txt")
      rss=$(awk -F': ' '/Maximum resident/ {print $2}' "$out/time.txt")
      cpu=$(awk -F': ' '/Percent of CPU/ {print $2}' "$out/time.txt")
      printf "  %-12s threads %d  rep %d  %7.2f s wall  %5s CPU  %7d kB peak RSS  %6.2f s on idle cores (CPU-time estimate)\n" \
        "$name" "$t" "$r" "$wall" "$cpu" "$rss" "$est"
      best[$t]=$(awk -v a="${best[$t]}" -v b="$wall" 'BEGIN {print (b < a) ? b : a}')
      bestc[$t]=$(awk -v a="${bestc[$t]:-1e9}" -v b="$est" 'BEGIN {print (b < a) ? b : a}')
    done
  done
  awk -v n="$name" -v runs="$runs" -v a="${best[1]}" -v b="${best[2]}" -v c="${bestc[1]}" -v d="${bestc[2]}" \
    'BEGIN {printf "%-12s %5d runs: 1 thread %.2f s (%.1f runs/s), 2 threads %.2f s (%.1f runs/s): speed-up %.2f measured, %.2f from CPU times\n", n, runs, a, runs / a, b, runs / b, a / b, c / d}' \
    | tee -a "$out/summary.txt"
}

echo "== ppsim mc, best of $reps (machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
# A small model (one body on an elastic cord, dopri5, three events): 2.6 ms per run.
run_case bungee tests/configs/mc/bungee_events.toml tests/configs/mc/vertical.disp.toml 400 --keep-trajectories 20
# The sling-suspended platform (4 virtual bodies, 5 lines, RK4 at 1e-4 s for 6 s): ~0.3 s per run.
run_case sling configs/examples/sling_swing.toml configs/examples/sling_swing.disp.toml 40 --keep-trajectories 4 --trajectory-rate 20
# The main job: the HCADS drop (two stages, ten parachutes, dopri5, ~56 s simulated): ~0.3 s per run.
run_case hcads configs/hcads.toml configs/hcads_dispersion.toml 60 --keep-trajectories 20
echo "== summary"
cat "$out/summary.txt"
