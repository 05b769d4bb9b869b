#!/usr/bin/env bash
# Make sure the tools of the firmware harness (core/firmware, docs/onboard.md) are installed:
# qemu-system-arm (runs the Cortex-M4F image on the mps2-an386 board model) and
# binutils-arm-none-eabi (arm-none-eabi-size for the flash/RAM figures). Idempotent (fast when
# present). Fails loudly: a fresh CI machine must get them, a skipped harness would be a silent
# green. Note: on Debian 12, installing qemu-system-arm replaces a backports qemu-utils
# (shared/docs/embedded.md §0).
set -euo pipefail

die() {
    echo "ERROR: $*" >&2
    exit 1
}

PKGS=(qemu-system-arm binutils-arm-none-eabi)
need=()
command -v qemu-system-arm >/dev/null 2>&1 || need+=(qemu-system-arm)
command -v arm-none-eabi-size >/dev/null 2>&1 || need+=(binutils-arm-none-eabi)

if [ "${#need[@]}" -gt 0 ]; then
    echo "installing ${need[*]} (apt)"
    command -v apt-get >/dev/null 2>&1 || die "apt-get not found: install ${PKGS[*]} by hand"
    SUDO=()
    if [ "$(id -u)" -ne 0 ]; then
        command -v sudo >/dev/null 2>&1 || die "not root and no sudo: cannot install ${need[*]}"
        SUDO=(sudo)
    fi
    apt_install() {
        "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q \
            -o DPkg::Lock::Timeout=300 --no-install-recommends "${need[@]}"
    }
    if ! apt_install; then
        echo "apt-get install failed; running apt-get update and retrying"
        "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q \
            -o DPkg::Lock::Timeout=300 || die "apt-get update failed"
        apt_install || die "apt-get install ${need[*]} failed"
    fi
else
    echo "qemu-system-arm and arm-none-eabi-size: already installed"
fi

# Check they work, not just that apt says so.
command -v qemu-system-arm >/dev/null 2>&1 || die "qemu-system-arm not on PATH after installing"
command -v arm-none-eabi-size >/dev/null 2>&1 || die "arm-none-eabi-size not on PATH after installing"
machines=$(qemu-system-arm -machine help 2>/dev/null || true)
grep -q '^mps2-an386 ' <<<"$machines" || die "this qemu-system-arm has no mps2-an386 board"
echo "$(qemu-system-arm --version | head -n 1); $(arm-none-eabi-size --version | head -n 1)"
