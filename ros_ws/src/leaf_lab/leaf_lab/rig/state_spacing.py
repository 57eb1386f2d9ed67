"""Whether the world's states come often enough for the camera's frame rate.

The virtual camera renders a frame from the first world state at or after each frame time
(virtual_camera_node). The world sends its states at its own state_rate_hz (the rig launch sets
it to the camera's fps, so that the world sends only the states the camera needs), on its
rate_hz grid. A camera fps raised above either at run time gives one frame per world state:
fewer frames than asked, with nothing said. This watch says it: the median spacing of the last
frames against the frame period (a median: a pause or a world reset is one long gap, not a
rate).
"""

from __future__ import annotations

import statistics
from collections import deque

FRAMES = 21  # the last frames whose spacing is looked at (20 gaps)
SLACK = 1.25  # median gap > this x the period: too sparse (a grid that does not divide 1/fps
# gives gaps of one or two grid steps around the period, never a median this far above it)


class StateSpacing:
    """Fed the stamp of each world state that became a frame."""

    def __init__(self, frames: int = FRAMES) -> None:
        self._stamps: deque[int] = deque(maxlen=frames)
        self._said = False

    def reset(self) -> None:
        """A world reset or a new run: the frames before it say nothing about the rate."""
        self._stamps.clear()

    def frame(self, stamp_ns: int, period_ns: int) -> str | None:
        """A warning once the frames have come too sparsely for period_ns (again only after
        they had recovered), else None."""
        if self._stamps and stamp_ns <= self._stamps[-1]:
            self._stamps.clear()  # time went back: a new run
        self._stamps.append(stamp_ns)
        if len(self._stamps) < self._stamps.maxlen:
            return None
        s = list(self._stamps)
        gap = statistics.median(b - a for a, b in zip(s, s[1:]))
        if gap <= SLACK * period_ns:
            self._said = False
            return None
        if self._said:
            return None
        self._said = True
        return (
            f"world states come every {gap / 1e6:.2f} ms, sparser than the camera's frame "
            f"period {period_ns / 1e6:.2f} ms: one frame per state, ~{1e9 / gap:.0f} frames/s "
            f"instead of {1e9 / period_ns:.0f}; raise the world sim's state_rate_hz (the rig "
            "launch sets it from camera_fps at start-up) and rate_hz (its grid) to at least the "
            "camera's fps"
        )
