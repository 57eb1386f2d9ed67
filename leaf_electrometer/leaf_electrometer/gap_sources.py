"""Gap time series that drive the virtual electrometer: a function, a CSV file, or live samples.

Each source maps instrument time t [s since the server started] to gap [m] for an array of t.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np

from leaf_electrometer.errors import InstrumentError

GapFunction = Callable[[np.ndarray], np.ndarray]


def flapping_gap(freq_hz: float = 5.0, amp_m: float = 5e-3, cut: float = 0.3) -> GapFunction:
    """A leaf flapping at ``freq_hz``: gap = amp * max(0, sin(2 pi f t) - cut)/(1 - cut).

    ``cut`` in [0, 1) sets the time in contact (0.3 -> ~40 % of each cycle). The first contact
    is at t = (pi - asin(cut)) / (2 pi f).
    """
    if not 0.01 <= freq_hz <= 1000.0:
        raise InstrumentError(f"flapping freq_hz={freq_hz!r} is outside 0.01..1000 Hz")
    if not 0.0 < amp_m <= 0.1:
        raise InstrumentError(f"flapping amp_m={amp_m!r} is outside (0, 0.1] m")
    if not 0.0 <= cut < 1.0:
        raise InstrumentError(f"flapping cut={cut!r} is outside [0, 1)")

    def gap(t: np.ndarray) -> np.ndarray:
        s = np.sin(2.0 * math.pi * freq_hz * np.asarray(t, dtype=float))
        return amp_m * np.maximum(0.0, s - cut) / (1.0 - cut)

    return gap


def parse_gap_spec(spec: str) -> GapFunction:
    """``flap:freq_hz=5,amp_m=1e-3,cut=0.3`` or ``file:/path/gap.csv`` (see CsvGap)."""
    kind, _, rest = spec.partition(":")
    if kind == "file":
        return CsvGap(rest)
    if kind == "flap":
        kwargs = {}
        for item in filter(None, rest.split(",")):
            key, _, val = item.partition("=")
            if key not in ("freq_hz", "amp_m", "cut"):
                raise InstrumentError(
                    f"gap spec {spec!r}: unknown key {key!r} (allowed: freq_hz, amp_m, cut)"
                )
            try:
                kwargs[key] = float(val)
            except ValueError:
                raise InstrumentError(f"gap spec {spec!r}: {key}={val!r} is no number") from None
        return flapping_gap(**kwargs)
    raise InstrumentError(f"gap spec {spec!r}: expected 'flap:...' or 'file:<path>'")


class CsvGap:
    """(time_s, gap_m) rows from a CSV/TSV file, linearly interpolated, looped when ``loop``."""

    def __init__(self, path: str | Path, loop: bool = True) -> None:
        from leaf_electrometer.file_sources import read_table

        t, g = read_table(path)
        if t.size < 2:
            raise InstrumentError(f"gap file {path}: needs at least 2 rows, has {t.size}")
        self.t = t - t[0]
        self.g = g
        self.period = float(self.t[-1])
        self.loop = loop

    def __call__(self, t: np.ndarray) -> np.ndarray:
        tt = np.asarray(t, dtype=float)
        if self.loop and self.period > 0:
            tt = np.mod(tt, self.period)
        return np.interp(tt, self.t, self.g)


class LiveGap:
    """Gap samples pushed as they arrive (e.g. from /rig/world/state); held after the last one.

    Before the first sample the laminae are taken as apart by ``initial_gap_m``.
    """

    def __init__(self, initial_gap_m: float = 1e-3, keep: int = 2000) -> None:
        self._lock = threading.Lock()
        self._t = np.empty(0)
        self._g = np.empty(0)
        self._initial = initial_gap_m
        self._keep = keep
        self.received = 0
        # before the first state the gap is a guess: transitions before it are not truth
        self.valid_from = float("inf")

    def push(self, t_s: float, gap_m: float) -> None:
        with self._lock:
            if self._t.size and t_s <= self._t[-1]:
                return  # out-of-order or duplicate sample: the newer one already holds
            self._t = np.append(self._t[-self._keep :], t_s)
            self._g = np.append(self._g[-self._keep :], max(gap_m, 0.0))
            self.received += 1
            if self.received == 1:
                self.valid_from = t_s

    def push_many(self, t_s: np.ndarray, gap_m: np.ndarray) -> int:
        """A block of samples in time order at once (one copy, not one per sample as
        ``push`` makes); those not after the newest held are dropped. Returns how many
        were taken."""
        t = np.asarray(t_s, dtype=float)
        g = np.maximum(np.asarray(gap_m, dtype=float), 0.0)
        with self._lock:
            # as push one by one: a sample counts when it is after every one before it
            last = self._t[-1] if self._t.size else -np.inf
            keep = t > np.maximum.accumulate(np.concatenate([[last], t]))[:-1]
            if not keep.all():
                t, g = t[keep], g[keep]
            if not t.size:
                return 0
            self._t = np.concatenate([self._t[-self._keep :], t])
            self._g = np.concatenate([self._g[-self._keep :], g])
            if self.received == 0:
                self.valid_from = float(t[0])
            self.received += int(t.size)
            return int(t.size)

    def horizon(self) -> float:
        """Time of the newest sample: integrating beyond it would freeze a guess."""
        with self._lock:
            return float(self._t[-1]) if self._t.size else float("-inf")

    def __call__(self, t: np.ndarray) -> np.ndarray:
        with self._lock:
            if not self._t.size:
                return np.full(np.shape(t), self._initial)
            return np.interp(np.asarray(t, dtype=float), self._t, self._g)
