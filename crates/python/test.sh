#!/usr/bin/env bash
# Tests of the Python package: make a venv ($CARGO_TARGET_DIR/venv/python, target/ by default),
# install maturin, pytest and numpy, build and install the package with `pip install
# ./crates/python`, build the `softswitch` binary the tests compare against (test profile, as
# `cargo test` leaves it), run pytest on crates/python/tests.
# The package is built as a plain `pip install` builds it (release profile; the first build takes
# a few minutes, later ones only recompile what changed).
# Repeated runs skip what is already done: the venv and its tools, and the package install when
# no source file is newer than the last install.
# Usage: crates/python/test.sh [pytest arguments]      (from anywhere)
set -euo pipefail
cd "$(dirname "$0")/../.."

PY=${PYTHON:-$(command -v /usr/bin/python3 || command -v python3)}
TARGET=$(realpath -m "${CARGO_TARGET_DIR:-target}")
VENV=$TARGET/venv/python
STAMP=$VENV/.softswitch-installed

if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
if ! "$VENV/bin/python" -c "import maturin, pytest, numpy" 2>/dev/null; then
  "$VENV/bin/pip" install -q "maturin>=1.9.4,<2" pytest numpy
fi

# reinstall when a source the extension is built from changed since the last install
if [ ! -f "$STAMP" ] || [ -n "$(find Cargo.toml Cargo.lock crates/core crates/study crates/plot crates/python \
      -path crates/python/tests -prune -o -path crates/python/.venv -prune -o -type f -newer "$STAMP" -print -quit)" ]; then
  echo "building and installing the softswitch Python package"
  PATH="$VENV/bin:$PATH" "$VENV/bin/pip" install -q --no-build-isolation --no-deps --force-reinstall \
    ./crates/python
  touch "$STAMP"
fi

cargo build -q --profile test -p softswitch-cli --bin softswitch
export SOFTSWITCH_BIN="$TARGET/debug/softswitch"

"$VENV/bin/python" -m pytest -q -p no:cacheprovider crates/python/tests "$@"
