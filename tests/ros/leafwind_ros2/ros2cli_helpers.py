"""Helpers of the ros2 command's integration tests (not a test module)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

SHIM = Path(sys.prefix) / "bin" / "ros2"


def ros2() -> str:
    """Path of the project's ros2 shim; skip only where a real ros2 replaces it."""
    if not SHIM.exists():
        other = shutil.which("ros2")
        if other:
            pytest.skip(f"a real ros2 is on PATH ({other}); the project's shim is not installed")
        pytest.fail(f"{SHIM} is missing: run ./leafwind setup (it installs the ros2 shim)")
    assert "leafwind_ros2" in SHIM.read_text(), f"{SHIM} is not the project's shim"
    return str(SHIM)


def run(
    args: list[str], env: dict[str, str], timeout: float = 60.0
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [ros2(), *args], env=env, capture_output=True, text=True, timeout=timeout
    )


def wait_for_output(proc, pattern: str, count: int = 1, timeout: float = 30.0) -> list[str]:
    """The first ``count`` matches of ``pattern`` in the output of a started Proc."""
    deadline = time.monotonic() + timeout
    while True:
        found = re.findall(pattern, proc.output())
        if len(found) >= count:
            return found
        if time.monotonic() > deadline or proc.p.poll() is not None:
            raise AssertionError(
                f"{count} x {pattern!r} not seen within {timeout} s "
                f"(exit code {proc.p.poll()}); output:\n{proc.output()}"
            )
        time.sleep(0.1)


def pid_gone(pid: int, timeout: float = 10.0) -> bool:
    """True once no process (not even a zombie) has this pid."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not Path(f"/proc/{pid}").exists():
            return True
        time.sleep(0.05)
    return False
