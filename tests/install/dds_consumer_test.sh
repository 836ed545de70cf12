#!/bin/bash
# ctest Install.DdsConsumer: builds dds_consumer/ against the install tree (find_package(teleop
# COMPONENTS dds)), starts the INSTALLED master_node with the installed demo configuration, and
# reads 500 of its MasterState samples with the consumer. Run it in a private network namespace
# (tools/test.sh runs ctest in one).
# Usage: dds_consumer_test.sh PREFIX WORK CMAKE ARGS... (the cmake -P build of the consumer)
set -u
prefix=$1 work=$2
shift 2
"$@" || { echo "FAIL: the consumer did not build"; exit 1; }
mkdir -p "$work"
"$prefix/bin/master_node" --config "$prefix/share/teleop/config/demo.yaml" --domain 93 \
  --duration 60 > "$work/master.log" 2>&1 &
master=$!
"$work/master_state_reader" 93 500 30
rc=$?
kill -INT $master 2>/dev/null
wait $master
master_rc=$?
if [ $rc -ne 0 ]; then
  echo "FAIL: the consumer read no 500 samples (exit $rc); master_node's log:"
  cat "$work/master.log"
  exit 1
fi
[ $master_rc -eq 0 ] || { echo "FAIL: master_node exited $master_rc"; cat "$work/master.log"; exit 1; }
echo "PASS"
