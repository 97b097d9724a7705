#!/usr/bin/env bash
# The crate on aarch64, where it takes its portable path (the packet traversals'
# AVX2 clones are x86-only; elsewhere they are compiled for the architecture's
# baseline): cross-compiled for aarch64-unknown-linux-gnu without the baseline
# features, and its tests run under QEMU's user-mode emulation: the library's
# unit tests and the packet agreement tests on generated scenes.
# Installs the cross linker, the aarch64 C library and QEMU if they are missing
# (Debian), and the Rust target. Usage: tools/scripts/aarch64_test.sh
# (CARGO_TARGET_DIR, default target/aarch64, keeps it apart from the host build).
set -euo pipefail
cd "$(dirname "$0")/../.."

missing=()
for pkg in gcc-aarch64-linux-gnu libc6-arm64-cross qemu-user; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi
rustup target list --installed | grep -qx aarch64-unknown-linux-gnu ||
    rustup target add aarch64-unknown-linux-gnu

export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER="qemu-aarch64 -L /usr/aarch64-linux-gnu"
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-target/aarch64}
args=(-p ropebsp --no-default-features --target aarch64-unknown-linux-gnu)
cargo test "${args[@]}" --lib
cargo test "${args[@]}" --test engine packets::generated_scenes
