#!/usr/bin/env bash
# The unit tests (core, configuration, simulation: no DDS) built with -DTELEOP_SANITIZE=ON
# (address + undefined behaviour, any report fails the test) into build-asan/.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh >/dev/null
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTELEOP_SANITIZE=ON \
  -DTELEOP_BUILD_DDS=OFF -DTELEOP_BUILD_BENCH=OFF ${TELEOP_CMAKE_ARGS:-}
cmake --build build-asan -j "$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" --timeout 600
