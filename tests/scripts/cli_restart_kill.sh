#!/bin/bash
# `tiledem run` killed with SIGKILL after a checkpoint, then `--restart`: the outputs left by the kill
# are readable (the .pvd and its frames by VTK, the CSV by its rows), and the continued run ends
# bit-identical to an uninterrupted one (CSV rows, .pvd files and every VTK frame, byte for byte).
# Usage: cli_restart_kill.sh PATH/TO/tiledem REPO_ROOT
set -euo pipefail
tiledem=$(realpath "$1")
root=$(realpath "$2")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export XDG_CACHE_HOME="$tmp/cache"
fail() { echo "FAIL: $*" >&2; exit 1; }

# 300 granules poured into a 6 mm box in batches, settled, pressed once by a servo punch, struck off
cat > "$tmp/case.yaml" <<'EOF'
materials:
  - {name: granule, density_kg_m3: 1650}
  - {name: steel}
pairs:
  - {materials: [granule, granule], kn_N_m: 400, restitution: 0.5, friction: 0.5, rolling_friction: 0.1}
  - {materials: [granule, steel], kn_N_m: 400, restitution: 0.5, friction: 0.3}
sieve: {sizes_m: [0.0006, 0.0008], passing_percent: [0, 100]}
sources:
  - {name: feed, material: granule, lo_m: [0.0005, 0.0005, 0.0025], hi_m: [0.0055, 0.0055, 0.0075], count: 300,
     velocity_m_s: [0, 0, -0.1]}
walls:
  - {name: box, kind: box, material: steel, lo_m: [0, 0, 0], hi_m: [0.006, 0.006, 0.02], open_top: true}
  - name: punch
    kind: plane
    material: steel
    point_m: [0, 0, 0.0085]
    normal: [0, 0, -1]
    pressure_area_m2: 3.6e-5
    motion: {kind: servo, direction: [0, 0, -1], speed_m_s: 0.2, target_high_Pa: 200, target_low_Pa: 20, cycles: 1}
stages:
  - {name: fill, kind: fill, sources: [feed], max_duration_s: 0.04}
  - {name: settle, kind: settle, ke_per_granule_J: 1.0e-11, max_duration_s: 0.03}
  - {name: press, kind: compress, walls: [punch], max_duration_s: 0.05}
  - {name: strike, kind: strike_off, strike_height_m: 0.0025}
output: {dir: unused, vtk_every_s: 0.005, csv_every_s: 0.0005, checkpoint_every_s: 0.01}
domain: {lo_m: [-0.001, -0.001, -0.001], hi_m: [0.007, 0.007, 0.02]}
EOF

# The uninterrupted run
"$tiledem" run "$tmp/case.yaml" --out "$tmp/a" --threads 1 --no-plots > "$tmp/a.log" 2>&1 ||
  { cat "$tmp/a.log"; fail "the uninterrupted run failed"; }

# The same run, killed -9 as soon as a checkpoint exists (it keeps running a little past it)
"$tiledem" run "$tmp/case.yaml" --out "$tmp/b" --threads 1 --no-plots > "$tmp/b1.log" 2>&1 &
pid=$!
for _ in $(seq 1 1200); do
  [ -f "$tmp/b/checkpoint.state" ] && break
  kill -0 "$pid" 2> /dev/null || break
  sleep 0.01
done
sleep 0.05  # let it write rows and frames past the checkpoint, which the restart must drop
kill -9 "$pid" 2> /dev/null && echo "killed -9 after the first checkpoint" || echo "note: the run ended before the kill"
wait "$pid" 2> /dev/null || true
[ -f "$tmp/b/checkpoint.state" ] || fail "no checkpoint was written"

# What the kill left is readable
/usr/bin/python3 "$root/tests/app/read_vtk.py" "$tmp/b/granules.pvd" > "$tmp/pvd.json" ||
  fail "granules.pvd left by the kill does not read back"
/usr/bin/python3 "$root/tests/app/read_vtk.py" "$tmp/b/walls.pvd" > /dev/null || fail "walls.pvd does not read back"
head -1 "$tmp/b/timeseries.csv" | grep -q '^t_s,step,granules,' || fail "the CSV header is damaged"

# Continue, and compare with the uninterrupted run byte for byte
"$tiledem" run "$tmp/case.yaml" --out "$tmp/b" --threads 1 --no-plots --restart > "$tmp/b2.log" 2>&1 ||
  { cat "$tmp/b2.log"; fail "the restart failed"; }
grep -q "restarting from" "$tmp/b2.log" || fail "the restart did not say where it continued from"
cmp "$tmp/a/timeseries.csv" "$tmp/b/timeseries.csv" || fail "timeseries.csv differs after the restart"
cmp "$tmp/a/granules.pvd" "$tmp/b/granules.pvd" || fail "granules.pvd differs"
cmp "$tmp/a/walls.pvd" "$tmp/b/walls.pvd" || fail "walls.pvd differs"
n=0
for f in "$tmp"/a/granules_*.vtp "$tmp"/a/walls_*.vtp; do
  cmp "$f" "$tmp/b/$(basename "$f")" || fail "$(basename "$f") differs"
  n=$((n + 1))
done
[ "$(ls "$tmp"/b/granules_*.vtp | wc -l)" = "$(ls "$tmp"/a/granules_*.vtp | wc -l)" ] || fail "frame counts differ"
grep -q '"status": "completed"' "$tmp/b/summary.json" || fail "summary.json of the restarted run is not completed"
steps_a=$(grep -m1 '"steps"' "$tmp/a/summary.json")
steps_b=$(grep -m1 '"steps"' "$tmp/b/summary.json")
[ "$steps_a" = "$steps_b" ] || fail "step counts differ: $steps_a vs $steps_b"
echo "ok: restart after kill -9 is bit-identical ($n VTK files, $(wc -l < "$tmp/a/timeseries.csv") CSV lines)"
