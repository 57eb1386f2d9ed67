"""Test helpers shared by conftest.py and tests that need them outside fixtures (module-scoped
rigs): private ROS_DOMAIN_IDs and started processes. Importable from every test because
pytest puts tests/ (the rootdir conftest's folder) on sys.path."""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import tempfile
from pathlib import Path

_LOCK_DIR = Path(tempfile.gettempdir()) / "leafwind_domains"


def take_domain() -> tuple[int, object]:
    _LOCK_DIR.mkdir(exist_ok=True)
    start = os.getpid() % 100
    for k in range(100):
        dom = 1 + (start + k) % 100
        fh = open(_LOCK_DIR / f"{dom}.lock", "w")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return dom, fh
        except OSError:
            fh.close()
    raise RuntimeError("no free ROS_DOMAIN_ID in 1..100 (100 tests running at once?)")


class Proc:
    """A started command whose output is collected; stopped with SIGINT, then SIGKILL."""

    def __init__(self, args: list[str], env: dict[str, str], cwd: Path | None = None) -> None:
        self.args = args
        self.log = tempfile.TemporaryFile(mode="w+")
        self.p = subprocess.Popen(
            args,
            env=env,
            cwd=cwd,
            stdout=self.log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )

    def output(self) -> str:
        self.log.flush()
        self.log.seek(0)
        return self.log.read()

    def stop(self, timeout: float = 10.0) -> int:
        if self.p.poll() is None:
            os.killpg(self.p.pid, signal.SIGINT)
            try:
                self.p.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.p.pid, signal.SIGKILL)
                self.p.wait(5)
        return self.p.returncode
