#!/usr/bin/env bash
# Install everything zmp needs to build, test and run its demo on Debian 12:
# Debian packages through apt-get (only those missing) and the Python tools
# in the project's own virtualenv (.venv).  Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

pkgs=(make gcc pkg-config check libcmocka-dev libinih-dev clang
      libclang-rt-14-dev libssl-dev qemu-system-x86 busybox-static can-utils iproute2 kmod
      cpio xz-utils zstd scdoc man-db debhelper lintian fakeroot libseccomp-dev
      clang-format)
missing=()
for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "deps: installing ${missing[*]}"
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

py=${PYTHON_FOR_VENV:-python3}
if [ ! -x .venv/bin/python ]; then
    echo "deps: creating .venv with $($py --version)"
    "$py" -m venv .venv
fi
stamp=.venv/.zmp-requirements
if [ ! -f "$stamp" ] || ! cmp -s python/requirements.txt "$stamp"; then
    .venv/bin/pip install -q --upgrade pip
    .venv/bin/pip install -q -r python/requirements.txt
    cp python/requirements.txt "$stamp"
fi
if [ -f python/pyproject.toml ]; then
    # the tree has build/lib/libzmp.so: no bundled copy (python/setup.py)
    ZMPTOOLS_NO_LIBZMP=1 .venv/bin/pip install -q --no-deps -e python/ >/dev/null
fi
echo "deps: ready"
