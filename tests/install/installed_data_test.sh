#!/bin/bash
# ctest Install.ProgramsFindTheirData: a copy of the installed `teleop` and share/teleop, moved to
# another folder, takes its default configuration and the page of `teleop view` from the moved
# tree (relative to the program), not from the source tree: without its paper_table1.yaml,
# `teleop sim step` fails naming the moved path; a mark added to the moved index.html is served.
# `teleop view` opens DDS participants: run it in a private network namespace (tools/test.sh).
# Usage: installed_data_test.sh PREFIX WORK
set -u
prefix=$1 work=$2
rm -rf "$work" && mkdir -p "$work/moved/bin" "$work/moved/share" "$work/run"
cp -a "$prefix/bin/teleop" "$work/moved/bin/"
cp -a "$prefix/share/teleop" "$work/moved/share/"
teleop=$work/moved/bin/teleop
data=$work/moved/share/teleop
cd "$work/run"  # No config/ here: the defaults must come from the install tree.
fail=0
fetch() {  # URL -> stdout (python3: no curl needed)
  python3 -c 'import sys, urllib.request
sys.stdout.buffer.write(urllib.request.urlopen(sys.argv[1], timeout=5).read())' "$1"
}

"$teleop" sim step --duration 0.5 --csv step.csv > step.log 2>&1 ||
  { echo "FAIL: teleop sim step with the installed configuration"; cat step.log; fail=1; }
rows=$(wc -l < step.csv 2>/dev/null || echo 0)
[ "$rows" -gt 400 ] || { echo "FAIL: step.csv has $rows lines, expected > 400"; fail=1; }

mv "$data/config/paper_table1.yaml" "$work/paper_table1.yaml"
if "$teleop" sim step --duration 0.5 --csv none.csv > missing.log 2>&1; then
  echo "FAIL: teleop sim step ran without the install tree's paper_table1.yaml (used another)"
  fail=1
fi
grep -q "$data/config/paper_table1.yaml" missing.log ||
  { echo "FAIL: the error does not name the install tree's file:"; cat missing.log; fail=1; }
mv "$work/paper_table1.yaml" "$data/config/"

if ! "$teleop" view --help > /dev/null 2>&1; then  # A build without the view (docs/view.md).
  echo "note: this teleop has no view command: the page was not checked"
  [ $fail -eq 0 ] && echo "PASS: the moved install tree's configuration was used"
  exit $fail
fi
mark="<!-- installed page $$ -->"
echo "$mark" >> "$data/web/index.html"
port=$((20000 + $$ % 20000))
"$teleop" view --port $port --config "$data/config/demo.yaml" > view.log 2>&1 &
view=$!
page=""
for _ in $(seq 1 100); do
  page=$(fetch "http://127.0.0.1:$port/" 2>/dev/null) && break
  sleep 0.1
done
echo "$page" | grep -qF "$mark" ||
  { echo "FAIL: teleop view did not serve the install tree's index.html"; cat view.log; fail=1; }
if [ -f "$data/vendor/uplot/uPlot.esm.js" ]; then
  fetch "http://127.0.0.1:$port/vendor/uplot/uPlot.esm.js" > uplot.js &&
    cmp -s uplot.js "$data/vendor/uplot/uPlot.esm.js" ||
    { echo "FAIL: /vendor/uplot/uPlot.esm.js is not the install tree's"; fail=1; }
else
  echo "note: no uPlot installed (tools/js/node_modules missing at install): not checked"
fi
kill -INT $view 2>/dev/null
wait $view
[ $fail -eq 0 ] && echo "PASS: the moved install tree's data was used"
exit $fail
