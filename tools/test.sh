#!/usr/bin/env bash
# The README's test command: install what is missing, build, run every test (ctest).
# Every test runs inside a private network namespace that has only loopback (unshare --net), so
# no DDS traffic, multicast discovery included, can leave the machine. Where no such namespace can
# be made (not root and no user namespaces), the tests that use DDS are skipped, and said so.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
jobs=$(nproc 2>/dev/null || echo 2)
# A failing test is run up to twice more: the multi-process tests time real processes on a shared
# 2-core VM whose scheduling latency varies by a factor of several from one minute to the next.
# Their bounds hold on a machine at load ~9; the exact timing is asserted in process
# (tests/sim/lockstep_test.cpp, the supervisors' unit tests). A test must still pass once; a real
# defect fails all three runs.
ctest_args=(--test-dir build --output-on-failure -j "$jobs" --timeout 300 --repeat until-pass:3 "$@")

isolate=()
if [ "$(id -u)" -eq 0 ] && unshare --net true 2>/dev/null; then
  isolate=(unshare --net)
elif unshare --net --map-root-user true 2>/dev/null; then
  isolate=(unshare --net --map-root-user)
fi
if [ ${#isolate[@]} -gt 0 ]; then
  # lo up with multicast: Fast DDS discovery works inside, and nothing else exists to reach.
  "${isolate[@]}" bash -c 'ip link set lo up && ip link set lo multicast on && exec ctest "$@"' \
    ctest "${ctest_args[@]}"
else
  echo "test: cannot create a private network namespace (unshare --net): the DDS tests" \
       "(label 'integration') are SKIPPED; run as root to include them" >&2
  ctest "${ctest_args[@]}" -LE integration
fi
