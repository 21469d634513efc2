#!/usr/bin/env bash
# Install what the web crate's tests need, skipping every step whose tool is already there:
# Debian chromium + chromedriver, the wasm32 target, wasm-bindgen-cli at the exact version of
# the wasm-bindgen crate in Cargo.lock, and playwright-core (npm ci, from package-lock.json).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"

if ! [ -x /usr/bin/chromium ] || ! [ -x /usr/bin/chromedriver ]; then
  echo "ci-setup: installing chromium and chromium-driver (apt)"
  apt-get update -q
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium chromium-driver
fi

rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown

echo "ci-setup: wasm-bindgen-cli $("$here/wasm-bindgen-version.sh" --install)"

want=$(node -e 'console.log(require(process.argv[1]).packages["node_modules/playwright-core"].version)' "$here/package-lock.json")
have=$(node -e 'try { console.log(require(process.argv[1]).version) } catch { console.log("none") }' "$here/node_modules/playwright-core/package.json")
if [ "$want" != "$have" ]; then
  echo "ci-setup: npm ci (playwright-core)"
  (cd "$here" && npm ci --no-audit --no-fund)
fi
echo "ci-setup: web tools ready"
