#!/bin/bash
# `tiledem bench` on a small bed (100 granules) prints the bed line, the table and the final-state
# fingerprint, the same for every repetition and thread count. Most of its time (10-20 s) is building
# the settled bed; the bed cache goes to a temporary folder.
# Usage: cli_bench.sh PATH/TO/tiledem REPO_ROOT
set -euo pipefail
tiledem=$(realpath "$1")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export XDG_CACHE_HOME="$tmp/cache"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$tiledem" bench --granules 100 --steps 50 --threads 1,2 --repeats 2 > "$tmp/bench.txt" 2>&1 ||
  { cat "$tmp/bench.txt"; fail "bench failed"; }
grep -Eq "^bed: [0-9]+ granules, [0-9.]+ contacts per granule, packing fraction [0-9.]+, [0-9]+ bytes per granule" \
  "$tmp/bench.txt" || { cat "$tmp/bench.txt"; fail "no bed line"; }
grep -Eq "^threads +particle-steps/s +speed-up +LAMMPS reference +ratio" "$tmp/bench.txt" || fail "no table header"
grep -Eq "^1 +[0-9.e+]+ +1.00 " "$tmp/bench.txt" || { cat "$tmp/bench.txt"; fail "no 1-thread row"; }
grep -Eq "^2 +[0-9.e+]+ +[0-9.]+ " "$tmp/bench.txt" || { cat "$tmp/bench.txt"; fail "no 2-thread row"; }
grep -Eq "^final state fingerprint [0-9a-f]{16}: the same after every repetition and thread count$" "$tmp/bench.txt" ||
  { cat "$tmp/bench.txt"; fail "no fingerprint line, or the states differ"; }
"$tiledem" bench --threads 0 > /dev/null 2>&1 && fail "--threads 0 was accepted"
echo "ok: bench"
