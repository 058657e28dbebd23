#!/usr/bin/env bash
# Build the libFuzzer targets (clang, AddressSanitizer + UBSan) into ./build-fuzz and fuzz each one:
#   fuzz_case  the case-file parser (YAML text -> CaseConfig or CaseError)
#   fuzz_mesh  the mesh loader and checker (file bytes -> TriMesh or MeshError, then check_and_repair)
#   fuzz_checkpoint  the checkpoint loader (edits of a tiny run's checkpoint -> a restart or ConfigError)
# Usage: tools/fuzz.sh [SECONDS per target, default 60]      (CI runs it with 30)
# Seeds: the repository's case files and small meshes; what the fuzzer finds new is kept in
# build-fuzz/corpus/ for the next run. A crash, a hang (> 20 s on one input) or a leak leaves its
# input in build-fuzz/artifacts/ and fails the script; re-run one input with
#   build-fuzz/tests/fuzz/fuzz_case FILE      (or fuzz_mesh FILE)
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
tools/install-deps.sh
cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DTILEDEM_FUZZ=ON -DTILEDEM_TESTS=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_case fuzz_mesh fuzz_checkpoint

b=build-fuzz
mkdir -p $b/corpus/case $b/corpus/mesh $b/corpus/checkpoint $b/seeds/case $b/seeds/mesh $b/seeds/checkpoint $b/artifacts
# the bad-input corpus (tests/inputs/bad) too: each one is refused by the loader or the run
cp cases/*.yaml cases/examples/*.yaml tests/inputs/bad/*.yaml $b/seeds/case/
# Mesh seeds: the first byte picks the extension the bytes are saved under (0 stl, 1 obj, 2 ply, 3 off)
for f in assets/meshes/box_cavity.stl assets/meshes/feed_shoe.stl assets/meshes/flat_plate.stl \
         assets/meshes/hatch.stl tests/fuzz/seeds/tetra_ascii.stl; do
  { printf '\x00'; cat "$f"; } > "$b/seeds/mesh/$(basename "$f")"
done
{ printf '\x01'; cat tests/fuzz/seeds/cube.obj; } > $b/seeds/mesh/cube.obj
{ printf '\x02'; cat tests/fuzz/seeds/cube.ply; } > $b/seeds/mesh/cube.ply
{ printf '\x02'; cat tests/fuzz/seeds/cube_binary.ply; } > $b/seeds/mesh/cube_binary.ply
{ printf '\x03'; cat tests/fuzz/seeds/cube.off; } > $b/seeds/mesh/cube.off
# Checkpoint seeds (see tests/fuzz/fuzz_checkpoint.cpp): mode byte, then 5-byte edits (offset, XOR byte)
printf '\x00' > $b/seeds/checkpoint/unchanged
printf '\x00\x40\x00\x00\x00\x01' > $b/seeds/checkpoint/payload_flip
printf '\x00\x00\x02\x00\x00\xff\x10\x03\x00\x00\x80' > $b/seeds/checkpoint/payload_two_edits
printf '\x01\x20\x00\x00\x00\x04' > $b/seeds/checkpoint/sealed_flip
printf '\x02TILEDEM-CKPT-04\x00' > $b/seeds/checkpoint/raw_header
# The fuzzer's find of 2026-12: an edit that made an array length of gigabytes (it ran out of memory)
printf '\x2d\xbe\xa2\x43\x5d\x4b\x50\x30\x2d\x00' > $b/seeds/checkpoint/oom_array_length
# Dictionary for the case parser: every key of the schema ("key:"), from the generated reference
grep -oE '^\| `[^`]+`' docs/case-file.md | sed -E 's/^\| `//; s/`$//' | grep -v '^_' |
  sed -E 's/.*\.//; s/\[\]//g' | sort -u | awk 'NF { printf "\"%s:\"\n", $0 }' > $b/case.dict

opts=(-seed=1 -max_total_time="$secs" -timeout=20 -rss_limit_mb=2048 -print_final_stats=1
      -artifact_prefix=$b/artifacts/)
# A small quarantine: ASan's default (256 MB of freed memory kept back) plus its allocator caches
# grow a long run past the RSS limit without any leak.
export ASAN_OPTIONS=detect_leaks=1:quarantine_size_mb=16
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Leaks inside assimp itself are not ours to fix (see the file)
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp
echo "fuzz_case for ${secs} s"
$b/tests/fuzz/fuzz_case "${opts[@]}" -max_len=8192 -dict=$b/case.dict $b/corpus/case $b/seeds/case
echo "fuzz_mesh for ${secs} s"
$b/tests/fuzz/fuzz_mesh "${opts[@]}" -max_len=16384 $b/corpus/mesh $b/seeds/mesh
echo "fuzz_checkpoint for ${secs} s"
$b/tests/fuzz/fuzz_checkpoint "${opts[@]}" -max_len=4096 $b/corpus/checkpoint $b/seeds/checkpoint
echo "fuzz: no crash, hang, leak or sanitizer report"
