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

import numpy as np

MIN_SPAN_S = 4.0  # below this the drift is not measurable against the latency noise
# a quartz timebase's frequency error, the drift's uncertainty until it is measured [s/s]
DRIFT_MAX = 1e-4
# slack of the best bounds the drift line rests on, at most (a loaded host: 0.13-0.29 ms
# measured; a burst of load 0.7 ms): the line over an edge of length L is off by at most
# twice this over L, so it replaces the prior only once L > 2 * VERTEX_SLACK_S / DRIFT_MAX [s]
VERTEX_SLACK_S = 0.5e-3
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
        self._floors = _Bounds(64)
        self._anchors = _Bounds(max_points)
        self._slope = _Bounds(max_points)
        self._uppers = _Bounds(max_points)
        self._ceilings = _Bounds(max_points)
        self._fit: tuple[float, float, float] | None = None  # (tau_ref, offset, drift)

    def reset(self) -> None:
        """The instrument's time base restarted (timestamp reset, reconnect)."""
        self._anchors.clear()
        self._slope.clear()
        self._floors.clear()
        self._uppers.clear()
        self._ceilings.clear()
        self._fit = None

    def probe_span_s(self) -> float:
        """Instrument time spanned by the stamp-scale bounds (0 without any)."""
        return self._slope[-1][0] - self._slope[0][0] if len(self._slope) > 1 else 0.0

    def __len__(self) -> int:
        return len(self._anchors)

    def add(self, tau: float, host_before: float, anchor: bool = True) -> None:
        y = float(host_before) - float(tau)
        if not anchor:
            # only the largest bound of each 0.1 s can touch the envelope: keep that one
            key = int(tau // BUCKET_S)
            if self._slope and int(self._slope[-1][0] // BUCKET_S) == key:
                if y > self._slope[-1][1]:
                    self._slope.set_last(float(tau), y)
                    self._fit = None
                return
        pts = self._anchors if anchor else self._slope
        pts.append(float(tau), y)
        # old bounds go once the window has enough newer ones (drift may change slowly)
        while len(pts) > 8 and pts[0][0] < tau - self.window_s:
            pts.popleft()
        self._fit = None

    def add_ceiling(self, tau: float, host_after: float) -> None:
        """A reading on the anchors' scale taken no earlier than instrument time ``tau`` (its
        printed timestamp less half a digit) was in by ``host_after`` (its reply read): an
        upper bound on that scale."""
        self._ceilings.append(float(tau), float(host_after) - float(tau))
        self._fit = None

    def add_upper(self, tau: float, host_after: float) -> None:
        """A reading on the stamps' scale with instrument time ``tau`` existed by ``host_after``
        (the host time read once its reply was in): an upper bound. A busy host only loosens
        it (the receiving side waits for the GIL); only the smallest per 0.1 s is kept."""
        y = float(host_after) - float(tau)
        key = int(tau // BUCKET_S)
        if self._uppers and int(self._uppers[-1][0] // BUCKET_S) == key:
            if y < self._uppers[-1][1]:
                self._uppers.set_last(float(tau), y)
                self._fit = None
            return
        self._uppers.append(float(tau), y)
        while len(self._uppers) > 8 and self._uppers[0][0] < tau - self.window_s:
            self._uppers.popleft()
        self._fit = None

    def add_floor(self, tau: float, host_before: float) -> None:
        """A bound that holds on the *stamp* scale without any constant: the ``:INIT`` of a
        running ring, whose first reading's (fitted) timestamp is the scale the stamps use."""
        self._floors.append(float(tau), float(host_before) - float(tau))
        self._fit = None

    def host(self, tau: float) -> float:
        """Host time of instrument time ``tau``: the largest lower bound carried to ``tau``
        along the drift, held within the stamps' floors and the replies' ceiling."""
        drift, spread, anchors, slope, floors, uppers, ceilings = self._get()
        tau = float(tau)
        y = _lift(anchors, tau, drift, spread)
        if slope is not None:
            # Stamp-scale bounds: the line resting on them. The anchors (:READ?, each its own
            # print phase, + half a digit) pin the true scale; the stamps of a run share one
            # print phase (a timer period that is a whole number of print digits rounds every
            # timestamp alike), up to half a digit either way of it -- which only these
            # bounds see. The anchors' lower bounds are the stamps' floor (half a digit
            # below; the ring's :INIT too), their replies' arrival the ceiling (half a digit
            # above; the :FETC? replies too). The anchors' lower bounds are no ceiling: a
            # burst of load while they were taken makes them all late, and holding the
            # probes' line within half a digit of them moved every later stamp early by
            # that (5-6 ms with anchors 3-13 ms late).
            half = 0.5 * self.quantum_s
            lo = y - half
            if floors is not None:
                lo = max(lo, _lift(floors, tau, drift, spread))
            hi = np.inf
            if ceilings is not None:
                hi = -_lift(ceilings, tau, -drift, spread) + half
            if uppers is not None:
                hi = min(hi, -_lift(uppers, tau, -drift, spread))
            line = _lift(slope, tau, drift, spread)
            if line > hi:
                # probes above a ceiling: the instrument shows its readings late (the virtual
                # one on a topic: by topic_latency_s), so they are no bounds; the anchors are
                y = min(y + half, hi)
            else:
                y = line
            y = max(y, lo)
        return tau + y

    @property
    def drift(self) -> float:
        """Fitted d(host - instrument)/d(instrument) [s/s] (0 until measurable)."""
        return self._get()[0] if self._anchors else 0.0

    def _get(self):
        if not self._anchors:
            raise ValueError("ClockMap has no anchor yet")
        if self._fit is None:
            fit = self._slope.envelope_slope()
            if fit is None:
                fit = self._anchors.envelope_slope()
            # A bound carried along the drift to where it is used keeps its worth only as far
            # as the drift is known. Until it is measured, each bound is lowered by the
            # crystal's possible drift (DRIFT_MAX) times its distance (a cone), so that the
            # bounds near the stamp count and a far one brings in at most that. The line
            # resting on the hull's edge of length L is off by at most twice the slack of its
            # ends over L: it replaces the prior once that is smaller (L >= 10 s). The first
            # fit after 4 s (edges of 1-3 s, bounds 0.7 ms loose in a burst of load) was off
            # by up to 420 ppm and moved stamps 1.2 ms early.
            drift, spread = 0.0, DRIFT_MAX
            if fit is not None and 2.0 * VERTEX_SLACK_S / fit[1] < DRIFT_MAX:
                drift, spread = fit[0], 0.0

            def arr(points):
                return points.view() if points else None

            self._fit = (
                drift,
                spread,
                arr(self._anchors),
                arr(self._slope),
                arr(self._floors),
                # ceilings as negated floors: min(u + ...) = -max(-u - ...)
                None if not self._uppers else arr(self._uppers) * (1.0, -1.0),
                None if not self._ceilings else arr(self._ceilings) * (1.0, -1.0),
            )
        return self._fit


HULL_CHUNK = 64  # bounds per cached piece of the upper hull


class _Bounds:
    """(tau, bound) pairs in arrival order, at most ``maxlen`` (the oldest go first, as a
    deque's), held in one numpy array: the lifts use a view of it, and the upper hull of
    each complete chunk of HULL_CHUNK bounds is kept, so that the drift fit is the hull of
    ~25 chunk hulls and the newest chunk. Before, every fit (each block, after any new bound)
    built arrays from deques and a hull over every bound in Python: 0.4 ms with the 200
    bounds of a 20 s run, 7.5 ms with the ~6000 of the 600 s window (20 fits a second)."""

    def __init__(self, maxlen: int) -> None:
        self.maxlen = maxlen
        self._a = np.empty((64, 2))
        self._lo = self._hi = 0
        self._first = 0  # running number of the bound at _lo (chunks count by it)
        self._hulls: dict[int, list[tuple[float, float]]] = {}

    def __len__(self) -> int:
        return self._hi - self._lo

    def __iter__(self):
        return iter(map(tuple, self._a[self._lo : self._hi].tolist()))

    def __getitem__(self, i: int) -> tuple[float, float]:
        n = len(self)
        if not -n <= i < n:
            raise IndexError(i)
        t, y = self._a[self._lo + i % n]
        return float(t), float(y)

    def view(self) -> np.ndarray:
        return self._a[self._lo : self._hi]

    def clear(self) -> None:
        self._first += len(self)
        self._lo = self._hi = 0
        self._hulls.clear()

    def append(self, tau: float, y: float) -> None:
        if self._hi == len(self._a):
            n = len(self)
            if self._lo >= n:  # room at the front: move down
                self._a[:n] = self._a[self._lo : self._hi]
            else:
                a = np.empty((2 * len(self._a), 2))
                a[:n] = self._a[self._lo : self._hi]
                self._a = a
            self._lo, self._hi = 0, n
        self._a[self._hi] = (tau, y)
        self._hi += 1
        if len(self) > self.maxlen:
            self.popleft()

    def set_last(self, tau: float, y: float) -> None:
        self._a[self._hi - 1] = (tau, y)

    def popleft(self) -> None:
        self._lo += 1
        self._first += 1
        for c in [c for c in self._hulls if (c + 1) * HULL_CHUNK <= self._first]:
            del self._hulls[c]

    def envelope_slope(self) -> tuple[float, float] | None:
        """``_envelope_slope`` of these bounds: the upper hull of all of them is the hull of
        the chunks' hulls (a chunk's is cached once it is complete and the newest bound,
        which ``set_last`` may still raise, is past it)."""
        n = len(self)
        if n < 4:
            return None
        pts = self.view()
        t_min, t_max = float(pts[:, 0].min()), float(pts[:, 0].max())
        if t_max - t_min < MIN_SPAN_S:
            return None
        end = self._first + n  # running number after the newest
        cand: list[tuple[float, float]] = []
        c = self._first // HULL_CHUNK
        while c * HULL_CHUNK < end:
            lo, hi = max(c * HULL_CHUNK, self._first), min((c + 1) * HULL_CHUNK, end)
            whole = lo == c * HULL_CHUNK and hi == (c + 1) * HULL_CHUNK and hi < end
            hull = self._hulls.get(c) if whole else None
            if hull is None:
                chunk = pts[lo - self._first : hi - self._first].tolist()
                hull = _upper_hull(sorted(map(tuple, chunk)))
                if whole:
                    self._hulls[c] = hull
            cand += hull
            c += 1
        return _mid_edge(_upper_hull(sorted(cand)), 0.5 * (t_min + t_max))


def _lift(points: np.ndarray, tau: float, drift: float, spread: float) -> float:
    """The largest bound carried to ``tau`` along the drift, each lowered by the drift's
    uncertainty times its distance (valid for any drift within ``spread`` of ``drift``)."""
    dt = tau - points[:, 0]
    return float(np.max(points[:, 1] + drift * dt - spread * np.abs(dt)))


def _envelope_slope(points) -> tuple[float, float] | None:
    """Slope of the upper envelope of (tau, bound) bounds, by linear programming (Moon, Skelly
    & Towsley 1999): the line lying on or above every bound with the least total gap to them.
    Every bound is valid (a busy host only lowers one), so the line rests on the best ones and
    late ones cannot tilt it; it is the edge of the upper convex hull over the span's middle.
    Returns (slope, length of that edge); None when the span is too short to tell drift from
    the bounds' slack."""
    if len(points) < 4:
        return None
    pts = sorted(points)
    if pts[-1][0] - pts[0][0] < MIN_SPAN_S:
        return None
    return _mid_edge(_upper_hull(pts), 0.5 * (pts[0][0] + pts[-1][0]))


def _upper_hull(pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The upper convex hull of points sorted by (tau, bound): monotone chain."""
    hull: list[tuple[float, float]] = []
    for p in pts:
        while len(hull) >= 2 and _cross(hull[-2], hull[-1], p) >= 0.0:
            hull.pop()
        hull.append(p)
    return hull


def _mid_edge(hull: list[tuple[float, float]], mid: float) -> tuple[float, float] | None:
    """(slope, length) of the hull edge over ``mid``. The least gap integrated over the span
    (not over the points: 24 anchors at the connect would pull the edge to the first 0.1 s):
    the hull edge over the span's middle."""
    if len(hull) < 2:
        return None
    for (t0, y0), (t1, y1) in zip(hull, hull[1:]):
        if t0 <= mid <= t1 and t1 > t0:
            return float((y1 - y0) / (t1 - t0)), float(t1 - t0)
    return None


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
