#!/usr/bin/env bash
# The full test suite: what CI runs (.ci/run calls this after installing what it needs).
# Usage: scripts/test.sh            (from the repository root)
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n=== %s\n' "$*"; }

step "format"
cargo fmt --all -- --check

step "clippy"
cargo clippy --workspace --all-targets -- -D warnings

step "docs"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet

step "no_std core (bare target and wasm32)"
for target in thumbv7em-none-eabihf wasm32-unknown-unknown; do
  if rustup target list --installed 2>/dev/null | grep -qx "$target"; then
    cargo build -p softswitch-core --no-default-features --target "$target" --quiet
  else
    echo "target $target not installed: run .ci/run (or rustup target add $target)" >&2
    exit 1
  fi
done

step "tests"
cargo test --workspace

step "Python package (maturin build, pytest against the CLI)"
crates/python/test.sh

step "FMU (FMI 2.0 co-simulation, FMPy)"
crates/fmu/test.sh

if [ -x crates/web/test.sh ]; then
  step "web (wasm build, wasm-bindgen tests, browser end-to-end)"
  crates/web/test.sh
fi

echo
echo "all test steps passed"
