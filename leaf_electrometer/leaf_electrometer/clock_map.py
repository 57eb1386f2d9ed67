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

Two time scales: the anchors' (``:READ?`` readings, each printed with its own rounding, given
half a digit so that they stay bounds) and the stamps' (the fitted timestamps of a running
ring). With a timer period that is a whole number of print digits every timestamp of a run is
rounded by the same amount, up to half a digit, which no line through them can see: anchors
alone left every stamp of a run off by that (the steady -0.9 ms on the virtual 6517B, with the
anchors' slack). Bounds on the stamps' own scale (``anchor=False``: ``:FETC?`` probes and ring
reads; ``add_floor``: the ring's ``:INIT``) carry that rounding; the line resting on them is
the offset, held within half a digit of the anchors so that an instrument whose buffer shows
readings late (which would make those bounds too high) moves the stamps at most that far.
"""

from __future__ import annotations

from collections import deque

MIN_SPAN_S = 4.0  # below this the drift is not measurable against the latency noise
BUCKET_S = 0.1  # drift bounds are thinned to the largest per bucket of instrument time


class ClockMap:
    """instrument time -> host time from lower bounds.

    ``add(tau, host_before, anchor=True)``: a reading with instrument time ``tau`` was taken no
    earlier than ``host_before`` -- a command that triggers a reading on arrival (``:INIT``,
    ``:READ?``). ``anchor=False``: a bound on the stamps' scale that holds only up to the
    instrument's lag in showing a reading (the successor of the newest reading in a reply read
    while the instrument samples on its own); those give the drift and, within half a
    ``quantum_s`` of the anchors, the offset. ``add_floor``: a bound on the stamps' scale that
    holds outright (the ring's ``:INIT``).
    """

    def __init__(
        self, window_s: float = 600.0, max_points: int = 8192, quantum_s: float = 0.0
    ) -> None:
        self.window_s = window_s
        # print resolution of the stamp scale's timestamps: its phase against the anchors'
        # scale is known only to within half of it either way (0: the same scale)
        self.quantum_s = quantum_s
        self._floors: deque[tuple[float, float]] = deque(maxlen=64)
        self._anchors: deque[tuple[float, float]] = deque(maxlen=max_points)
        self._slope: deque[tuple[float, float]] = deque(maxlen=max_points)
        self._fit: tuple[float, float, float] | None = None  # (tau_ref, offset, drift)

    def reset(self) -> None:
        """The instrument's time base restarted (timestamp reset, reconnect)."""
        self._anchors.clear()
        self._slope.clear()
        self._floors.clear()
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

    def add_floor(self, tau: float, host_before: float) -> None:
        """A bound that holds on the *stamp* scale without any constant: the ``:INIT`` of a
        running ring, whose first reading's (fitted) timestamp is the scale the stamps use."""
        self._floors.append((float(tau), float(host_before) - float(tau)))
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
            # the anchors' envelope (after the drift): the largest bound, the others were late
            anchored = _lift(self._anchors, drift, tau_ref)
            offset = anchored
            if self._slope:
                # Stamp-scale bounds: the line resting on them (the hull edge over their span's
                # middle), calibrated once against the anchors where both exist. The anchors
                # (:READ?, each its own print phase, + half a digit) pin the true scale to
                # within their slack; the stamps of a run share one print phase (a timer
                # period that is a whole number of print digits rounds every timestamp
                # alike), up to half a digit either way of it -- which only these bounds see.
                # So the line is taken as it is when it lies within half a digit of the
                # anchors (it is the tighter estimate), else clipped to that band, so that a
                # constant lag of the instrument's buffer cannot move the stamps further.
                line = _lift(self._slope, drift, tau_ref)
                t_cal = self._anchors[-1][0]
                shift = drift * (t_cal - tau_ref)
                lo = anchored + shift - 0.5 * self.quantum_s
                hi = anchored + shift + 0.5 * self.quantum_s
                if self._floors:
                    lo = max(lo, _lift(self._floors, drift, tau_ref) + shift)
                    hi = max(hi, lo)
                at_cal = line + shift
                offset = line + (min(max(at_cal, lo), hi) - at_cal)
            self._fit = (tau_ref, offset, drift)
        return self._fit


def _lift(points, drift: float, tau_ref: float) -> float:
    """The largest bound, carried to ``tau_ref`` along the drift."""
    return max(y - drift * (t - tau_ref) for t, y in points)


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
