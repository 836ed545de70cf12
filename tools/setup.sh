#!/usr/bin/env bash
# Installs the Debian 12 packages that are missing (apt-get update first; sudo when not root),
# then configures and builds into build/ (every executable in build/bin). Safe to run twice.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  zlib1g-dev libzstd-dev liblz4-dev libwebsocketpp-dev libasio-dev chromium
  cyclonedds-dev cyclonedds-tools
  python3 python3-matplotlib python3-yaml procps iproute2 clang-format ccache
)
# Node and npm for the checks with the reference JavaScript libraries: Debian's, unless a node
# with its npm is already there (e.g. NodeSource's nodejs, which bundles npm and conflicts with
# Debian's npm package).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi
missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing missing Debian packages: ${missing[*]}"
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then
    if ! command -v sudo >/dev/null 2>&1; then
      echo "setup: not root and no sudo: install as root: apt-get install ${missing[*]}" >&2
      exit 1
    fi
    sudo_cmd=(sudo)
  fi
  "${sudo_cmd[@]}" apt-get update
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
    "${missing[@]}"
fi

# Node checks of our files with the reference libraries (tools/js/package-lock.json; nothing is
# fetched when the tests run).
# Again whenever the lockfile changed since the last install.
if [ ! -f tools/js/node_modules/.package-lock.json ] ||
   [ tools/js/package-lock.json -nt tools/js/node_modules/.package-lock.json ]; then
  (cd tools/js && npm ci --no-audit --no-fund)
fi

jobs=$(nproc 2>/dev/null || echo 2)
# ccache (Debian's) keeps the compiled objects in ~/.cache/ccache: a second clone or a clean
# build of the same sources compiles only what changed. CCACHE_BASEDIR makes the paths below the
# clone relative, so that clones in different folders share the entries.
launcher=()
if command -v ccache >/dev/null 2>&1; then
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" ${TELEOP_CMAKE_ARGS:-}
cmake --build build -j "$jobs"
