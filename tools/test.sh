#!/usr/bin/env bash
# Install what is needed, build, and run the whole test suite (this is what CI runs).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
tools/build.sh
cd build
ctest --output-on-failure -j"$(nproc)" --timeout 900
