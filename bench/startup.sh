#!/usr/bin/env bash
# What a ppsim process costs before and around its work (bench/README.md, "Session 11, start-up"): for each ppsim
# given, in rounds, interleaved: 30 × `ppsim --help`, 10 × `ppsim run configs/hcads.toml -q`, 10 × one run of
# configs/examples/single_canopy_descent.toml; the mean CPU (user + system, bench/cpu_time.py) of each.
# Usage: bench/startup.sh ROUNDS PPSIM [PPSIM ...]   e.g. bench/startup.sh 3 /tmp/base/ppsim build/bin/ppsim
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 2 ] || { echo "usage: bench/startup.sh ROUNDS PPSIM [PPSIM ...]" >&2; exit 2; }
rounds=$1
shift
t=$(mktemp)
trap 'rm -f "$t"' EXIT
mean() {  # count, command... -> mean CPU seconds of the command
  local n=$1 sum=0
  shift
  for _ in $(seq "$n"); do
    local code=0
    bench/cpu_time.py "$t" "$@" || code=$?
    # `ppsim --help` exits 0; anything else failing is not a timing
    [ "$code" -eq 0 ] || { echo "bench/startup.sh: '$*' exited $code" >&2; exit 1; }
    sum=$(awk -v a="$sum" '{print a + $1}' "$t")
  done
  awk -v s="$sum" -v n="$n" 'BEGIN {printf "%.4f", s / n}'
}
echo "== load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%H:%M) UTC; shared libraries: $(for p in "$@"; do ldd "$p" | wc -l; done | tr '\n' ' ')"
for r in $(seq "$rounds"); do
  for p in "$@"; do
    printf "round %d %s: --help %s s, HCADS drop %s s, single canopy %s s\n" "$r" "$p" "$(mean 30 "$p" --help)" \
      "$(mean 10 "$p" run configs/hcads.toml -q)" "$(mean 10 "$p" run configs/examples/single_canopy_descent.toml)"
  done
done
