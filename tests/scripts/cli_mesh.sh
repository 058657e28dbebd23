#!/bin/bash
# `tiledem mesh check` and `tiledem mesh sdf` (built, then read from the cache) print what they promise.
# Usage: cli_mesh_bench.sh PATH/TO/tiledem REPO_ROOT
set -euo pipefail
tiledem=$(realpath "$1")
root=$(realpath "$2")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export XDG_CACHE_HOME="$tmp/cache"
cd "$tmp"
fail() { echo "FAIL: $*" >&2; exit 1; }

# mesh check: the report of a closed asset
"$tiledem" mesh check "$root/assets/meshes/cylinder_die.stl" > check.txt
grep -q "closed, 514 vertices, 1024 triangles" check.txt || { cat check.txt; fail "mesh check report"; }
grep -q "repairs: none needed" check.txt || fail "mesh check should need no repair"
# in millimetres: the scale is applied
"$tiledem" mesh check "$root/assets/meshes/flat_plate.stl" --scale 1000 > mm.txt
grep -q "size: 100 x 100 x 5 m" mm.txt || { cat mm.txt; fail "--scale"; }

# mesh sdf: built, then from the cache, with memory and active voxels
"$tiledem" mesh sdf "$root/assets/meshes/flat_plate.stl" --voxel 0.001 --band 4 --cache "$tmp/sdf" > sdf1.txt
grep -q "^built in" sdf1.txt || { cat sdf1.txt; fail "the first mesh sdf should build"; }
grep -q "active voxels: [1-9]" sdf1.txt || fail "active voxels"
grep -q "memory: [0-9.]* MiB" sdf1.txt || fail "memory"
"$tiledem" mesh sdf "$root/assets/meshes/flat_plate.stl" --voxel 0.001 --band 4 --cache "$tmp/sdf" > sdf2.txt
grep -q "^read from the cache" sdf2.txt || { cat sdf2.txt; fail "the second mesh sdf should read the cache"; }
[ "$(ls "$tmp"/sdf/sdf_*.vdb | wc -l)" = 1 ] || fail "one cache file expected"

echo "ok: mesh check and mesh sdf"
