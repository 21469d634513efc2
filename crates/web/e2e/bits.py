"""Native and wasm32 give the same bits (crates/web/test.sh): every preset's report figures from
`softswitch simulate --json` with each solver against those the wasm32 build printed under Node
(bits.mjs, JSON on stdin). Both sides print shortest round-trip decimals, which Python's float()
reads back exactly, so equal floats are equal bits."""

import json
import subprocess
import sys
from pathlib import Path

root = Path(__file__).resolve().parents[3]
binary = sys.argv[1]
wasm = json.load(sys.stdin)
native = {}
for preset in sorted((root / "presets").glob("*.toml")):
    for solver in ("euler", "adaptive"):
        o = subprocess.run([binary, "simulate", str(preset), "--json", "--solver", solver],
                           cwd=root, capture_output=True, text=True)
        # exit 4: the report is printed but failed a validity check (flow-high's pressure rating)
        if o.returncode not in (0, 4):
            sys.exit(f"{preset.name} {solver}: softswitch exited {o.returncode}: {o.stderr}")
        native[f"{preset.stem} {solver}"] = json.loads(o.stdout)

bad = []
if sorted(native) != sorted(wasm):
    bad.append(f"runs differ: native {sorted(native)}, wasm {sorted(wasm)}")
for run in sorted(set(native) & set(wasm)):
    for field, w in wasm[run].items():
        n = native[run][field]
        if float(n).hex() != float(w).hex():
            bad.append(f"{run} {field}: native {float(n).hex()} wasm32 {float(w).hex()}")
if bad:
    sys.exit("native and wasm32 differ:\n" + "\n".join(bad))
print(f"native and wasm32 agree bit for bit: {len(wasm)} runs x {len(next(iter(wasm.values())))} figures")
