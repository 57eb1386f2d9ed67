"""Instrument time -> host time, robust to a busy host (no rclpy).

Every observation is a *lower bound* on host-minus-instrument time: the host reads its clock
just before it sends a command that makes the instrument take a reading now (``:INIT``,
``:READ?``), so that reading was taken no earlier than the host time read. A busy host (a
thread that lost the CPU or the GIL between the clock read and the send, a late write) only
makes a bound looser, never wrong, so the best bounds are the largest ones: the offset is the
largest anchor bound, the drift the slope of the line resting on the best drift bounds (upper
convex hull, linear programming). The old anchor took the largest midpoint of (before, after)
the write: one late "after" on a loaded machine moved every stamp 2-10 ms late for the next
30 runs.

Upper bounds (a reply received after the reading existed) are not used for the offset: on a
loaded host the receiving side waits for the scheduler or the GIL (5 ms on CPython with a busy
thread) nearly every time, while the sending side runs at once.
"""

from __future__ import annotations

from collections import deque

MIN_SPAN_S = 4.0  # below this the drift is not measurable against the latency noise
BUCKET_S = 0.1  # drift bounds are thinned to the largest per bucket of instrument time


class ClockMap:
    """instrument time -> host time from lower bounds.

    ``add(tau, host_before, anchor=True)``: a reading with instrument time ``tau`` was taken no
    earlier than ``host_before`` -- a command that triggers a reading on arrival (``:INIT``,
    ``:READ?``). ``anchor=False``: a bound that holds only up to a constant (the newest reading
    in a reply read while the instrument samples on its own: it may become visible a little
    late); those give the drift, never the offset.
    """

    def __init__(self, window_s: float = 600.0, max_points: int = 8192) -> None:
        self.window_s = window_s
        self._anchors: deque[tuple[float, float]] = deque(maxlen=max_points)
        self._slope: deque[tuple[float, float]] = deque(maxlen=max_points)
        self._fit: tuple[float, float, float] | None = None  # (tau_ref, offset, drift)

    def reset(self) -> None:
        """The instrument's time base restarted (timestamp reset, reconnect)."""
        self._anchors.clear()
        self._slope.clear()
        self._fit = None

    def __len__(self) -> int:
        return len(self._anchors)

    def add(self, tau: float, host_before: float, anchor: bool = True) -> None:
        y = float(host_before) - float(tau)
        if not anchor:
            # only the largest bound of each 0.1 s can touch the envelope: keep that one
            key = int(tau // BUCKET_S)
            if self._slope and int(self._slope[-1][0] // BUCKET_S) == key:
                if y > self._slope[-1][1]:
                    self._slope[-1] = (float(tau), y)
                    self._fit = None
                return
        pts = self._anchors if anchor else self._slope
        pts.append((float(tau), y))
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
    """Slope of the upper envelope of (tau, bound) bounds, by linear programming (Moon, Skelly
    & Towsley 1999): the line lying on or above every bound with the least total gap to them.
    Every bound is valid (a busy host only lowers one), so the line rests on the best ones and
    late ones cannot tilt it; it is the edge of the upper convex hull over the span's middle.
    None when the span is too short to tell drift from the bounds' slack."""
    if len(points) < 4:
        return None
    pts = sorted(points)
    if pts[-1][0] - pts[0][0] < MIN_SPAN_S:
        return None
    hull: list[tuple[float, float]] = []
    for p in pts:  # upper hull, monotone chain
        while len(hull) >= 2 and _cross(hull[-2], hull[-1], p) >= 0.0:
            hull.pop()
        hull.append(p)
    if len(hull) < 2:
        return None
    # the least gap integrated over the span (not over the points: 24 anchors at the connect
    # would pull the edge to the first 0.1 s): the hull edge over the span's middle
    mid = 0.5 * (pts[0][0] + pts[-1][0])
    for (t0, y0), (t1, y1) in zip(hull, hull[1:]):
        if t0 <= mid <= t1 and t1 > t0:
            return float((y1 - y0) / (t1 - t0))
    return None


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
