#!/usr/bin/env bash
# The packages, tried the way a user gets them:
#   deb    dpkg-buildpackage -us -uc -b on a copy of the tree (no network;
#          unit tests only), lintian, libzmp0's exports against libzmp-dev's
#          headers (tests/install/exports.sh), then inside the throw-away
#          root of a tools/vcan-run VM: dpkg -i, zmpd --version, zmp info on
#          the installed vehicle, the installed zmpd finding
#          /etc/zmp/zmpd.ini, and the closed-loop demo against the installed
#          zmpd and libzmp.
#   wheel  the Python wheel built from python/ (its _libzmp.so's exports
#          checked the same way), installed into a fresh venv outside the
#          tree: zmp-replay -o x.log, zmp-decode x.log, zmp-plot x.log -o
#          x.png, zmp-validate --help, there.
# Usage: tests/package/run.sh [deb] [wheel]   (default both; .ci/run calls it)
# Results (debs, lintian.txt, wheel, logs) in build/package/.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
cd "$repo"
out=$repo/build/package
what=("$@")
[ ${#what[@]} -gt 0 ] || what=(deb wheel)
version=$(cat VERSION)
step() { printf '== %s\n' "$*"; }
fail() { echo "package test: FAIL: $*" >&2; exit 1; }
t_start=$(date +%s)

run_deb() {
    local src=$out/deb/zmp-$version
    rm -rf "$out/deb"
    mkdir -p "$src"
    step "dpkg-buildpackage -us -uc -b (a copy of the tree in $src)"
    [ "$(dpkg-parsechangelog -S Version)" = "$version" ] || fail "debian/changelog is not at VERSION $version"
    git ls-files -co --exclude-standard | tar -cf - -T - | tar -xf - -C "$src"
    # cantools for the DBC code generation: the project's virtualenv
    ln -s "$repo/.venv" "$src/.venv"
    (cd "$src" && dpkg-buildpackage -us -uc -b -j"$(nproc)") > "$out/deb/build.log" 2>&1 \
        || { tail -40 "$out/deb/build.log"; fail "dpkg-buildpackage"; }
    grep -E '^100%: Checks|PASSED|render without' "$out/deb/build.log" | sed 's/^/   /'
    ls "$out"/deb/*.deb | sed 's/^/   /'
    step "lintian (info tags included)"
    lintian -I --pedantic \
        "$out/deb/zmp_${version}_$(dpkg --print-architecture).changes" > "$out/lintian.txt" 2>&1 || true
    grep -v '^running with root' "$out/lintian.txt" | sed 's/^/   /'
    echo "   (each remaining tag is explained in docs/packaging.md)"
    if grep -q '^[EW]:' "$out/lintian.txt"; then fail "lintian errors or warnings above"; fi
    step "libzmp0 + libzmp-dev: the headers they install, the symbols the library exports"
    local root=$out/deb/root
    for d in "$out"/deb/libzmp0_*.deb "$out"/deb/libzmp-dev_*.deb; do dpkg-deb -x "$d" "$root"; done
    bash "$repo/tests/install/exports.sh" "$root/usr/include/zmp" "$(ls "$root"/usr/lib/*/libzmp.so.0)"
    step "dpkg -i inside a vcan-run VM (a throw-away overlay root), then the installed programs"
    tools/vcan-run --timeout 900 --boot-timeout 180 --results "$out/vm" --env ZMP_PACKAGE_DEMO_RUNS -- bash "$repo/tests/package/in-vm.sh" "$out/deb" \
        || fail "the installed packages (log above; $out/vm)"
}

run_wheel() {
    step "the wheel, into a fresh venv outside the tree"
    bash "$repo/tests/package/wheel.sh" "$out/wheel"
}

for w in "${what[@]}"; do
    case $w in
        deb) run_deb ;;
        wheel) run_wheel ;;
        *) echo "usage: $0 [deb] [wheel]" >&2; exit 2 ;;
    esac
done
echo "package test: passed ($(( $(date +%s) - t_start )) s)"
