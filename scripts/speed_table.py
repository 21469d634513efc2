#!/usr/bin/env python3
"""Regenerate README's speed rows: run each benchmark command with an old and a new softswitch
binary, alternating, and print a markdown table of medians and ratios.

    python3 scripts/speed_table.py OLD_BINARY NEW_BINARY [--runs N]

Build the two binaries first (`cargo build --release -p softswitch-cli`, once on each commit,
into two target folders). The machines are shared and noisy, so each command runs N times
(default 3) per binary, old and new alternating, and the table quotes medians; the work
counters come from the new binary's `summary.md`. A benchmark, not a test: nothing here fails
on a slow machine.
"""
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

# (what, arguments after the binary; OUT is replaced by a fresh output folder)
BENCHMARKS = [
    ("thesis Euler, baseline", ["simulate", "presets/baseline.toml", "--json"]),
    ("adaptive, baseline", ["simulate", "presets/baseline.toml", "--json", "--solver", "adaptive"]),
    ("default sweep, 2 threads", ["sweep", "presets/baseline.toml", "--out", "OUT", "--quiet"]),
    (
        "first 3 evaluations of the shipped search, 2 threads",
        ["optimize", "presets/optimize/window.toml", "--budget", "3", "--no-recheck", "--out", "OUT", "--quiet"],
    ),
]


def run(binary, args):
    """Wall time of one run, s, and the `Work:` line of its summary (empty if none)."""
    with tempfile.TemporaryDirectory() as out:
        argv = [binary] + [out if a == "OUT" else a for a in args]
        start = time.perf_counter()
        done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        wall = time.perf_counter() - start
        # exit code 4: a result that failed a validity check was written; still a timed run
        if done.returncode not in (0, 4):
            sys.exit(f"{' '.join(argv)}: exit code {done.returncode}: {done.stderr.strip()}")
        work = ""
        summary = os.path.join(out, "summary.md")
        if os.path.exists(summary):
            m = re.search(r"^Work: .*$", open(summary).read(), re.M)
            work = m.group(0) if m else ""
        return wall, work


def main():
    args = sys.argv[1:]
    runs = 3
    if "--runs" in args:
        i = args.index("--runs")
        runs = int(args[i + 1])
        del args[i : i + 2]
    if len(args) != 2:
        sys.exit(__doc__)
    old, new = args
    print("| what | command | before | after | ratio |")
    print("|---|---|---|---|---|")
    for what, cmd in BENCHMARKS:
        times = {old: [], new: []}
        work = ""
        for _ in range(runs):
            for b in (old, new):
                wall, w = run(b, cmd)
                times[b].append(wall)
                if b == new and w:
                    work = w
        t_old, t_new = statistics.median(times[old]), statistics.median(times[new])
        shown = " ".join("DIR" if a == "OUT" else a for a in cmd)
        note = f" ({work[len('Work: '):].split(';')[0]})" if work else ""
        print(f"| {what}{note} | `softswitch {shown}` | {t_old:.3g} s | {t_new:.3g} s | {t_old / t_new:.2f}x |")


if __name__ == "__main__":
    main()
