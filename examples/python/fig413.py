"""Thesis Fig 4.13 from Python: efficiency against control valve duty for throttling control,
PWM without a soft switch and PWM with the soft switch, on the baseline preset.

    pip install ./crates/python matplotlib
    python examples/python/fig413.py [--points 91] [--out out/fig413-python.png]

The duty axis is swept in parallel in Rust (the adaptive solver, as `softswitch sweep`).
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import softswitch  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
LABELS = {
    "throttling": "throttling control",
    "none": "PWM without soft switch",
    "soft-switch": "PWM with soft switch",
}


def is_invalid(row):
    """Whether a row's report failed a validity check (status `invalid`, or `valid` false)."""
    return row["status"] == "invalid" or str(row.get("valid", "")).lower() == "false"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default=str(ROOT / "presets" / "baseline.toml"))
    ap.add_argument("--points", type=int, default=91, help="command duties from 5 %% to 95 %%")
    ap.add_argument("--threads", type=int, default=None, help="worker threads (default: every core)")
    ap.add_argument("--out", default="out/fig413-python.png")
    args = ap.parse_args()

    rows = softswitch.sweep(
        args.preset,
        axes={"duty": np.linspace(0.05, 0.95, args.points)},
        circuits=list(LABELS),
        threads=args.threads,
        frame=False,
    )
    fig, ax = plt.subplots(figsize=(7, 4.5))
    invalid = [r for r in rows if is_invalid(r)]
    for circuit, label in LABELS.items():
        ok = [r for r in rows if r["circuit"] == circuit and r["status"] == "ok" and not is_invalid(r)]
        x = [100 * r["control_valve_duty"] for r in ok]
        y = [100 * r["efficiency"] for r in ok]
        ax.plot(x, y, label=label, marker="." if circuit != "throttling" else None)
    if invalid:
        # a report that failed a validity check is not a result: shown apart, never on a line
        ax.scatter(
            [100 * r["control_valve_duty"] for r in invalid],
            [100 * r["efficiency"] for r in invalid],
            marker="x",
            color="red",
            label="not valid (see the row's warnings)",
            zorder=3,
        )
    failed = sum(r["status"] == "failed" for r in rows)
    ax.set_xlabel("control valve duty (%)")
    ax.set_ylabel("efficiency (%)")
    ax.set_title("Fig 4.13: efficiency against control valve duty (baseline)")
    ax.set_xlim(0, 100)
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out} ({len(rows)} rows, {len(invalid)} not valid, {failed} failed)")


if __name__ == "__main__":
    main()
