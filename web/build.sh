#!/usr/bin/env bash
# Build the web version of pendulab into dist/ (or the folder given): index.html, the
# wasm and its JavaScript glue, the icon. The presets are built into the wasm. Serve the
# folder with any static server, e.g. `python3 -m http.server -d dist`.
#
# Needs the wasm32-unknown-unknown standard library (`rustup target add
# wasm32-unknown-unknown`, or ../shared/toolchain/install-wasm32) and wasm-bindgen-cli of
# the version Cargo.lock pins (installed here with `cargo install` if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-dist}"
version="$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/[^0-9.]/, ""); print; exit }' Cargo.lock)"
if ! wasm-bindgen --version 2>/dev/null | grep -q " $version\$"; then
  echo "installing wasm-bindgen-cli $version (once)" >&2
  cargo install --locked --quiet wasm-bindgen-cli --version "$version"
fi
cargo build --quiet --target wasm32-unknown-unknown -p pendulab-web --profile web
rm -rf "$out.tmp"
mkdir -p "$out.tmp"
wasm-bindgen --target web --no-typescript --out-dir "$out.tmp" \
  target/wasm32-unknown-unknown/web/pendulab_web.wasm
cp web/index.html "$out.tmp/index.html"
cp assets/icon.png "$out.tmp/icon.png"
# The site replaces the old one whole.
rm -rf "$out"
mv "$out.tmp" "$out"
size=$(stat -c %s "$out/pendulab_web_bg.wasm")
echo "built $out/: index.html, pendulab_web.js, pendulab_web_bg.wasm ($((size / 1024)) KiB), icon.png" >&2
