#!/usr/bin/env bash
# Builds the firmware for QEMU's mps2-an386 (Cortex-M4F):
#   firmware/target/thumbv7em-none-eabihf/release/pendulab-firmware
# Needs the target's standard library: ../shared/toolchain/install-rust-target
# thumbv7em-none-eabihf (or `rustup target add thumbv7em-none-eabihf`).
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release --locked "$@"
echo "built $(pwd)/target/thumbv7em-none-eabihf/release/pendulab-firmware"
