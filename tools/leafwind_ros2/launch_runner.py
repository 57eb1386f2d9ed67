"""Supervise the processes of a launch: prefixed output, clean shutdown, exit status.

Each child runs in its own process group and gets exactly one SIGINT, from us (the real launch
leaves children in its group, so a terminal Ctrl-C plus launch's own SIGINT reach an rclpy node
twice and it dies with exit code -2 instead of finishing cleanly). Whoever has not exited after
``sigterm_timeout`` gets SIGTERM, then SIGKILL after ``sigkill_timeout``; signals go to the
child's whole group, so what a shell ``executable`` started stops too. The price: if this
supervisor itself is SIGKILLed, its children keep running (as with the real launch).

Unlike the real launch, a process that dies (non-zero exit or killed by a signal) stops all the
others: for a rig a half-running pipeline is useless.
"""

from __future__ import annotations

import os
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


@dataclass
class _Running:
    spec: ProcessSpec
    name: str
    proc: subprocess.Popen
    reader: threading.Thread


class Supervisor:
    def __init__(self, specs: list[ProcessSpec], out: IO[str] | None = None,
                 sigterm_timeout: float = 5.0, sigkill_timeout: float = 5.0) -> None:
        self.specs = specs
        self.out = out or sys.stdout
        self.sigterm_timeout = sigterm_timeout
        self.sigkill_timeout = sigkill_timeout
        self._lock = threading.Lock()
        self._counts: Counter[str] = Counter()
        self._stop_reason: str | None = None
        self.failed: list[tuple[str, int]] = []
        self._reported: set[int] = set()  # processes whose exit was already printed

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
        proc = subprocess.Popen(spec.cmd, env=env, cwd=spec.cwd, stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                process_group=0)
        reader = threading.Thread(target=self._pump, args=(name, proc.stdout), daemon=True)
        reader.start()
        self.log("INFO", name, f"process started with pid [{proc.pid}]")
        return _Running(spec, name, proc, reader)

    def _on_signal(self, signum: int, _frame: object) -> None:
        if self._stop_reason is None:
            sig = signal.Signals(signum).name
            self._stop_reason = sig
            self.log("WARNING", "launch", f"user interrupted with ctrl-c ({sig})"
                     if signum == signal.SIGINT else f"received {sig}, shutting down")

    def run(self) -> int:
        """Start everything, wait; 0 if all ended cleanly or on request, 1 if one failed."""
        if not self.specs:
            self.log("INFO", "launch", "no processes to launch")
            return 0
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        running: list[_Running] = []
        try:
            for spec in self.specs:
                if self._stop_reason:
                    break
                try:
                    running.append(self._start(spec))
                except OSError as exc:  # e.g. an executable cmd that does not exist
                    self.failed.append((spec.label, -1))
                    self._stop_reason = f"cannot start '{shlex.join(spec.cmd)}': {exc}"
                    self.log("ERROR", "launch", f"{self._stop_reason}; stopping the others")
            self._watch(running)
            self._shutdown(running)
        finally:
            for s, handler in old.items():
                signal.signal(s, handler)
        for r in running:
            r.reader.join(timeout=2.0)
        return 1 if self.failed else 0

    def _finished(self, r: _Running) -> None:
        self._reported.add(id(r))
        rc = r.proc.returncode
        if rc == 0:
            self.log("INFO", r.name, f"process has finished cleanly [pid {r.proc.pid}]")
        else:
            self.log("ERROR", r.name, f"process has died [pid {r.proc.pid}, exit code {rc}, "
                                      f"cmd '{shlex.join(r.spec.cmd)}'].")

    def _watch(self, running: list[_Running]) -> None:
        while self._stop_reason is None:
            pending = [(i, r) for i, r in enumerate(running) if id(r) not in self._reported]
            if not pending:
                return  # everything finished (cleanly: a failure would have returned)
            for i, r in pending:
                if r.proc.poll() is None:
                    continue
                r.reader.join(timeout=1.0)  # its last lines before the verdict
                self._finished(r)
                rc = r.proc.returncode
                if r.spec.respawn and not r.spec.shutdown_on_exit and self._stop_reason is None:
                    time.sleep(r.spec.respawn_delay)
                    running[i] = self._start(r.spec, r.name)
                    continue
                if rc != 0:
                    self.failed.append((r.name, rc))
                    self._stop_reason = f"process {r.name} died with exit code {rc}"
                    self.log("ERROR", "launch", f"{self._stop_reason}; stopping the others")
                    return
                if r.spec.shutdown_on_exit:
                    self._stop_reason = f"process {r.name} exited (on_exit: shutdown)"
                    self.log("INFO", "launch", self._stop_reason)
                    return
            time.sleep(0.05)

    def _shutdown(self, running: list[_Running]) -> None:
        for sig, timeout in ((signal.SIGINT, self.sigterm_timeout),
                             (signal.SIGTERM, self.sigkill_timeout), (signal.SIGKILL, 5.0)):
            alive = [r for r in running if r.proc.poll() is None]
            if not alive:
                break
            for r in alive:
                level = "INFO" if sig == signal.SIGINT else "WARNING"
                self.log(level, r.name, f"sending signal '{sig.name}' to process[{r.name}]")
                try:
                    os.killpg(r.proc.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline and any(r.proc.poll() is None for r in alive):
                time.sleep(0.05)
        for r in running:
            if id(r) not in self._reported and r.proc.poll() is not None:
                r.reader.join(timeout=1.0)
                self._finished(r)
