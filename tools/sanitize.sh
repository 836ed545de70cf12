#!/usr/bin/env bash
# The unit tests (core, configuration, simulation: no DDS) built with -DTELEOP_SANITIZE=ON
# (address + undefined behaviour, any report fails the test) into build-asan/.
#   tools/sanitize.sh          every unit test without DDS
#   tools/sanitize.sh --core   only the core's tests (the supervisors, passivity, engine: the pure
#                              safety logic), as CI runs them (.ci/run): a few minutes on 2 cores
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh >/dev/null
jobs=$(nproc 2>/dev/null || echo 2)
launcher=()
if command -v ccache >/dev/null 2>&1; then  # As tools/setup.sh does.
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
  # RelWithDebInfo compiles with -g, for which ccache hashes the build folder's absolute path
  # unless told not to: clones in other folders would never share the entries.
  export CCACHE_NOHASHDIR=1
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTELEOP_SANITIZE=ON \
  -DTELEOP_BUILD_DDS=OFF -DTELEOP_BUILD_BENCH=OFF "${launcher[@]}" ${TELEOP_CMAKE_ARGS:-}
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
if [ "${1:-}" = "--core" ]; then
  cmake --build build-asan -j "$jobs" --target core_tests
  failed=0
  for source in tests/core/*_test.cpp; do
    test=build-asan/tests/$(basename "$source" .cpp)
    echo "sanitize: $(basename "$test")"
    "$test" --gtest_brief=1 || failed=1
  done
  exit $failed
fi
cmake --build build-asan -j "$jobs"
ctest --test-dir build-asan --output-on-failure -j "$jobs" --timeout 600
