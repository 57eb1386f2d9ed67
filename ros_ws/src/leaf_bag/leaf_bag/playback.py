"""Playback timing without ROS: bag time as a function of wall time, with rate and pause.

bag_now = anchor_bag + (wall - anchor_wall) * rate while playing, frozen while paused. Every
change of rate or pause state re-anchors, so the bag time is continuous.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable

from leaf_bag.errors import BagError


class PlaybackClock:
    def __init__(
        self,
        rate: float = 1.0,
        paused: bool = False,
        now: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] | None = None,
    ) -> None:
        """``now`` and ``sleep`` are the wall clock (injected by tests: a fake clock whose
        sleep advances it makes the schedule exact and independent of the machine)."""
        if not rate > 0:
            raise BagError(f"playback rate {rate} must be > 0")
        self._now = now
        self._sleep = sleep
        self._rate = rate
        self._paused = paused
        self._anchor_bag = 0
        self._anchor_wall = now()
        self.changed = threading.Condition()

    @property
    def rate(self) -> float:
        return self._rate

    @property
    def paused(self) -> bool:
        return self._paused

    def start(self, bag_ns: int) -> None:
        """Bag time ``bag_ns`` is now."""
        with self.changed:
            self._anchor_bag, self._anchor_wall = bag_ns, self._now()
            self.changed.notify_all()

    def bag_now(self) -> int:
        with self.changed:
            if self._paused:
                return self._anchor_bag
            return self._anchor_bag + int((self._now() - self._anchor_wall) * self._rate * 1e9)

    def _reanchor(self) -> None:
        self._anchor_bag = self.bag_now()
        self._anchor_wall = self._now()

    def set_rate(self, rate: float) -> None:
        if not (rate > 0 and math.isfinite(rate)):
            raise BagError(f"playback rate {rate} must be a finite number > 0")
        with self.changed:
            self._reanchor()
            self._rate = rate
            self.changed.notify_all()

    def pause(self) -> None:
        with self.changed:
            self._reanchor()
            self._paused = True
            self.changed.notify_all()

    def resume(self) -> None:
        with self.changed:
            self._reanchor()
            self._paused = False
            self.changed.notify_all()

    def wall_until(self, bag_ns: int) -> float:
        """Wall seconds until ``bag_ns`` is due (<= 0: due now; inf while paused: nothing is
        due while paused, not even a message at the paused time)."""
        with self.changed:
            if self._paused:
                return math.inf
            return (bag_ns - self.bag_now()) / 1e9 / self._rate

    def wait(self, timeout: float) -> None:
        """Sleep up to ``timeout`` s, waking early on a rate or pause change."""
        if self._sleep is not None:
            self._sleep(max(0.0, timeout))
            return
        with self.changed:
            self.changed.wait(timeout=max(0.0, timeout))


class LatenessStats:
    """How late the player published, in wall milliseconds behind the schedule."""

    def __init__(self, window: int = 100_000) -> None:
        self.samples: deque[float] = deque(maxlen=window)  # for the p99 (recent window)
        self.count = 0
        self.total_ms = 0.0
        self.max_ms = 0.0

    def add(self, late_s: float) -> None:
        ms = max(0.0, late_s) * 1e3
        self.samples.append(ms)
        self.count += 1
        self.total_ms += ms
        self.max_ms = max(self.max_ms, ms)

    def summary(self) -> dict[str, float]:
        if not self.count:
            return {"count": 0, "mean_ms": 0.0, "p99_ms": 0.0, "max_ms": 0.0}
        s = sorted(self.samples)
        return {
            "count": self.count,
            "mean_ms": self.total_ms / self.count,
            "p99_ms": s[min(len(s) - 1, int(0.99 * len(s)))],
            "max_ms": self.max_ms,
        }

    def text(self) -> str:
        d = self.summary()
        return (
            f"{d['count']} messages published; lateness mean {d['mean_ms']:.2f} ms, "
            f"p99 {d['p99_ms']:.2f} ms, max {d['max_ms']:.2f} ms"
        )
