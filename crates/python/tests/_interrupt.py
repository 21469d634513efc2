"""Ctrl-C in a child process, shared by the tests of sweeps, simulations and studies."""

import json
import signal
import subprocess
import sys
import time


def interrupt_after(template, code, delay, cwd, timeout=60):
    """Run `template` with `code` (Python, indented into its `{code}` slot) in a child, SIGINT it
    `delay` s after it prints "ready"; (how it ended: the child's last stdout line as JSON,
    seconds from the signal to the child's exit)."""
    src = template.format(code="\n".join("    " + l for l in code.strip().splitlines()))
    p = subprocess.Popen([sys.executable, "-c", src], cwd=cwd, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready", p.stderr.read()
        time.sleep(delay)
        sent = time.perf_counter()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=timeout)
        took = time.perf_counter() - sent
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    lines = out.strip().splitlines()
    assert lines, err
    return json.loads(lines[-1]), took
