#!/usr/bin/env bash
# Provision what the vcan VM boots: Debian's kernel (apt-get download,
# cached) and a busybox initramfs holding the CAN, 9p and virtio modules in
# dependency order.  Usage: prepare.sh VMDIR.
# Idempotent and safe to run concurrently (flock); the network is touched
# only when no kernel is cached yet.  Prints the kernel's and the
# initramfs's paths, one a line.
set -euo pipefail

vmdir=${1:?usage: prepare.sh VMDIR}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
mkdir -p "$vmdir"
vmdir=$(cd "$vmdir" && pwd)

# Modules the guest needs; their dependencies are added by modprobe.
want_modules=(virtio_pci 9pnet_virtio 9p overlay virtio_console virtio_rng
              can_dev vcan can can_raw can_bcm)

log() { echo "vcan-run: $*" >&2; }
trap 'log "prepare.sh failed at line $LINENO: $BASH_COMMAND"' ERR

exec 9> "$vmdir/.lock"
flock 9

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
# As root, apt would warn that its sandbox user cannot write our cache.
apt_dl=(apt-get download -q)
[ "$(id -u)" -ne 0 ] || apt_dl+=(-o APT::Sandbox::User=root)

resolve_kernel_pkg() {
    apt-cache depends linux-image-amd64 2>/dev/null |
        awk '/Depends: linux-image-[0-9]/ { print $2; exit }' || true
}

fetch_kernel() {
    local pkg dl
    pkg=$(resolve_kernel_pkg)
    dl="$vmdir/download"
    rm -rf "$dl"
    mkdir -p "$dl"
    if [ -z "$pkg" ] || ! (cd "$dl" && "${apt_dl[@]}" "$pkg" >/dev/null 2>&1); then
        log "apt metadata missing or stale; running apt-get update once"
        $SUDO apt-get update -qq >&2
        pkg=$(resolve_kernel_pkg)
        [ -n "$pkg" ] || { log "cannot resolve linux-image-amd64 to a kernel package"; return 1; }
        (cd "$dl" && "${apt_dl[@]}" "$pkg" >&2) ||
            { log "apt-get download $pkg failed"; return 1; }
    fi
    log "extracting $pkg"
    local deb
    deb=$(ls "$dl"/*.deb)
    dpkg-deb -x "$deb" "$dl/root"
    local ver
    ver=$(ls "$dl/root/lib/modules")
    [ -f "$dl/root/boot/vmlinuz-$ver" ] || { log "no vmlinuz in $deb"; return 1; }
    # The package ships no modules.dep (postinst makes it): make our own.
    depmod -b "$dl/root" "$ver"

    local kdir="$vmdir/kernel-$ver"
    rm -rf "$kdir.tmp"
    mkdir -p "$kdir.tmp/modules"
    cp "$dl/root/boot/vmlinuz-$ver" "$kdir.tmp/vmlinuz"
    local m line path name seen=" "
    : > "$kdir.tmp/modules/order"
    local deps
    for m in "${want_modules[@]}"; do
        deps=$(modprobe -d "$dl/root" -S "$ver" --show-depends "$m") ||
            { log "module $m not found in $pkg"; return 1; }
        while read -r line; do
            case "$line" in
                insmod\ *) path=${line#insmod }; path=${path%% *} ;;
                *) continue ;;   # builtin
            esac
            name=$(basename "$path")
            case "$seen" in *" $name "*) continue ;; esac
            seen="$seen$name "
            case "$name" in
                *.ko.xz)  xz -dc "$path" > "$kdir.tmp/modules/${name%.xz}"; name=${name%.xz} ;;
                *.ko.zst) zstd -qdc "$path" > "$kdir.tmp/modules/${name%.zst}"; name=${name%.zst} ;;
                *.ko.gz)  gzip -dc "$path" > "$kdir.tmp/modules/${name%.gz}"; name=${name%.gz} ;;
                *)        cp "$path" "$kdir.tmp/modules/$name" ;;
            esac
            echo "$name" >> "$kdir.tmp/modules/order"
        done <<< "$deps"
    done
    echo "$pkg" > "$kdir.tmp/package"
    rm -rf "$kdir"
    mv "$kdir.tmp" "$kdir"
    ln -sfn "kernel-$ver" "$vmdir/kernel"
    rm -rf "$dl"
}

if [ ! -f "$vmdir/kernel/vmlinuz" ] || [ ! -f "$vmdir/kernel/modules/order" ]; then
    fetch_kernel
fi
kdir=$(cd "$vmdir/kernel" && pwd -P)

# Rebuild the initramfs whenever init, this script, busybox or the kernel
# change: the key names all of them.
busybox=$(command -v busybox || true)
[ -n "$busybox" ] || { log "busybox not found (install busybox-static)"; exit 1; }
if ldd "$busybox" >/dev/null 2>&1; then
    log "$busybox is dynamically linked; install busybox-static"
    exit 1
fi
key=$(cat "$here/init" "$here/prepare.sh" "$busybox" "$kdir/modules/order" "$kdir/vmlinuz" |
      sha256sum | cut -c1-16)
initrd="$vmdir/initramfs-$key.cpio"
if [ ! -f "$initrd" ]; then
    log "building initramfs"
    stage=$(mktemp -d "$vmdir/initramfs.XXXXXX")
    mkdir -p "$stage/bin" "$stage/lib/modules" "$stage/proc" "$stage/sys" "$stage/dev"
    cp "$busybox" "$stage/bin/busybox"
    install -m 0755 "$here/init" "$stage/init"
    cp "$kdir"/modules/*.ko "$kdir/modules/order" "$stage/lib/modules/"
    (cd "$stage" && find . -print0 | cpio --null -o -H newc --quiet) > "$initrd.tmp"
    rm -rf "$stage"
    mv "$initrd.tmp" "$initrd"
fi
# Old images go once no run can still be about to hand them to qemu; so do
# control directories of runs killed too hard to clean up after themselves.
find "$vmdir" -maxdepth 1 -name 'initramfs-*.cpio' ! -path "$initrd" -mmin +10 -delete
find "$vmdir" -maxdepth 1 -name 'run.*' -mmin +1440 -exec rm -rf {} +
printf '%s\n' "$kdir/vmlinuz" "$initrd"
