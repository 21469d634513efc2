#!/usr/bin/env python3
"""Wall per period of the thesis Euler solver: the Rust CLI next to the numba reference
(thesis_euler.py, the same equations in the same order), measured side by side, alternating,
median of N runs.

"Per period" is counted the same way on both sides: the wall of the whole simulation to cyclic
steady state, the step check included where it runs, divided by the periods simulated (6 for
the baseline; the check adds one period at twice the step, 75,000 steps, so a run with the
check is 0.975 M steps, one without 0.9 M; before 2026-12-24 the check was a rerun at half the
step, 300,000 steps). The Rust's is the `wall_time_s` of
`softswitch simulate PRESET --json` (the CLI times `simulate_with`: model build, periods,
check; not the process start, the preset parsing or the JSON). The numba's is the wall of
`thesis_euler.simulate` (the jitted periods, the per-period report and steady-state rule in
Python, the check), after a JIT warm-up that is excluded and reported separately.

The CLI cannot leave the check out, so the Rust's wall without it is an estimate, pro rata by
steps (wall * steps / (steps + check_steps): every step of either run does the same work), and
labelled as such.

Usage: bench.py [--binary target/release/softswitch] [--preset presets/baseline.toml] [--runs 5]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import thesis_euler as te  # noqa: E402


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def rust_run(binary: str, preset: str) -> dict:
    """One `simulate --json` run: its wall, periods and steps."""
    r = te.rust_json(binary, preset)
    st = r["stats"]
    return {
        "wall": r["wall_time_s"],
        "periods": r["periods_simulated"],
        "steps": st["steps"],
        "check_steps": st["check_steps"],
        "efficiency": r["efficiency"],
    }


def numba_run(p: dict, c, check: bool) -> dict:
    t0 = time.perf_counter()
    rep = te.simulate(p, c, check=check)
    wall = time.perf_counter() - t0
    return {
        "wall": wall,
        "periods": rep["periods_simulated"],
        "steps": rep["steps"],
        "check_steps": rep["check_steps"],
        "efficiency": rep["efficiency"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--binary", default="target/release/softswitch", help="the Rust CLI to time")
    ap.add_argument("--preset", default="presets/baseline.toml")
    ap.add_argument("--runs", type=int, default=5, help="runs of each, alternating (median)")
    a = ap.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        p = te.load_case(te.rust_case(a.binary, a.preset, tmp))
    c = te.coefficients(p)
    jit = te.warm_up(c)

    rows = {"rust": [], "numba": [], "numba_nocheck": []}
    for _ in range(a.runs):
        # alternate, so a change in the machine's load touches every column alike
        rows["rust"].append(rust_run(a.binary, a.preset))
        rows["numba"].append(numba_run(p, c, True))
        rows["numba_nocheck"].append(numba_run(p, c, False))

    # the same computation: the same figures (thesis_euler.py --compare checks every period)
    eff = {k: v[0]["efficiency"] for k, v in rows.items()}
    if len(set(eff.values())) != 1:
        print(f"warning: the efficiencies differ: {eff}", file=sys.stderr)

    def per_period_all(runs, pro_rata_no_check=False):
        ms = []
        for r in runs:
            w = r["wall"]
            if pro_rata_no_check:
                w = w * r["steps"] / (r["steps"] + r["check_steps"])
            ms.append(1e3 * w / r["periods"])
        return ms

    def per_period(runs, pro_rata_no_check=False):
        return statistics.median(per_period_all(runs, pro_rata_no_check))

    def spread(runs, pro_rata_no_check=False):
        ms = per_period_all(runs, pro_rata_no_check)
        return f"{min(ms):.2f}-{max(ms):.2f}"

    def ns_per_step(runs):
        return statistics.median(
            1e9 * r["wall"] / (r["steps"] + r["check_steps"]) for r in runs
        )

    rust = per_period(rows["rust"])
    rust_nc = per_period(rows["rust"], pro_rata_no_check=True)
    nb = per_period(rows["numba"])
    nb_nc = per_period(rows["numba_nocheck"])
    r0, n0 = rows["rust"][0], rows["numba"][0]

    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, {platform.platform()}; "
          f"load average {os.getloadavg()[0]:.2f} (1 min, at the end)")
    print(f"python {platform.python_version()}, numba {te.numba_version()}, numpy {te.np.__version__}")
    print(f"binary: {a.binary}; preset: {a.preset}; {a.runs} runs each, alternating, median")
    print(f"numba JIT warm-up (compile, excluded): {jit:.2f} s")
    print(f"periods simulated: Rust {r0['periods']}, numba {n0['periods']}; steps {r0['steps']} + "
          f"{r0['check_steps']} check steps (numba {n0['steps']} + {n0['check_steps']})")
    print()
    print("| what | ms per period (median) | range | ns per step | ratio Rust/numba |")
    print("|---|---:|---:|---:|---:|")
    print(f"| numba, with the step check | {nb:.2f} | {spread(rows['numba'])} | "
          f"{ns_per_step(rows['numba']):.0f} | |")
    print(f"| Rust `simulate --json`, with the check (the CLI's default) | {rust:.2f} | {spread(rows['rust'])} | "
          f"{ns_per_step(rows['rust']):.0f} | {rust / nb:.2f} |")
    print(f"| numba, without the check | {nb_nc:.2f} | {spread(rows['numba_nocheck'])} | "
          f"{ns_per_step(rows['numba_nocheck']):.0f} | |")
    print(f"| Rust without the check (estimate: pro rata by steps; the CLI always checks) | "
          f"{rust_nc:.2f} | {spread(rows['rust'], True)} | (as above) | {rust_nc / nb_nc:.2f} |")
    print()
    print("ms per period: the simulation's wall (check included where it runs) over the periods "
          "simulated; ns per step: the same wall over every step it took (check steps included). "
          "Ratio > 1: the Rust is slower.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
