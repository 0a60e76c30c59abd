#!/usr/bin/env bash
# Installs follow the PREFIX and DESTDIR of the `make install` that does them:
#  - a tree built for PREFIX=B, then installed with PREFIX=A DESTDIR=D,
#    puts only A's paths into D (every installed file is grepped);
#  - make with nothing to do does nothing (make -q);
#  - a program built with `pkg-config --cflags --libs zmp` against a real
#    install into a temporary prefix runs without LD_LIBRARY_PATH;
#  - the installed zmpd finds PREFIX/etc/zmp/zmpd.ini and zmpd-IFACE.ini,
#    later -c files override earlier ones, and its start line says which;
#  - make uninstall removes what install put there (not the admin's files).
# Builds in its own object tree (build/install-test) so that it can run
# beside the other suites.  Usage: tests/install/run.sh  (from anywhere)
set -euo pipefail
cd "$(dirname "$0")/../.."
MAKE=${MAKE:-make}
O=build/install-test
work=$(mktemp -d /tmp/zmp-install-test.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "install test: FAIL: $*" >&2; exit 1; }
trap 'echo "install test: FAIL: line $LINENO: $BASH_COMMAND" >&2' ERR
m() { $MAKE --no-print-directory -s O=$O "$@"; }

B=/opt/zmp-prefix-b
A=$work/prefix-a
D=$work/dest

echo "== build for PREFIX=$B, install with PREFIX=/opt/zmp-a DESTDIR=…"
m PREFIX=$B -j2 all
m PREFIX=$B -q all || fail "a second make for PREFIX=$B is not up to date"
m PREFIX=/opt/zmp-a DESTDIR=$D install
[ -d $D/opt/zmp-a ] || fail "nothing under DESTDIR/opt/zmp-a"
[ "$(ls $D)" = opt ] && [ "$(ls $D/opt)" = zmp-a ] || fail "files outside DESTDIR/PREFIX: $(cd $D && find . -maxdepth 3)"
if grep -rl -- "$B" $D; then fail "files above name the build's PREFIX $B"; fi
grep -q 'prefix=/opt/zmp-a$' $D/opt/zmp-a/lib/pkgconfig/zmp.pc || fail "zmp.pc: $(cat $D/opt/zmp-a/lib/pkgconfig/zmp.pc)"
grep -q 'Libs: .*-rpath' $D/opt/zmp-a/lib/pkgconfig/zmp.pc || fail "zmp.pc has no rpath for a non-system prefix"
grep -q '/opt/zmp-a/share/zmp/vehicles/gmc2500-1989.ini' $D/opt/zmp-a/sbin/zmpd || fail "zmpd's default vehicle"
grep -q '/opt/zmp-a/etc/zmp' $D/opt/zmp-a/sbin/zmpd || fail "zmpd's config directory"
grep -q '^vehicle *= /opt/zmp-a/share/zmp/vehicles/' $D/opt/zmp-a/etc/zmp/zmpd.ini || fail "zmpd.ini's vehicle"
grep -q '^ExecStart=/opt/zmp-a/sbin/zmpd --interface %i' "$D/opt/zmp-a/lib/systemd/system/zmpd@.service" || fail "zmpd@.service"
for p in man1/zmp.1 man8/zmpd.8 man5/zmpd.ini.5 man5/zmp-vehicle.5 man5/zmp-binding.5; do
    [ -f $D/opt/zmp-a/share/man/$p ] || fail "man page $p not installed"
done
# grep reads to the end (no -q): under pipefail, sed killed by SIGPIPE when
# grep -q stops at the first match would fail the pipeline.
sed 's/\\-/-/g' $D/opt/zmp-a/share/man/man8/zmpd.8 | grep '/opt/zmp-a/etc/zmp/zmpd' >/dev/null || fail "zmpd(8) names another config directory"
if grep -rn '@[A-Z_]*@' $D --include='*.service' --include='*.ini*' --include='*.pc' --include='*.network' --include='*.[1-8]'; then
    fail "unsubstituted @NAME@ above"
fi
so=$D/opt/zmp-a/lib
[ "$(readlink $so/libzmp.so)" = libzmp.so.0 ] && [ -L $so/libzmp.so.0 ] && [ -f "$so/libzmp.so.$(cat VERSION)" ] \
    || fail "shared library links: $(ls -l $so)"
readelf -d "$so/libzmp.so.$(cat VERSION)" | grep 'SONAME.*\[libzmp.so.0\]' >/dev/null || fail "SONAME"
echo "   only /opt/zmp-a in $(find $D -type f | wc -l) installed files"

echo "== real install into $A, a program built with pkg-config"
m PREFIX=$A install
m PREFIX=$A -q all || fail "make after install is not up to date"
# The API's headers and none of the library's private ones (lib/*.h).
hdrs=$(cd $A/include/zmp && ls | tr '\n' ' ')
[ "$hdrs" = "$(cd lib/include && ls | tr '\n' ' ')" ] || fail "installed headers: $hdrs"
bash tests/install/exports.sh $A/include/zmp $A/lib/libzmp.so
cat > $work/prog.c <<'C'
#include <stdio.h>
#include <zmp.h>
int main(int argc, char **argv)
{
    zmp_vehicle v;
    zmp_error err;
    if (argc < 2 || zmp_vehicle_load(argv[1], &v, &err) != ZMP_OK) {
        fprintf(stderr, "%s\n", argc < 2 ? "usage" : err.message);
        return 1;
    }
    /* the analysis API too, through the shared library: the paper's case */
    zmp_sim_config c;
    zmp_sim_summary s;
    zmp_sim_config_default(&c);
    if (zmp_simulate(&v, &c, NULL, NULL, &s) != ZMP_OK)
        return 1;
    printf("%s %s m=%g peak=%.4f\n", ZMP_VERSION, v.name, v.m, s.peak_now);
    return 0;
}
C
export PKG_CONFIG_PATH=$A/lib/pkgconfig
# shellcheck disable=SC2046
cc -o $work/prog $work/prog.c $(pkg-config --cflags --libs zmp)
out=$(env -u LD_LIBRARY_PATH $work/prog $A/share/zmp/vehicles/gmc2500-1989.ini) || fail "the pkg-config program: $out"
echo "   $out"
ldd $work/prog | grep "libzmp.so.0 => $A/lib/libzmp.so.0" >/dev/null || fail "loader: $(ldd $work/prog)"

echo "== zmpd's config search"
zmpd=$A/sbin/zmpd
# An empty log is an error for --replay (no frame to monitor): one frame.
echo '(0.000000) vcan0 123#00' > $work/one.log
log=$($zmpd --replay $work/one.log -l info 2>&1 >/dev/null)
echo "$log" | grep -q "config: $A/etc/zmp/zmpd.ini (found in $A/etc/zmp)" || fail "system config: $log"
printf '[zmpd]\nhorizon = 0.3\n' > $A/etc/zmp/zmpd-vcan7.ini
log=$($zmpd -i vcan7 --replay $work/one.log -l info 2>&1 >/dev/null)
echo "$log" | grep -q "config: $A/etc/zmp/zmpd.ini, $A/etc/zmp/zmpd-vcan7.ini" || fail "per-interface config: $log"
printf '[guard]\nthreshold = 0.5\n' > $work/low.ini
printf '[guard]\nthreshold = 1.0\nwarn = 0.8\n' > $work/high.ini
$zmpd -c $work/low.ini -c $work/high.ini --replay $work/one.log >/dev/null 2>&1 || fail "-c low -c high: the later file wins"
rc=0; log=$($zmpd -c $work/high.ini -c $work/low.ini --replay $work/one.log 2>&1) || rc=$?
[ $rc -eq 2 ] && echo "$log" | grep -q "warn 0.8 above threshold 0.5" || fail "-c high -c low: exit $rc: $log"
log=$($zmpd -c $work/high.ini --replay $work/one.log -l info 2>&1 >/dev/null)
echo "$log" | grep -q "config: $work/high.ini$" || fail "-c: $log"
mv $A/etc/zmp/zmpd.ini $work/
rm $A/etc/zmp/zmpd-vcan7.ini
log=$($zmpd --replay $work/one.log -l info 2>&1 >/dev/null)
echo "$log" | grep -q "config: built-in defaults (no $A/etc/zmp/zmpd.ini)" || fail "defaults: $log"
mv $work/zmpd.ini $A/etc/zmp/
echo "   -c in order, else zmpd.ini + zmpd-IFACE.ini, else built-in defaults"

echo "== make uninstall"
echo '; mine' > $A/etc/zmp/zmpd-can0.ini
m PREFIX=$A uninstall
left=$(cd $A && find . -type f | sort | tr '\n' ' ')
[ "$left" = "./etc/zmp/zmpd-can0.ini " ] || fail "left after uninstall: $left"
echo "install test: passed"
