#!/usr/bin/env bash
# The README's main job: install what is missing, build, run the distributed system (master,
# proxy and slave as separate Fast DDS processes on simulated devices) and the section V
# simulation, and print a readable report. Output lands in out/.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
mkdir -p out
if [ -x build/bin/master_node ] && build/bin/teleop launch --help >/dev/null 2>&1; then
  # Secure by default (docs/security.md): the first launch creates the keystore of the setup in
  # ${XDG_STATE_HOME:-~/.local/state}/teleop/keys/, later ones reuse it.
  echo "== The distributed system: build/bin/teleop launch --duration 10 (config/demo.yaml, DDS Security on)"
  build/bin/teleop launch --duration 10
fi
echo
echo "== Section V of the paper: build/bin/teleop sim figures --out out/section5"
build/bin/teleop sim figures --out out/section5
cat out/section5/report.md
