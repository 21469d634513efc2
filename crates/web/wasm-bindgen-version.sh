#!/usr/bin/env bash
# Print the wasm-bindgen version pinned in Cargo.lock; with --install, install wasm-bindgen-cli
# at exactly that version unless it is already on PATH (not --locked: that fails here).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
wb=$(grep -A1 '^name = "wasm-bindgen"$' "$root/Cargo.lock" | sed -n 's/^version = "\(.*\)"$/\1/p')
if [ -z "$wb" ]; then
  echo "wasm-bindgen not found in Cargo.lock" >&2
  exit 1
fi
if [ "${1:-}" = "--install" ]; then
  if ! wasm-bindgen --version 2>/dev/null | grep -qx "wasm-bindgen $wb"; then
    echo "installing wasm-bindgen-cli $wb (a few minutes)" >&2
    cargo install wasm-bindgen-cli --version "$wb" >&2
  fi
fi
echo "$wb"
