#!/bin/bash
# ctest Install.PkgConfigCore: the core consumer (core_consumer/passive_decay.cpp) compiled and
# linked with nothing but `pkg-config teleop-core` of the install tree, then run; and the example
# device plugin (tests/device_plugin_example) compiled with `pkg-config teleop-device-plugin`.
# Usage: pkg_config_test.sh PREFIX LIBDIR CXX SOURCE_DIR WORK
set -euo pipefail
prefix=$1 libdir=$2 cxx=$3 src=$4 work=$5
rm -rf "$work" && mkdir -p "$work"
export PKG_CONFIG_PATH=$prefix/$libdir/pkgconfig
pkg-config --exists --print-errors teleop-core teleop-device-plugin
echo "teleop-core $(pkg-config --modversion teleop-core): $(pkg-config --cflags --libs teleop-core)"
# shellcheck disable=SC2046  # pkg-config's flags are words.
"$cxx" -std=c++17 -O2 "$src/tests/install/core_consumer/passive_decay.cpp" -o "$work/passive_decay" \
  $(pkg-config --cflags --libs teleop-core)
"$work/passive_decay"
# shellcheck disable=SC2046
cc -std=c99 -Wall -Wextra -Werror -fPIC -shared -fvisibility=hidden \
  "$src/tests/device_plugin_example/example_device.c" -o "$work/libexample_device.so" \
  $(pkg-config --cflags teleop-device-plugin) -lm
nm -D "$work/libexample_device.so" | grep -q " T teleop_device_plugin_entry" ||
  { echo "FAIL: the plugin exports no teleop_device_plugin_entry"; exit 1; }
echo "pkg-config consumers built and ran"
