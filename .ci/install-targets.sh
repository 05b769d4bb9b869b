#!/usr/bin/env bash
# Make sure the Rust pieces CI needs are installed: the embedded target for the no_std proof
# and the rustfmt/clippy components. Idempotent (fast when already present). Fails loudly:
# CI machines may be fresh, and a skipped proof would be a silent green.
set -euo pipefail

RUST_TARGETS=(thumbv7em-none-eabihf)
RUST_COMPONENTS=(rustfmt clippy)

die() {
    echo "ERROR: $*" >&2
    exit 1
}

# A non-login shell may lack ~/.cargo/bin on PATH.
if ! command -v cargo >/dev/null 2>&1 && [ -f "${HOME:-/root}/.cargo/env" ]; then
    # shellcheck disable=SC1091
    . "${HOME:-/root}/.cargo/env"
fi
command -v cargo >/dev/null 2>&1 || die "cargo not found on PATH (is the Rust toolchain installed?)"
command -v rustup >/dev/null 2>&1 || die "rustup not found on PATH: cannot install target(s) ${RUST_TARGETS[*]} and component(s) ${RUST_COMPONENTS[*]}"

installed_targets=$(rustup target list --installed 2>/dev/null || true)
for t in "${RUST_TARGETS[@]}"; do
    if grep -qx "$t" <<<"$installed_targets"; then
        echo "target $t: already installed"
    else
        echo "target $t: installing"
        rustup target add "$t" || die "'rustup target add $t' failed: the no_std proof for $t cannot run"
    fi
done

installed_components=$(rustup component list --installed 2>/dev/null || true)
missing=()
for c in "${RUST_COMPONENTS[@]}"; do
    if grep -q "^$c" <<<"$installed_components"; then
        echo "component $c: already installed"
    else
        missing+=("$c")
    fi
done
if [ "${#missing[@]}" -gt 0 ]; then
    echo "components ${missing[*]}: installing"
    rustup component add "${missing[@]}" || die "'rustup component add ${missing[*]}' failed"
fi

# Check they actually work, not just that rustup says so.
cargo fmt --version >/dev/null 2>&1 || die "cargo fmt is not usable after installing rustfmt"
cargo clippy --version >/dev/null 2>&1 || die "cargo clippy is not usable after installing clippy"
for t in "${RUST_TARGETS[@]}"; do
    sysroot=$(rustc --print sysroot)
    [ -d "$sysroot/lib/rustlib/$t/lib" ] || die "target $t is not in the sysroot $sysroot after installing it"
done
echo "rust: $(rustc --version); $(cargo --version)"
