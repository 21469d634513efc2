#!/usr/bin/env bash
# Build the FMU: crates/fmu/dist/softswitch.fmu, FMI 2.0 co-simulation for x86_64 Linux
# (binaries/linux64/softswitch.so), its modelDescription.xml generated from the core's key table
# with the start values of PRESET, which goes into resources/case.toml.
# Usage: crates/fmu/build.sh [PRESET]          (default presets/baseline.toml; from anywhere)
set -euo pipefail
cd "$(dirname "$0")/../.."

PRESET=${1:-presets/baseline.toml}
PY=${PYTHON:-$(command -v /usr/bin/python3 || command -v python3)}
case "$(uname -s)-$(uname -m)" in
  Linux-x86_64) PLATFORM=linux64 ;;
  *) echo "build.sh: only x86_64 Linux (FMI platform linux64) is set up" >&2; exit 1 ;;
esac

cargo build --release -q -p softswitch-fmu
STAGE=target/fmu-stage
rm -rf "$STAGE"
mkdir -p "$STAGE/binaries/$PLATFORM" crates/fmu/dist
GUID=$(target/release/softswitch-fmu-description "$PRESET" "$STAGE")
cp target/release/libsoftswitch_fmu.so "$STAGE/binaries/$PLATFORM/softswitch.so"
"$PY" - "$STAGE" crates/fmu/dist/softswitch.fmu <<'PYEOF'
import pathlib, sys, zipfile
src, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
    for p in sorted(src.rglob("*")):
        if p.is_file():
            z.write(p, p.relative_to(src).as_posix())
PYEOF
echo "wrote crates/fmu/dist/softswitch.fmu (preset $PRESET, GUID $GUID)"
