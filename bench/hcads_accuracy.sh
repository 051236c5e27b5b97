#!/bin/sh
# Key times of the nominal HCADS drop (configs/hcads.toml) with the shipped adaptive integrator (dopri5)
# against the paper's reference, RK4 at h = 1e-4 s (issue 5: within 1 ms), and the wall time of each.
#   bench/hcads_accuracy.sh [--fine] [--ref rk4-output] [--set key=value]... [build-dir]
#     (default build dir: build; needs <dir>/bin/ppsim)
# --ref reuses the output of an earlier `ppsim run` of the rk4 h = 1e-4 variant (the reference takes ~15-45 s);
# --set replaces a [simulation] key of the file for the adaptive run, e.g. --set integrator='"cvode"'
# --set max_step=1e9 (a key absent from the file is added to [simulation]); the run's user time is printed.
# --fine also runs RK4 at h = 5e-5 s, to see which of the two is off when they differ: RK4's error falls
# with h, so a smaller dopri5 - rk4 difference at 5e-5 than at 1e-4 means dopri5 is the closer one.
# Exit status 1 if some key time of dopri5 is more than 1 ms from RK4 at 1e-4 (or missing).
set -eu
fine=0
ref=
sets=
while [ $# -gt 0 ]; do
  case "$1" in
    --fine) fine=1; shift ;;
    --ref) ref=$2; shift 2 ;;
    --set) sets="$sets
$2"; shift 2 ;;
    *) break ;;
  esac
done
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$here/build}/bin/ppsim
cfg=$here/configs/hcads.toml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The adaptive run's file: the shipped one with the --set keys replaced (or added after [simulation]).
cp "$cfg" "$tmp/adaptive.toml"
echo "$sets" | while IFS= read -r kv; do
  [ -n "$kv" ] || continue
  k=${kv%%=*}; v=${kv#*=}
  if grep -q "^$k = " "$tmp/adaptive.toml"; then
    sed -i "s|^$k = .*|$k = $v|" "$tmp/adaptive.toml"
  else
    sed -i "s|^\[simulation\]\$|[simulation]\n$k = $v|" "$tmp/adaptive.toml"
  fi
done
# The same model with the integrator switched to rk4 at step h.
rk4() {
  sed -e 's/^integrator = .*/integrator = "rk4"/' -e '/^rtol = /d' -e '/^atol = /d' -e '/^max_step = /d' \
      -e "s/^step = 1e-4 .*/step = $1/" "$cfg" > "$tmp/rk4_$1.toml"
  grep -q '^integrator = "rk4"' "$tmp/rk4_$1.toml" && grep -q "^step = $1\$" "$tmp/rk4_$1.toml"
  "$bin" run "$tmp/rk4_$1.toml" > "$tmp/rk4_$1.txt"
}
# Key-time rows: "  <name>  <t>  ..." between the "key time" header and "final state".
keys() { sed -n '/key time/,/final state/p' "$1" | awk 'NR>1 && $2 ~ /^[0-9.]+$/ {print $1, $2}'; }
/usr/bin/time -f "%U" -o "$tmp/user" "$bin" run "$tmp/adaptive.toml" > "$tmp/dopri5.txt"
if [ -n "$ref" ]; then cp "$ref" "$tmp/rk4_1e-4.txt"; else rk4 1e-4; fi
keys "$tmp/dopri5.txt" > "$tmp/a"
keys "$tmp/rk4_1e-4.txt" > "$tmp/b"
if [ $fine = 1 ]; then rk4 5e-5; keys "$tmp/rk4_5e-5.txt" > "$tmp/c"; else : > "$tmp/c"; fi
grep 'rtol\|h = ' "$tmp/dopri5.txt" | sed 's/.*lines; /adaptive:      /'
grep 'wall time' "$tmp/dopri5.txt" | sed 's/^ */adaptive:      /'
echo "adaptive:      user time $(cat "$tmp/user") s"
grep 'wall time' "$tmp/rk4_1e-4.txt" | sed 's/^ */rk4 h = 1e-4: /'
[ $fine = 1 ] && grep 'wall time' "$tmp/rk4_5e-5.txt" | sed 's/^ */rk4 h = 5e-5: /'
awk -v fine=$fine '
  FILENAME == ARGV[1] { ref[$1] = $2; next }
  FILENAME == ARGV[2] { fin[$1] = $2; next }
  FNR == 1 { printf "%-20s %12s %12s %14s", "key time", "adaptive [s]", "rk4 1e-4 [s]", "d - rk4 [ms]"
             if (fine) printf " %14s", "d - rk4/2 [ms]"; printf "\n"; worst = 0 }
  !($1 in ref) { printf "%-20s %12.6f %12s\n", $1, $2, "not reached"; worst = 1e9; wn = $1; next }
  { d = ($2 - ref[$1]) * 1000; ad = d < 0 ? -d : d; if (ad > worst) { worst = ad; wn = $1 }
    printf "%-20s %12.6f %12.6f %14.3f", $1, $2, ref[$1], d
    if (fine) { if ($1 in fin) printf " %14.3f", ($2 - fin[$1]) * 1000; else printf " %14s", "-" }
    printf "\n" }
  END { printf "largest |adaptive - rk4(1e-4)|: %.3f ms (%s)\n", worst, wn; exit worst > 1.0 ? 1 : 0 }' \
  "$tmp/b" "$tmp/c" "$tmp/a"
