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
  # Not --locked: the crate's own lock file pins a yanked webpki-roots that no longer
  # resolves from crates.io.
  cargo install --quiet wasm-bindgen-cli --version "$version"
fi
# The flags of .cargo/config.toml, and the source paths in panic locations shortened
# (the crates' registry folder and this checkout's): 70 KB less wasm.
registry="${CARGO_HOME:-$HOME/.cargo}/registry/src"
export CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS="-C target-feature=+simd128 --remap-path-prefix=$registry/= --remap-path-prefix=$PWD/="
cargo build --quiet --target wasm32-unknown-unknown -p pendulab-web --profile web
rm -rf "$out.tmp"
mkdir -p "$out.tmp"
wasm=target/wasm32-unknown-unknown/web/pendulab_web.wasm
# binaryen's optimiser takes a sixth off (Debian: `apt-get install binaryen`); the site
# works without it, only larger. It runs before wasm-bindgen: binaryen 108 (Debian 12)
# breaks the externref table of wasm-bindgen's output (the page fails to start).
if command -v wasm-opt >/dev/null; then
  wasm-opt -Oz --enable-simd --enable-bulk-memory --enable-sign-ext --enable-mutable-globals \
    --enable-nontrapping-float-to-int --enable-reference-types --enable-multivalue \
    "$wasm" -o "$out.tmp/pendulab_web.wasm"
  wasm="$out.tmp/pendulab_web.wasm"
else
  echo "wasm-opt not found (binaryen): the wasm is not size-optimised" >&2
fi
wasm-bindgen --target web --no-typescript --remove-name-section --remove-producers-section \
  --out-dir "$out.tmp" "$wasm"
rm -f "$out.tmp/pendulab_web.wasm"
cp web/index.html "$out.tmp/index.html"
cp assets/icon.png "$out.tmp/icon.png"
# The site replaces the old one whole.
rm -rf "$out"
mv "$out.tmp" "$out"
size=$(stat -c %s "$out/pendulab_web_bg.wasm")
echo "built $out/: index.html, pendulab_web.js, pendulab_web_bg.wasm ($size bytes), icon.png" >&2
