"""The machine a bench ran on, printed first by every bench.

Figures from this 2-core machine change with its load (other jobs) and with the CPU a session
gets, so each bench states both before it measures: a figure is "quiet" only when the load
average before the run is below 1.
"""

from __future__ import annotations

import os
from pathlib import Path


def cpu_model() -> str:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return "unknown CPU"
    model, flags = "unknown CPU", set()
    for line in text.splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "model name" and model == "unknown CPU":
            model = value.strip()
        elif key.strip() == "flags" and not flags:
            flags = set(value.split())
    simd = next((f.upper() for f in ("avx512f", "avx2", "avx", "sse4_2") if f in flags), "")
    return f"{model}{', ' + simd if simd else ''}"


def announce() -> None:
    """One line: CPU, cores, load average over 1/5/15 min before the run, quiet or loaded."""
    load = os.getloadavg()
    state = "quiet" if load[0] < 1.0 else "LOADED (figures are not quiet-machine figures)"
    print(
        f"machine: {cpu_model()}, {os.cpu_count()} cores; load average before the run "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}: {state}",
        flush=True,
    )
