#!/bin/bash
# ctest Install.Deb: tools/package.sh packs this build; then, in an EMPTY root, the teleop .deb is
# unpacked (dpkg -x) beside the files of its declared dependencies only (the Depends and
# Pre-Depends closure, each package's files as this Debian 12 host has them installed, dpkg -L),
# and `teleop sim step` and the nodes' --help must run there (chroot, /proc mounted in a private
# mount namespace; no shell in the root). Also: apt resolves both packages' dependencies from the
# Debian archive for a system with nothing installed (apt-get --simulate, empty dpkg status),
# when apt's lists exist.
# What it proves: the declared dependencies are enough to load and run the programs, and the
# programs find their data in /usr/share/teleop. What not: a maintainer script or a package that
# only a real `apt install` on a fresh Debian would run (there are none in these packages).
# Needs root (chroot, mount); exits 77 (skipped) without it.
# Usage: deb_root_test.sh SOURCE_DIR BUILD_DIR WORK
set -u
src=$1 build=$2 work=$3
if [ "$(id -u)" -ne 0 ] || ! command -v chroot >/dev/null; then
  echo "SKIP: needs root for chroot"
  exit 77
fi
rm -rf "$work" && mkdir -p "$work"
"$src/tools/package.sh" "$build" "$work/debs" || { echo "FAIL: tools/package.sh"; exit 1; }
deb=$(ls "$work"/debs/teleop_*.deb)
dev=$(ls "$work"/debs/teleop-dev_*.deb)
fail=0

depends=$(dpkg-deb --field "$deb" Depends)
echo "teleop Depends: $depends"
for lib in libc6 libstdc++6 libfastrtps libyaml-cpp libssl3; do
  echo "$depends" | grep -q "$lib" || { echo "FAIL: Depends does not name $lib"; fail=1; }
done
dpkg-deb --field "$dev" Depends | grep -q "teleop (= " ||
  { echo "FAIL: teleop-dev does not depend on its teleop"; fail=1; }
dpkg-deb --contents "$dev" | grep "cmake/teleop/teleopConfig.cmake" > /dev/null ||
  { echo "FAIL: teleop-dev has no teleopConfig.cmake"; fail=1; }

# The closure of the declared dependencies, as installed on this host (first installed
# alternative; a virtual package through the installed package that provides it).
installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
provider() {
  dpkg-query -W -f='${Package} ${Status}|${Provides}\n' 2>/dev/null |
    awk -v want="$1" -F'|' '$1 ~ /install ok installed/ {
      n = split($2, p, ","); for (i = 1; i <= n; i++) { split(p[i], w, " "); if (w[1] == want) {
      split($1, q, " "); print q[1]; exit } } }'
}
resolve() {  # One dependency field -> installed package names, one a line.
  echo "$1" | tr ',' '\n' | while read -r group; do
    [ -n "$group" ] || continue
    chosen=""
    for alt in $(echo "$group" | tr '|' '\n' | sed 's/(.*)//; s/:any//; s/ //g'); do
      if installed "$alt"; then chosen=$alt; break; fi
      p=$(provider "$alt"); if [ -n "$p" ]; then chosen=$p; break; fi
    done
    [ -n "$chosen" ] && echo "$chosen" || echo "MISSING:$group"
  done
}
queue=$(resolve "$depends, $(dpkg-deb --field "$deb" Pre-Depends)")
closure=""
while [ -n "$queue" ]; do
  next=""
  for p in $queue; do
    case " $closure " in *" $p "*) continue ;; esac
    case $p in MISSING:*) echo "FAIL: not installed on this host: ${p#MISSING:}"; fail=1; continue ;; esac
    closure="$closure $p"
    next="$next $(resolve "$(dpkg-query -W -f='${Depends}, ${Pre-Depends}' "$p")")"
  done
  queue=$next
done
echo "root: teleop + $(echo $closure | wc -w) packages:$closure"

root=$work/root
mkdir -p "$root"/usr/bin "$root"/usr/lib "$root"/usr/lib64 "$root"/usr/sbin "$root"/tmp "$root"/proc
for d in bin lib lib64 sbin; do ln -s usr/$d "$root/$d"; done  # Debian 12's merged /usr.
for p in $closure; do
  dpkg -L "$p" | while read -r f; do
    [ -d "$f" ] && [ ! -L "$f" ] && continue
    [ -e "$f" ] || [ -L "$f" ] || continue
    cp -a --parents "$f" "$root/" 2>/dev/null || true
  done
done
dpkg -x "$deb" "$root"
[ -x /sbin/ldconfig ] && /sbin/ldconfig -r "$root" 2>/dev/null

in_root() {
  unshare --mount --pid --fork bash -c 'mount -t proc proc "$1/proc" && shift && exec chroot "$@"' \
    in_root "$root" "$root" "$@"
}
in_root /usr/bin/teleop sim step --duration 1 --csv /tmp/step.csv > "$work/step.log" 2>&1 ||
  { echo "FAIL: teleop sim step in the root"; cat "$work/step.log"; fail=1; }
rows=$(wc -l < "$root/tmp/step.csv" 2>/dev/null || echo 0)
[ "$rows" -gt 900 ] || { echo "FAIL: step.csv in the root has $rows lines"; fail=1; }
for node in master_node proxy_node slave_node setup_node link_node; do  # Install.Prefix: all, with DDS.
  [ -e "$root/usr/bin/$node" ] || continue
  in_root /usr/bin/$node --help > "$work/$node.log" 2>&1 ||
    { echo "FAIL: $node --help in the root"; cat "$work/$node.log"; fail=1; }
done
[ -f "$root/usr/lib/teleop/libteleop_device_simulated.so" ] ||
  ls "$root"/usr/lib/*/teleop/libteleop_device_simulated.so > /dev/null 2>&1 ||
  { echo "FAIL: no simulated device plugin in the root"; fail=1; }
echo "teleop sim step in the root: $rows lines of step.csv"

# apt: every declared dependency resolves from the archive for an empty system.
if ls /var/lib/apt/lists/*_Packages* > /dev/null 2>&1; then
  : > "$work/empty_status"
  if apt-get --simulate -o Dir::State::status="$work/empty_status" -o Debug::NoLocking=1 \
       install "$deb" "$dev" > "$work/apt.log" 2>&1; then
    echo "apt: teleop and teleop-dev with $(grep -c '^Inst ' "$work/apt.log") packages in all on" \
         "an empty system"
  else
    echo "FAIL: apt cannot resolve the dependencies for an empty system:"; tail -20 "$work/apt.log"
    fail=1
  fi
else
  echo "note: no apt lists (apt-get update): the archive resolution was not checked"
fi
[ $fail -eq 0 ] && echo "PASS"
exit $fail
