#!/usr/bin/env bash
# Builds the firmware for one of QEMU's MPS2 boards:
#   firmware/build.sh               mps2-an386 (Cortex-M4F: single-precision FPU, f64 in software)
#   firmware/build.sh mps2-an500    mps2-an500 (Cortex-M7: double-precision FPU)
# into firmware/target/<board>/thumbv7em-none-eabihf/release/pendulab-firmware.
# Needs the target's standard library: ../shared/toolchain/install-rust-target
# thumbv7em-none-eabihf (or `rustup target add thumbv7em-none-eabihf`).
set -euo pipefail
cd "$(dirname "$0")"
board="${1:-mps2-an386}"
case "$board" in
  mps2-an386) cpu=cortex-m4 ;;
  mps2-an500) cpu=cortex-m7 ;;
  *) echo "firmware/build.sh: board $board: mps2-an386 or mps2-an500" >&2; exit 2 ;;
esac
PENDULAB_BOARD="$board" \
RUSTFLAGS="-C link-arg=-Tlink.x -C link-arg=--icf=all -C target-cpu=$cpu" \
  cargo build --release --locked --target-dir "target/$board"
echo "built $(pwd)/target/$board/thumbv7em-none-eabihf/release/pendulab-firmware"
