#!/bin/bash
# `tiledem bench` on a small bed (100 granules) prints the bed line, the table and the final-state
# fingerprint, the same for every repetition and thread count. Most of its time (10-20 s) is building
# the settled bed; the bed cache goes to a temporary folder. Then a tiny pour written as a LAMMPS data
# file and timed from it, and a malformed data file refused naming its line.
# Usage: cli_bench.sh PATH/TO/tiledem REPO_ROOT
set -euo pipefail
tiledem=$(realpath "$1")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export XDG_CACHE_HOME="$tmp/cache"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$tiledem" bench --granules 100 --steps 50 --threads 1,2 --repeats 2 > "$tmp/bench.txt" 2>&1 ||
  { cat "$tmp/bench.txt"; fail "bench failed"; }
grep -Eq "^settled bed: [0-9]+ granules, [0-9.]+ contacts per granule at the start, [0-9.]+ after the first repetition, [0-9]+ bytes per granule" \
  "$tmp/bench.txt" || { cat "$tmp/bench.txt"; fail "no bed line"; }
grep -Eq "^threads +particle-steps/s +speed-up +neighbour share +builds/1000 st +per CPU second" "$tmp/bench.txt" ||
  { cat "$tmp/bench.txt"; fail "no table header"; }
grep -Eq "^1 +[0-9.e+]+ +1.00 " "$tmp/bench.txt" || { cat "$tmp/bench.txt"; fail "no 1-thread row"; }
grep -Eq "^2 +[0-9.e+]+ +[0-9.]+ " "$tmp/bench.txt" || { cat "$tmp/bench.txt"; fail "no 2-thread row"; }
grep -Eq "^final state fingerprint [0-9a-f]{16}: the same after every repetition and thread count$" "$tmp/bench.txt" ||
  { cat "$tmp/bench.txt"; fail "no fingerprint line, or the states differ"; }
"$tiledem" bench --threads 0 > /dev/null 2>&1 && fail "--threads 0 was accepted"

# The pour, written as a data file, then timed from it
"$tiledem" bench --pour --granules 300 --steps 100 --threads 1 --repeats 1 --write-data "$tmp/pour.data" > "$tmp/pour.txt" 2>&1 ||
  { cat "$tmp/pour.txt"; fail "bench --pour failed"; }
grep -Eq "^pour: 300 granules, 0.000 contacts per granule at the start" "$tmp/pour.txt" || { cat "$tmp/pour.txt"; fail "no pour line"; }
grep -q "^Atoms # sphere" "$tmp/pour.data" || fail "no Atoms section in the data file"
"$tiledem" bench --data "$tmp/pour.data" --steps 100 --threads 1 --repeats 1 > "$tmp/data.txt" 2>&1 ||
  { cat "$tmp/data.txt"; fail "bench --data failed"; }
grep -Eq "pour.data: 300 granules" "$tmp/data.txt" || { cat "$tmp/data.txt"; fail "no data-file bed line"; }
# A malformed line: exit status 2, the message names file and line
sed 's/^5 1 \([0-9.e-]*\) 2000 .*/5 1 \1 2000 0.01 0.01/' "$tmp/pour.data" > "$tmp/bad.data"
line=$(grep -n "^5 1 .* 2000 0.01 0.01$" "$tmp/bad.data" | cut -d: -f1)
[[ -n $line ]] || fail "could not make the malformed file"
set +e
"$tiledem" bench --data "$tmp/bad.data" --steps 10 --threads 1 --repeats 1 > "$tmp/bad.txt" 2>&1
rc=$?
set -e
[[ $rc == 2 ]] || { cat "$tmp/bad.txt"; fail "malformed data file: exit status $rc, not 2"; }
grep -q "bad.data:$line: an atom_style sphere line has 7 or 10 columns" "$tmp/bad.txt" || { cat "$tmp/bad.txt"; fail "no file:line message"; }
"$tiledem" bench --pour --data "$tmp/pour.data" > /dev/null 2>&1 && fail "--pour with --data was accepted"
echo "ok: bench"
