#!/usr/bin/env bash
# Run by tests/package/run.sh inside tools/vcan-run: the root is a throw-away
# overlay, so dpkg -i changes nothing on the host.  $1: the directory of the
# .deb files.  Uses the installed /usr/sbin/zmpd, /usr/bin/zmp and
# libzmp.so.0; only the Python plant and replay come from the tree's .venv.
set -euo pipefail
debs=$1
repo=$(cd "$(dirname "$0")/../.." && pwd)
fail() { echo "in-vm: FAIL: $*" >&2; exit 1; }
arch=$(dpkg --print-architecture)
# dpkg reading its database of the host's ~120,000 files over 9p under TCG
# takes two minutes per call, so it gets a copy: the same status (the
# dependencies are checked against what is really installed) and empty file
# lists, in the VM's tmpfs.  man-db's index rebuild is skipped likewise.
db=/tmp/dpkg-db
mkdir -p $db/info $db/updates $db/triggers
cp /var/lib/dpkg/status /var/lib/dpkg/diversions /var/lib/dpkg/statoverride $db/
cp -r /var/lib/dpkg/triggers/. $db/triggers/
for p in $(dpkg-query --admindir=$db -W -f '${binary:Package}\n'); do : > "$db/info/$p.list"; done
rm -f /var/lib/man-db/auto-update
dpkg --admindir=$db -i "$debs"/libzmp0_*_"$arch".deb "$debs"/libzmp-dev_*_"$arch".deb \
    "$debs"/zmp-tools_*_"$arch".deb "$debs"/zmpd_*_"$arch".deb >/dev/null
dpkg --admindir=$db -l libzmp0 libzmp-dev zmpd zmp-tools | awk '/^ii/ { print "   installed", $2, $3 }'
[ "$(command -v zmpd)" = /usr/sbin/zmpd ] || fail "zmpd is $(command -v zmpd)"
echo "   $ zmpd --version: $(zmpd --version)"
echo "   $ zmp info --vehicle /usr/share/zmp/vehicles/gmc2500-1989.ini --speed 26.8"
zmp info --vehicle /usr/share/zmp/vehicles/gmc2500-1989.ini --speed 26.8 | sed 's/^/     /'
# one frame: an empty --replay log is an error
echo '(0.000000) vcan0 123#00' > /tmp/one.log
log=$(zmpd -i vcan0 --replay /tmp/one.log -l info 2>&1 >/dev/null)
echo "$log" | grep -q 'config: /etc/zmp/zmpd.ini (found in /etc/zmp)' || fail "installed zmpd: $log"
echo "   installed zmpd reads /etc/zmp/zmpd.ini; dpkg says conffile: $(dpkg-query --admindir=$db -W -f='${Conffiles}' zmpd | awk '{print $1}')"
# the units as systemd reads them, the template for one instance
if command -v systemd-analyze >/dev/null; then
    cp "/lib/systemd/system/zmpd@.service" /tmp/zmpd@can0.service
    for u in /lib/systemd/system/zmpd.service /tmp/zmpd@can0.service; do
        out=$(systemd-analyze verify --man=no "$u" 2>&1) && [ -z "$out" ] || fail "systemd-analyze verify $u: $out"
    done
    echo "   systemd-analyze verify: zmpd.service, zmpd@can0.service clean"
fi
man -w zmpd zmpd.ini zmp zmp-vehicle | sed 's/^/   man page /'
# a program against the installed -dev package, no LD_LIBRARY_PATH
printf '#include <stdio.h>\n#include <zmp.h>\nint main(void){puts(ZMP_VERSION);return 0;}\n' > /tmp/p.c
# shellcheck disable=SC2046
cc -o /tmp/p /tmp/p.c $(pkg-config --cflags --libs zmp) && [ "$(/tmp/p)" = "$(cat "$repo/VERSION")" ] \
    || fail "pkg-config program"
echo "   pkg-config --cflags --libs zmp: $(pkg-config --cflags --libs zmp); the program runs"
# CI runs the demo's corrected run only (ZMP_PACKAGE_DEMO_RUNS), by hand all
echo "   closed-loop demo against /usr/sbin/zmpd and the installed libzmp:"
cd "$repo"
PYTHONPATH=$repo/python PYTHONDONTWRITEBYTECODE=1 ZMP_LIB=/usr/lib/$(gcc -print-multiarch)/libzmp.so.0 \
    .venv/bin/python -m zmptools.demo --zmpd /usr/sbin/zmpd --out "$ZMP_RESULTS/demo" \
    --runs "${ZMP_PACKAGE_DEMO_RUNS:-with,without,horizon0}" | sed 's/^/     /'
