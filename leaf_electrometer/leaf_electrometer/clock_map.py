"""Instrument time -> host time, robust to a busy host (no rclpy).

Every observation is a *lower bound* on host-minus-instrument time: the host reads its clock
just before it sends a command that makes the instrument take a reading now (``:INIT``,
``:READ?``), so that reading was taken no earlier than the host time read. A busy host (a
thread that lost the CPU or the GIL between the clock read and the send, a late write) only
makes a bound looser, never wrong, so the best bounds are the largest ones: the mapping is the
*upper envelope* of the bounds, a line (offset + drift) fitted to the largest bound of each
stretch of instrument time and then raised to touch them. The old anchor took the largest
midpoint of (before, after) the write: one late "after" on a loaded machine moved every stamp
2-10 ms late for the next 30 runs.

Upper bounds (a reply received after the reading existed) are not used for the offset: on a
loaded host the receiving side waits for the scheduler or the GIL (5 ms on CPython with a busy
thread) nearly every time, while the sending side runs at once.
"""

from __future__ import annotations

from collections import deque

import numpy as np

MIN_SPAN_S = 4.0     # below this the drift is not measurable against the latency noise
BINS = 8
FLOOR_S = 2e-4       # noise floor of the bounds' scatter [s]


class ClockMap:
    """instrument time -> host time from lower bounds.

    ``add(tau, host_before, anchor=True)``: a reading with instrument time ``tau`` was taken no
    earlier than ``host_before`` -- a command that triggers a reading on arrival (``:INIT``,
    ``:READ?``). ``anchor=False``: a bound that holds only up to a constant (the newest reading
    in a reply read while the instrument samples on its own: it may become visible a little
    late); those give the drift, never the offset.
    """

    def __init__(self, window_s: float = 600.0, max_points: int = 4096) -> None:
        self.window_s = window_s
        self._anchors: deque[tuple[float, float]] = deque(maxlen=max_points)
        self._slope: deque[tuple[float, float]] = deque(maxlen=max_points)
        self._fit: tuple[float, float, float] | None = None   # (tau_ref, offset, drift)

    def reset(self) -> None:
        """The instrument's time base restarted (timestamp reset, reconnect)."""
        self._anchors.clear()
        self._slope.clear()
        self._fit = None

    def __len__(self) -> int:
        return len(self._anchors)

    def add(self, tau: float, host_before: float, anchor: bool = True) -> None:
        pts = self._anchors if anchor else self._slope
        pts.append((float(tau), float(host_before) - float(tau)))
        # old bounds go once the window has enough newer ones (drift may change slowly)
        while len(pts) > 8 and pts[0][0] < tau - self.window_s:
            pts.popleft()
        self._fit = None

    def host(self, tau: float) -> float:
        tau_ref, offset, drift = self._get()
        return tau + offset + drift * (tau - tau_ref)

    @property
    def drift(self) -> float:
        """Fitted d(host - instrument)/d(instrument) [s/s] (0 until measurable)."""
        return self._get()[2] if self._anchors else 0.0

    def _get(self) -> tuple[float, float, float]:
        if not self._anchors:
            raise ValueError("ClockMap has no anchor yet")
        if self._fit is None:
            drift = _envelope_slope(self._slope)
            if drift is None:
                drift = _envelope_slope(self._anchors)
            drift = drift or 0.0
            tau_ref = self._anchors[-1][0]
            # the offset is the largest anchor bound (after the drift): the others were late
            offset = max(y - drift * (t - tau_ref) for t, y in self._anchors)
            self._fit = (tau_ref, offset, drift)
        return self._fit


def _envelope_slope(points) -> float | None:
    """Slope of the upper envelope of (tau, bound): the largest bound of each stretch of
    instrument time (the rest were late), a Theil-Sen line through those (a stretch that was
    busy throughout cannot tilt it), shrunk towards 0 by its own uncertainty so that a short or
    noisy history does not invent a drift. None when the span is too short to say."""
    if len(points) < 4:
        return None
    tau = np.array([p[0] for p in points])
    y = np.array([p[1] for p in points])
    if float(tau.max() - tau.min()) < MIN_SPAN_S:
        return None
    edges = np.linspace(tau.min(), tau.max(), BINS + 1)
    idx = np.clip(np.searchsorted(edges, tau, side="right") - 1, 0, BINS - 1)
    bt, by = [], []
    for b in range(BINS):
        sel = np.flatnonzero(idx == b)
        if sel.size:
            k = sel[int(np.argmax(y[sel]))]
            bt.append(tau[k])
            by.append(y[k])
    if len(bt) < 3:
        return None
    bt_a, by_a = np.array(bt), np.array(by)
    i, j = np.triu_indices(bt_a.size, 1)
    dt = bt_a[j] - bt_a[i]
    ok = dt > 0.25 * (bt_a.max() - bt_a.min()) / BINS
    if ok.sum() < 3:
        return None
    slopes = (by_a[j] - by_a[i])[ok] / dt[ok]
    drift = float(np.median(slopes))
    se = 1.4826 * float(np.median(np.abs(slopes - drift))) / np.sqrt(bt_a.size)
    return drift * drift * drift / (drift * drift + se * se) if drift else 0.0
