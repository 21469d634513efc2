#!/usr/bin/env bash
# Tests of the FMU with FMPy: make a venv ($CARGO_TARGET_DIR/venv/fmu, target/ by default) with
# fmpy, numpy and pytest, build
# the FMU (build.sh) and the `softswitch` binary, run crates/fmu/tests with pytest: the FMU
# validates, 0.6 s of the baseline driven by a PWM input table gives the cyclic pressures and
# per-period energies of `softswitch simulate` within 0.5 %, 1 ms and 0.1 ms communication
# steps agree, the internal PWM runs to 4.7 s (in a subprocess with a timeout: it used to hang) and
# misuse (wrong GUID, calls out of order, a step past the stop time) is refused with a log line.
# Repeated runs skip the venv setup; cargo rebuilds only what changed.
# Usage: crates/fmu/test.sh [pytest arguments]      (from anywhere)
set -euo pipefail
cd "$(dirname "$0")/../.."

PY=${PYTHON:-$(command -v /usr/bin/python3 || command -v python3)}
TARGET=$(realpath -m "${CARGO_TARGET_DIR:-target}")
VENV=$TARGET/venv/fmu
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
if ! "$VENV/bin/python" -c "import fmpy, numpy, pytest" 2>/dev/null; then
  "$VENV/bin/pip" install -q fmpy numpy pytest
fi

# the test profile reuses what `cargo test --workspace` compiled (build.sh alone builds release)
SOFTSWITCH_FMU_PROFILE=test PYTHON="$VENV/bin/python" crates/fmu/build.sh
cargo build -q --profile test -p softswitch-cli --bin softswitch
export SOFTSWITCH_BIN="$TARGET/debug/softswitch"
export SOFTSWITCH_FMU="$PWD/crates/fmu/dist/softswitch.fmu"

"$VENV/bin/python" -m pytest -q -p no:cacheprovider crates/fmu/tests "$@"
