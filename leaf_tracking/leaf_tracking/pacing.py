"""Which live frames to track when they come faster than they can be tracked: skip evenly.

A tracker that takes every frame from its input queue falls behind under overload until the
queue overflows; what it then loses depends on scheduling, and a machine that is busy for a
while loses long runs of consecutive frames. Runs of missing frames are what make the tracker's
prediction miss and markers swap (docs/rig.md), and a deep queue turns the shortfall into
latency. The pacer instead decides on arrival, from two measured rates: the frame period (the
frames' own stamps) and the cost of tracking one frame (wall time, so a busy machine counts):

    keep = min(1, headroom * period / cost)

where the cost is the median of the last few tracked frames (a first call, a re-acquisition
after a gap or one preemption is an outlier that must not stop the tracking of the frames after
it), and a frame is tracked when an accumulator that every frame adds `keep` to reaches 1
(Bresenham's rule): at a keep ratio r the skipped frames come in runs of at most ceil(1/r) - 1,
spread evenly, and the newest frames are the ones tracked instead of a backlog. headroom < 1
leaves the spare capacity that drains a queue built up in a stall. No rclpy, no clock: the node
passes the stamps and the measured costs, so the rule is tested in simulated time.
"""

from __future__ import annotations

import math
import statistics
from collections import deque

from .errors import TrackingError


class FramePacer:
    def __init__(
        self, headroom: float = 0.8, smoothing: float = 0.1, cost_window: int = 15
    ) -> None:
        if not 0.0 < headroom <= 1.0:
            raise TrackingError(f"pacer headroom={headroom}: must be in (0, 1]")
        if not 0.0 < smoothing <= 1.0:
            raise TrackingError(f"pacer smoothing={smoothing}: must be in (0, 1]")
        self.headroom, self.smoothing = headroom, smoothing
        self.period_s = math.nan  # smoothed stamp difference of consecutive frames
        self.cost_s = math.nan  # median wall time of tracking one frame, last cost_window frames
        self._costs: deque[float] = deque(maxlen=cost_window)
        self.keep = 1.0
        self._acc = 0.0
        self._last_t: float | None = None
        self.offered = 0
        self.skipped = 0
        self.run = 0  # skipped frames since the last tracked one
        self.longest_run = 0

    def _smooth(self, old: float, new: float) -> float:
        return new if not math.isfinite(old) else old + self.smoothing * (new - old)

    def offer(self, t_s: float) -> bool:
        """A frame stamped t_s [s] arrived: True = track it, False = skip it."""
        self.offered += 1
        if self._last_t is not None and t_s > self._last_t:
            self.period_s = self._smooth(self.period_s, t_s - self._last_t)
        if self._last_t is None or t_s > self._last_t:
            self._last_t = t_s
        # Until three frames are timed a median cannot outvote one slow first frame: track all.
        if len(self._costs) >= 3 and math.isfinite(self.period_s) and self.cost_s > 0:
            self.keep = min(1.0, self.headroom * self.period_s / self.cost_s)
        else:
            self.keep = 1.0
        self._acc += self.keep
        if self._acc >= 1.0 - 1e-12:
            self._acc -= 1.0
            self.run = 0
            return True
        self.skipped += 1
        self.run += 1
        self.longest_run = max(self.longest_run, self.run)
        return False

    def tracked(self, cost_s: float) -> None:
        """The frame offer() kept took cost_s [s] of wall time to track and publish."""
        if math.isfinite(cost_s) and cost_s >= 0:
            self._costs.append(cost_s)
            self.cost_s = statistics.median(self._costs)
