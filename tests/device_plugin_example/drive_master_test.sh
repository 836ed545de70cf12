#!/bin/bash
# ctest DevicePlugin.DrivesMasterNode: master_node with the plugin built out of tree
# (DevicePlugin.OutOfTreeBuild) as its device, closed over DDS by proxy_node for 4 s. Passes when
# the master loaded the plugin, adopted the proxy as command source and rendered its commands,
# and both nodes exited 0. Run it in a private network namespace (docs: common brief).
# Usage: drive_master_test.sh BIN_DIR WORK_DIR
set -u
bin=$1
work=$2
plugin=$work/build/libexample_device.so
[ -f "$plugin" ] || { echo "no plugin at $plugin (run DevicePlugin.OutOfTreeBuild first)"; exit 1; }
cfg=$work/drive.yaml
cat > "$cfg" <<YAML
dds: {domain: 77, namespace: device_plugin_test}
master: {device: plugin, device_plugin: $plugin}
operator: {type: zero}
initial_position: [0.01, 0.0, 0.0]
YAML
"$bin/proxy_node" -c "$cfg" --duration 5 > "$work/proxy.log" 2>&1 &
proxy=$!
"$bin/master_node" -c "$cfg" --duration 4 > "$work/master.log" 2>&1
master_rc=$?
wait $proxy
proxy_rc=$?
cat "$work/master.log"
fail=0
[ $master_rc -eq 0 ] || { echo "FAIL: master_node exited $master_rc"; fail=1; }
[ $proxy_rc -eq 0 ] || { echo "FAIL: proxy_node exited $proxy_rc"; cat "$work/proxy.log"; fail=1; }
grep -q "device: example_spring" "$work/master.log" || { echo "FAIL: plugin not loaded"; fail=1; }
grep -q "adopted" "$work/master.log" || { echo "FAIL: no command source adopted"; fail=1; }
grep -q "status: commanded" "$work/master.log" || { echo "FAIL: never commanded"; fail=1; }
accepted=$(sed -n 's/.*accepted \([0-9]*\) rejected.*/\1/p' "$work/master.log" | tail -1)
[ "${accepted:-0}" -gt 1000 ] || { echo "FAIL: accepted ${accepted:-0} commands (expected > 1000)"; fail=1; }
exit $fail
