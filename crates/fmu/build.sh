#!/usr/bin/env bash
# Build the FMU: crates/fmu/dist/softswitch.fmu, FMI 2.0 co-simulation for x86_64 Linux
# (binaries/linux64/softswitch.so), its modelDescription.xml generated from the core's key table
# with the start values of PRESET, which goes into resources/case.toml.
# Usage: crates/fmu/build.sh [PRESET]          (default presets/baseline.toml; from anywhere)
# SOFTSWITCH_FMU_PROFILE=test builds with cargo's test profile instead of release (test.sh does,
# to reuse what `cargo test` compiled).
set -euo pipefail
PRESET=$(realpath "${1:-$(dirname "$0")/../../presets/baseline.toml}")
cd "$(dirname "$0")/../.."

PY=${PYTHON:-$(command -v /usr/bin/python3 || command -v python3)}
case "$(uname -s)-$(uname -m)" in
  Linux-x86_64) PLATFORM=linux64 ;;
  *) echo "build.sh: only x86_64 Linux (FMI platform linux64) is set up" >&2; exit 1 ;;
esac

TARGET=$(realpath -m "${CARGO_TARGET_DIR:-target}")
PROFILE=${SOFTSWITCH_FMU_PROFILE:-release}
case "$PROFILE" in
  dev | test) OUT=$TARGET/debug ;;
  *) OUT=$TARGET/$PROFILE ;;
esac
cargo build -q --profile "$PROFILE" -p softswitch-fmu
STAGE=$TARGET/fmu-stage
rm -rf "$STAGE"
mkdir -p "$STAGE/binaries/$PLATFORM" crates/fmu/dist
GUID=$("$OUT/softswitch-fmu-description" "$PRESET" "$STAGE")
cp "$OUT/libsoftswitch_fmu.so" "$STAGE/binaries/$PLATFORM/softswitch.so"
"$PY" - "$STAGE" crates/fmu/dist/softswitch.fmu <<'PYEOF'
import pathlib, sys, zipfile
src, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
    for p in sorted(src.rglob("*")):
        if p.is_file():
            z.write(p, p.relative_to(src).as_posix())
PYEOF
echo "wrote crates/fmu/dist/softswitch.fmu (preset $(basename "$PRESET"), GUID $GUID)"
