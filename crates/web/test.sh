#!/usr/bin/env bash
# The web crate's tests: wasm-bindgen-test tests of the bindings (Node), the site build, every
# preset run native and wasm32 compared bit for bit (e2e/bits.mjs, e2e/bits.py), and the
# end-to-end test in headless Chromium. Run crates/web/ci-setup.sh first on a fresh machine.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cd "$root"

echo "--- web: wasm-bindgen-test (Node)"
CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner \
  cargo test -p softswitch-web --target wasm32-unknown-unknown

echo "--- web: build site"
"$here/build.sh"

echo "--- web: native and wasm32 give the same bits on every preset (Node)"
cargo build -p softswitch-cli --quiet
node "$here/e2e/bits.mjs" | python3 "$here/e2e/bits.py" "${CARGO_TARGET_DIR:-$root/target}/debug/softswitch"

echo "--- web: end-to-end (headless Chromium)"
if ! [ -d "$here/node_modules/playwright-core" ]; then
  echo "playwright-core missing: run crates/web/ci-setup.sh" >&2
  exit 1
fi
node "$here/e2e/explorer.test.mjs"
