#!/usr/bin/env bash
# Build the static explorer site into crates/web/dist/ (the whole site: open it with any static
# server, e.g. `python3 -m http.server -d crates/web/dist 8000 --bind 127.0.0.1`).
# Installs the wasm32 target and the pinned wasm-bindgen-cli when missing.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
dist="$here/dist"
cd "$root"

rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
"$here/wasm-bindgen-version.sh" --install >/dev/null

cargo build --release -p softswitch-web --target wasm32-unknown-unknown
rm -rf "$dist"
mkdir -p "$dist/pkg"
wasm-bindgen --target web --no-typescript --out-dir "$dist/pkg" \
  "$root/target/wasm32-unknown-unknown/release/softswitch_web.wasm"
cp "$here"/www/*.html "$here"/www/*.css "$here"/www/*.js "$dist/"
git -C "$root" describe --always --dirty 2>/dev/null > "$dist/VERSION" || echo unknown > "$dist/VERSION"
echo "built $dist ($(du -sh "$dist" | cut -f1)): serve it with"
echo "  python3 -m http.server -d $dist 8000 --bind 127.0.0.1"
