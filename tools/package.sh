#!/usr/bin/env bash
# Builds the Debian packages (CPack, cmake/TeleopInstall.cmake; docs/install.md):
#   teleop_<version>_<arch>.deb      programs, device plugin, configurations, page, IDL, docs
#   teleop-dev_<version>_<arch>.deb  headers, static libraries, find_package(teleop), pkg-config
# Usage: tools/package.sh [--check-fresh-root] [BUILD_DIR [OUT_DIR]]
#   no BUILD_DIR: configures build-package/ as released (prefix /usr, no tests, no benchmarks,
#                 so no `teleop bench`), builds it and packs it into OUT_DIR (default out/package).
#   BUILD_DIR:    packs that build as it is (it must be built); ctest Install.Deb does this.
#   --check-fresh-root: then makes a fresh Debian 12 root from the archive (mmdebstrap, as root;
#                 needs Debian's mirror, ~4 min), installs the teleop package there with apt and
#                 runs `teleop sim step` in it, then `teleop launch` of the installed demo.yaml
#                 for 3 s in a private network namespace of that root (iproute2 added to bring
#                 its loopback up; DDS Security on, the launch's default).
# Then: sudo apt install ./out/package/teleop_*.deb
set -euo pipefail
cd "$(dirname "$0")/.."
fresh_root=0
if [ "${1:-}" = --check-fresh-root ]; then
  fresh_root=1
  shift
fi
build=${1:-}
out=${2:-out/package}
if [ -z "$build" ]; then
  build=build-package
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr \
    -DTELEOP_BUILD_TESTS=OFF -DTELEOP_BUILD_BENCH=OFF ${TELEOP_CMAKE_ARGS:-}
  cmake --build "$build" -j "$(nproc 2>/dev/null || echo 2)"
fi
[ -f "$build/CPackConfig.cmake" ] || { echo "package: $build is not a configured build" >&2; exit 1; }
command -v dpkg-shlibdeps >/dev/null ||
  { echo "package: dpkg-shlibdeps missing: apt-get install dpkg-dev" >&2; exit 1; }
mkdir -p "$out"
out=$(cd "$out" && pwd)
cpack --config "$build/CPackConfig.cmake" -B "$out/_cpack" > "$out/cpack.log" 2>&1 ||
  { cat "$out/cpack.log" >&2; exit 1; }
mv "$out"/_cpack/*.deb "$out/"
rm -rf "$out/_cpack"
for deb in "$out"/*.deb; do
  echo "package: $deb"
  dpkg-deb --field "$deb" Package Version Depends | sed 's/^/  /'
done

if [ $fresh_root -eq 1 ]; then
  command -v mmdebstrap >/dev/null ||
    { echo "package: mmdebstrap missing: apt-get install mmdebstrap" >&2; exit 1; }
  deb=$(ls "$out"/teleop_*.deb)
  root=$(mktemp -d)
  chmod 755 "$root"  # apt in the root downloads as _apt
  trap 'rm -rf "$root"' EXIT
  mmdebstrap --variant=apt \
    --customize-hook="copy-in $deb /tmp" \
    --customize-hook='chroot "$1" env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends /tmp/'"$(basename "$deb")" \
    --customize-hook='chroot "$1" sh -c "cd /tmp && teleop sim step --duration 1 --csv step.csv && test \$(wc -l < step.csv) -gt 900 && master_node --help > /dev/null"' \
    --customize-hook='chroot "$1" unshare --net sh -c "ip link set lo up && ip link set lo multicast on && cd /tmp && teleop launch /usr/share/teleop/config/demo.yaml --duration 3 > launch.txt 2>&1; code=\$?; cat launch.txt; exit \$code"' \
    --include=iproute2 \
    bookworm "$root/root"
  echo "package: $(basename "$deb") installed with apt in a fresh Debian 12 root; teleop sim step and" \
    "a secure teleop launch of the installed demo.yaml ran"
fi
