#!/usr/bin/env bash
# Build the whole project with AddressSanitizer + UndefinedBehaviorSanitizer (GCC, -O1 -g1, asserts
# on) into ./build-asan and run the whole test suite there (CI runs this after tools/test.sh).
# Any sanitizer report aborts the test that triggered it, so the suite fails.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DTILEDEM_SANITIZE=ON >/dev/null
cmake --build build-asan -j"$(nproc)"
cd build-asan
# Leaks are reported too (LeakSanitizer, on with ASan on Linux); UB stops the program with a stack.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Leaks inside Debian's assimp are not ours to fix (see the file)
export LSAN_OPTIONS=suppressions=$PWD/../tests/lsan.supp
# The loop script runs a lighter pipeline here and checks completion, not verdicts (tests/scripts/cli_loop.sh)
export TILEDEM_SANITIZED=1
ctest --output-on-failure -j"$(nproc)" --timeout 1800
