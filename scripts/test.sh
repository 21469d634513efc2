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

step "module pairs: no two modules of any crate import each other (issue 22)"
python3 scripts/module_cycles.py --self-test
python3 scripts/module_cycles.py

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

step "Slurm: the documented shard array and merge on a single-node cluster"
# the binary the tests just built (test profile, optimised) stands in for the release build
if [ "$(id -u)" = 0 ] && [ -x /usr/sbin/slurmctld ] && [ -x /usr/sbin/munged ]; then
  SOFTSWITCH="${CARGO_TARGET_DIR:-target}/debug/softswitch" bash scripts/slurm-test.sh
elif [ -n "${CI:-}" ]; then
  echo "scripts/slurm-test.sh needs root and Debian's slurm-wlm and munge (.ci/run installs them)" >&2
  exit 1
else
  echo "skipped: scripts/slurm-test.sh needs root and Debian's slurm-wlm and munge (.ci/run installs them)"
fi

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
