#!/usr/bin/env bash
# The single-canopy case of issue 15 (configs/examples/single_canopy_descent.toml, bench/README.md,
# "Outputs and the single-canopy case"): the 200-run study on 1 thread with --keep-trajectories none, the
# default (100) and all, and what a kept trajectory costs; then one `ppsim run` with the config's dopri5
# against rk4 at h = 1e-4 s, and the difference of their landing times (goal <= 0.05 s).
# Usage: bench/single_canopy.sh [build dir, default build] [repetitions, default 3]
# MAX_STEP=1000 bench/single_canopy.sh sets simulation.max_step in the copy of the config that is run (for a
# ppsim whose dopri5 still caps the step by default). COMPRESSION=rle (or none, deflate) passes
# --compression to ppsim mc (unset: the ppsim's default, for a ppsim without the option too).
# Compute is user + system CPU time (bench/cpu_time.py: getrusage, to the microsecond; /usr/bin/time's 10 ms
# steps were ±0.05 ms a run here), best of the repetitions: on a shared machine the wall time also counts the
# waits for a core.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
reps=${2:-3}
ppsim=$build/bin/ppsim
runs=200
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cfg=$out/single.toml
disp=configs/examples/single_canopy_descent.disp.toml
if [ -n "${MAX_STEP:-}" ]; then
  sed "s/^\[simulation\]$/[simulation]\nmax_step = $MAX_STEP/" configs/examples/single_canopy_descent.toml >"$cfg"
else
  cp configs/examples/single_canopy_descent.toml "$cfg"
fi

echo "== ppsim mc, $runs runs, 1 thread, best of $reps (machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
declare -A cpu size
for keep in none 100 all; do
  cpu[$keep]=1e9
  for r in $(seq "$reps"); do
    rm -f "$out/study.h5"
    bench/cpu_time.py "$out/time.txt" "$ppsim" mc "$cfg" --dispersions "$disp" --runs "$runs" --seed 1 \
      --out "$out/study.h5" --threads 1 --keep-trajectories "$keep" --progress-seconds 1000 \
      ${COMPRESSION:+--compression "$COMPRESSION"}
    c=$(cat "$out/time.txt")
    cpu[$keep]=$(awk -v a="${cpu[$keep]}" -v b="$c" 'BEGIN {print (b < a) ? b : a}')
  done
  size[$keep]=$(stat -c %s "$out/study.h5")
  printf "  keep %-4s  %6.3f s CPU  %6.3f ms per run  file %9d bytes\n" "$keep" "${cpu[$keep]}" \
    "$(awk -v c="${cpu[$keep]}" -v n="$runs" 'BEGIN {print 1000 * c / n}')" "${size[$keep]}"
done
for keep in 100 all; do
  kept=$([ "$keep" = all ] && echo "$runs" || echo "$keep")
  awk -v k="$keep" -v kept="$kept" -v a="${cpu[$keep]}" -v b="${cpu[none]}" -v sa="${size[$keep]}" -v sb="${size[none]}" \
    -v n="$runs" 'BEGIN {printf "  keep %-4s: a kept trajectory costs %.3f ms of compute (the run alone %.3f ms: ratio %.2f) and %.1f kB of file\n", k, 1000 * (a - b) / kept, 1000 * b / n, (a - b) / kept / (b / n), (sa - sb) / kept / 1000}'
done

echo "== ppsim run: the config's integrator against rk4 at h = 1e-4 s"
sed -e 's/^integrator = "dopri5"/integrator = "rk4"\nstep = 1e-4/' -e '/^rtol *=/d' -e '/^atol *=/d' -e '/^max_step *=/d' "$cfg" >"$out/rk4.toml"
landing() {  # config -> "t_impact cpu_seconds summary-line"
  /usr/bin/time -f "%U %S" -o "$out/time.txt" "$ppsim" run "$1" >"$out/run.txt"
  local t c
  t=$(awk '$1 == "impact" {print $2}' "$out/run.txt")
  c=$(awk '{print $1 + $2}' "$out/time.txt")
  echo "$t $c"
  grep "simulated" "$out/run.txt" >&2
}
read -r t5 c5 < <(landing "$cfg")
read -r t4 c4 < <(landing "$out/rk4.toml")
awk -v a="$t5" -v b="$t4" -v ca="$c5" -v cb="$c4" 'BEGIN {d = a - b; if (d < 0) d = -d;
  printf "  landing: dopri5 %.6f s (%.3f s CPU), rk4 h = 1e-4 %.6f s (%.3f s CPU): difference %.2e s (goal <= 0.05 s: %s)\n",
  a, ca, b, cb, d, d <= 0.05 ? "met" : "NOT MET"}'
