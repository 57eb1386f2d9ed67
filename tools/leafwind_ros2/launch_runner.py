"""Supervise the processes of a launch by the real launch's rules (launch, jazzy).

- Children stay in the launcher's process group, so a terminal's Ctrl-C (SIGINT to the whole
  group) reaches every one of them once. On that SIGINT the launcher itself sends no further
  SIGINT (as launch's ``Shutdown(due_to_sigint=True)``), unless ``noninteractive`` (``-n``).
  A second SIGINT is ignored ("... again, ignoring...").
- A shutdown for any other reason (a process with ``on_exit: shutdown`` exited, SIGTERM to the
  launcher, a process that could not start) sends SIGINT to every running process.
- Escalation per process, counted from the shutdown: SIGTERM after ``sigterm_timeout`` s,
  SIGKILL ``sigkill_timeout`` s later (launch's ``sigterm_timeout`` / ``sigkill_timeout``
  launch configurations, 5 and 5 by default). Signals go to the process, not its group.
- A process that exits without ``on_exit: shutdown`` does not stop the others; with ``respawn``
  it is started again (after ``respawn_delay``) unless the launch is shutting down. The launch
  ends when no process is left.

Where this launcher differs on purpose (docs/ros2cli.md): SIGTERM to the launcher stops the
children like a shutdown (the real launch cancels itself and may leave them orphaned), and the
exit code is 1 when any process died abnormally (non-zero exit code or killed by a signal),
during the run or the stop, or could not start; the real ``ros2 launch`` returns 0 then.
"""

from __future__ import annotations

import shlex
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from dataclasses import dataclass
from typing import IO

from .launch_file import ProcessSpec
from .verb_run import child_env

_POLL_S = 0.05


@dataclass
class _Running:
    spec: ProcessSpec
    name: str
    proc: subprocess.Popen | None
    reader: threading.Thread | None
    done: bool = False
    respawn_at: float | None = None  # monotonic time of a pending respawn


class Supervisor:
    def __init__(
        self,
        specs: list[ProcessSpec],
        out: IO[str] | None = None,
        sigterm_timeout: float = 5.0,
        sigkill_timeout: float = 5.0,
        noninteractive: bool = False,
    ) -> None:
        self.specs = specs
        self.out = out or sys.stdout
        self.sigterm_timeout = sigterm_timeout
        self.sigkill_timeout = sigkill_timeout
        self.noninteractive = noninteractive
        self._lock = threading.Lock()
        self._counts: Counter[str] = Counter()
        self.failed: list[tuple[str, int]] = []  # (process name, exit code) of abnormal ends
        self._signals: list[int] = []  # received, handled by the main loop
        self._sigint_seen = False
        self._shutdown_at: float | None = None
        self._escalated = 0  # 0: none, 1: SIGTERM sent, 2: SIGKILL sent
        self._running: list[_Running] = []

    def log(self, level: str, who: str, text: str) -> None:
        with self._lock:
            self.out.write(f"[{level}] [{who}]: {text}\n")
            self.out.flush()

    def _pump(self, name: str, stream: IO[bytes]) -> None:
        for line in iter(stream.readline, b""):
            text = line.decode(errors="replace").rstrip("\n")
            with self._lock:
                self.out.write(f"[{name}] {text}\n")
                self.out.flush()
        stream.close()

    def _start(self, spec: ProcessSpec, name: str | None = None) -> _Running:
        if name is None:
            self._counts[spec.label] += 1
            name = f"{spec.label}-{self._counts[spec.label]}"
        env = child_env()
        env.setdefault("PYTHONUNBUFFERED", "1")  # line-by-line output of Python nodes
        env.update(spec.env)
        try:
            proc = subprocess.Popen(
                spec.cmd,
                env=env,
                cwd=spec.cwd,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
            )
        except OSError as exc:  # e.g. an executable cmd that does not exist
            self.failed.append((name, -1))
            self.log("ERROR", "launch", f"cannot start '{shlex.join(spec.cmd)}': {exc}")
            self._begin_shutdown(send_sigint=True)
            return _Running(spec, name, None, None, done=True)
        reader = threading.Thread(target=self._pump, args=(name, proc.stdout), daemon=True)
        reader.start()
        self.log("INFO", name, f"process started with pid [{proc.pid}]")
        return _Running(spec, name, proc, reader)

    def _on_signal(self, signum: int, _frame: object) -> None:
        self._signals.append(signum)  # only a note: the loop acts on it

    def run(self) -> int:
        """Start everything and supervise until no process is left; 1 if any died abnormally
        or could not start, else 0."""
        if not self.specs:
            self.log("INFO", "launch", "no processes to launch")
            return 0
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            for spec in self.specs:
                self._handle_signals()
                if self._shutdown_at is not None:
                    break
                self._running.append(self._start(spec))
            while not all(r.done for r in self._running):
                self._handle_signals()
                self._reap()
                self._escalate()
                time.sleep(_POLL_S)
        finally:
            for s, handler in old.items():
                signal.signal(s, handler)
        for r in self._running:
            if r.reader is not None:
                r.reader.join(timeout=2.0)
        return 1 if self.failed else 0

    def _handle_signals(self) -> None:
        while self._signals:
            signum = self._signals.pop(0)
            if signum == signal.SIGINT:
                if self._sigint_seen:
                    self.log(
                        "WARNING",
                        "launch",
                        "user interrupted with ctrl-c (SIGINT) again, ignoring...",
                    )
                    continue
                self._sigint_seen = True
                self.log("WARNING", "launch", "user interrupted with ctrl-c (SIGINT)")
                # The terminal sent SIGINT to the whole group: the children have it already.
                self._begin_shutdown(send_sigint=self.noninteractive)
            else:
                self.log(
                    "WARNING", "launch", f"received {signal.Signals(signum).name}, shutting down"
                )
                self._begin_shutdown(send_sigint=True)

    def _begin_shutdown(self, send_sigint: bool) -> None:
        if self._shutdown_at is not None:
            return
        self._shutdown_at = time.monotonic()
        for r in self._running:
            if r.proc is None:  # a pending respawn: not started any more
                r.done = True
        if send_sigint:
            self._signal_all(signal.SIGINT, "INFO")

    def _signal_all(self, sig: signal.Signals, level: str) -> None:
        for r in self._running:
            if r.proc is None or r.done or r.proc.poll() is not None:
                continue
            self.log(level, r.name, f"sending signal '{sig.name}' to process[{r.name}]")
            try:
                r.proc.send_signal(sig)
            except ProcessLookupError:
                pass

    def _escalate(self) -> None:
        if self._shutdown_at is None:
            return
        elapsed = time.monotonic() - self._shutdown_at
        steps = (
            (1, self.sigterm_timeout, "SIGINT", signal.SIGTERM),
            (2, self.sigterm_timeout + self.sigkill_timeout, "SIGTERM", signal.SIGKILL),
        )
        for step, at, before, sig in steps:
            if self._escalated < step and elapsed >= at:
                self._escalated = step
                for r in self._running:
                    if r.proc is not None and not r.done and r.proc.poll() is None:
                        wait = self.sigterm_timeout if step == 1 else self.sigkill_timeout
                        self.log(
                            "ERROR",
                            r.name,
                            f"process[{r.name}] failed to terminate "
                            f"'{wait:g}' seconds after receiving "
                            f"'{before}', escalating to '{sig.name}'",
                        )
                self._signal_all(sig, "WARNING")

    def _reap(self) -> None:
        now = time.monotonic()
        for i, r in enumerate(self._running):
            if r.done:
                continue
            if r.proc is None:  # waiting to respawn
                if self._shutdown_at is not None:
                    r.done = True
                elif r.respawn_at is not None and now >= r.respawn_at:
                    self._running[i] = self._start(r.spec, r.name)
                continue
            if r.proc.poll() is None:
                continue
            r.reader.join(timeout=1.0)  # its last lines before the verdict
            rc = r.proc.returncode
            if rc == 0:
                self.log("INFO", r.name, f"process has finished cleanly [pid {r.proc.pid}]")
            else:
                self.failed.append((r.name, rc))
                self.log(
                    "ERROR",
                    r.name,
                    f"process has died [pid {r.proc.pid}, exit code {rc}, "
                    f"cmd '{shlex.join(r.spec.cmd)}'].",
                )
            if r.spec.shutdown_on_exit:
                r.done = True
                if self._shutdown_at is None:
                    how = "exited cleanly" if rc == 0 else f"died with exit code {rc}"
                    self.log(
                        "INFO" if rc == 0 else "ERROR",
                        "launch",
                        f"process {r.name} {how} (on_exit: shutdown); stopping the others",
                    )
                    self._begin_shutdown(send_sigint=True)
            elif r.spec.respawn and self._shutdown_at is None:
                self._running[i] = _Running(
                    r.spec, r.name, None, None, respawn_at=now + r.spec.respawn_delay
                )
            else:
                r.done = True
