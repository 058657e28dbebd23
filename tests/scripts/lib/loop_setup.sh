# Sourced by the loop scripts (tests/scripts/cli_loop*.sh) with their arguments: PATH/TO/tiledem REPO_ROOT.
# Sets $tiledem and $repo, works in a fresh temporary folder (CLI_LOOP_KEEP=DIR: in DIR, kept, to read
# the reports), defines fail(), and runs the simulations on one thread each.
set -euo pipefail
tiledem=$(realpath "$1")
repo=$(realpath "$2")
if [ -n "${CLI_LOOP_KEEP:-}" ]; then tmp=$CLI_LOOP_KEEP; mkdir -p "$tmp"; else tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT; fi
cd "$tmp"
fail() { echo "FAIL: $*" >&2; exit 1; }
export OMP_NUM_THREADS=1
# wait_ok PID...: wait for background runs, failing if any failed (a plain `wait` returns 0 whatever they returned)
wait_ok() { local p; for p in "$@"; do wait "$p" || fail "a background run failed"; done; }
# run_loop OUT ARG...: `tiledem loop ARG... --out OUT` with its wall and CPU time, its output in OUT.log;
# fails (printing the log) if the loop fails
run_loop() {
  local out=$1; shift
  /usr/bin/time -f "%e s wall, %U s user" "$tiledem" loop "$@" --out "$out" > "$out.log" 2>&1 || { cat "$out.log"; fail "the loop $out failed"; }
}
