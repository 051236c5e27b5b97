#!/usr/bin/env bash
# 1 -> 2 rank scaling of `ppsim mc` under MPI (bench/README.md, "MPI: 1 and 2 ranks").
# Usage: bench/mpi_scaling.sh [build dir, default build] [runs, default 60] [repetitions, default 2]
# A study of HCADS runs (configs/hcads.toml with configs/hcads_dispersion.toml, about 0.25 s of CPU per
# run) three ways, each with OMP_NUM_THREADS=1 per process: one process with one thread, one process
# with two OpenMP threads (for reference), and `mpirun -np 2` with one thread per rank. Prints per
# repetition the wall time and the CPU time of the whole job (/usr/bin/time: user + sys of every
# process), the CPU time ppsim reports per compute thread, the load average before the case, and
# checks that the MPI file equals the single process's (h5py, when present). The machine may be shared:
# the CPU-time estimate of the wall time on idle cores (serial CPU + the busiest compute thread) is the
# number other work barely moves; for MPI it is an upper bound (rank 0's main thread, counted as serial,
# dispatches and writes while the ranks compute).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
runs=${2:-60}
reps=${3:-2}
ppsim=$build/bin/ppsim
mpirun=${MPIRUN:-mpirun}
cores=$(getconf _NPROCESSORS_ONLN)
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
args=(mc configs/hcads.toml --dispersions configs/hcads_dispersion.toml --runs "$runs" --seed 1 --keep-trajectories 4
      --progress-seconds 1000)

run_case() {  # name file command...
  local name=$1 file=$2
  shift 2
  for r in $(seq "$reps"); do
    rm -f "$file"
    local load
    load=$(cut -d' ' -f1 /proc/loadavg)
    /usr/bin/time -f "%e %U %S" -o "$out/time.txt" "$@" --out "$file" >"$out/stdout.txt" 2>"$out/stderr.txt" ||
      { cat "$out/stderr.txt" >&2; exit 1; }
    read -r wall user sys <"$out/time.txt"
    # "  CPU: S s serial; per thread a b … s"
    local threads est serial
    serial=$(awk '/^  CPU:/ {print $2}' "$out/stdout.txt")
    threads=$(awk '/^  CPU:/ {s = ""; for (i = 7; i < NF; i++) s = s " " $i; print s}' "$out/stdout.txt")
    est=$(awk '/^  CPU:/ {m = 0; for (i = 7; i < NF; i++) if ($i + 0 > m) m = $i + 0; print $2 + m}' "$out/stdout.txt")
    printf "  %-22s rep %d  load %5s  wall %6.2f s  CPU %6.2f s (all processes)  serial %5.2f s  per compute thread%s s  idle-core estimate %6.2f s\n" \
      "$name" "$r" "$load" "$wall" "$(awk -v u="$user" -v s="$sys" 'BEGIN {print u + s}')" "$serial" "$threads" "$est"
    grep -o 'runs per rank [0-9 ]*' "$out/stdout.txt" | sed 's/^/      /' || true
    echo "${name// /_} $wall $est" >>"$out/results.txt"
  done
}

echo "== ppsim mc, $runs HCADS runs, best of $reps (machine: $cores cores; $(uptime))"
run_case "1 process x 1 thread" "$out/one.h5" "$ppsim" "${args[@]}" --threads 1
run_case "1 process x 2 threads" "$out/omp.h5" "$ppsim" "${args[@]}" --threads 2
run_case "2 ranks x 1 thread" "$out/mpi.h5" "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$ppsim" "${args[@]}" --threads 1
echo "== after: $(uptime)"
if /usr/bin/python3 -c 'import h5py' 2>/dev/null; then
  /usr/bin/python3 - "$out/one.h5" "$out/mpi.h5" <<'PY'
import sys, h5py, numpy as np
a, b = h5py.File(sys.argv[1]), h5py.File(sys.argv[2])
for n in ["inputs/values", "status/code", "outputs/values", "keytimes/time", "keytimes/position"]:
    same = np.array_equal(a[n][()], b[n][()], equal_nan=True)
    print(f"  {n}: {'bit-equal' if same else 'DIFFERENT'} (1 process vs 2 ranks)")
PY
fi
awk '{if (!($1 in w) || $2 < w[$1]) w[$1] = $2; if (!($1 in e) || $3 < e[$1]) e[$1] = $3}
     END {b = "1_process_x_1_thread"; for (k in w) {n = k; gsub("_", " ", n);
          printf "  %-22s best wall %7.2f s (speed-up %.2f), idle-core estimate %6.2f s (speed-up %.2f)\n", n, w[k], w[b] / w[k], e[k], e[b] / e[k]}}' \
  "$out/results.txt" | sort
