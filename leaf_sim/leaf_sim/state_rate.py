"""Which grid samples sim_node publishes on /model/state when state_rate_hz is below rate_hz.

The publication grid (rate_hz) stays what the solver samples and the electrical blocks carry
(the virtual 6517B's TENG input); only the states sent are fewer. The rule is the virtual
camera's frame-time selection (leaf_lab/rig/virtual_camera_node.py), in integer nanoseconds of
model time: a sample is taken once its time reaches the next mark, the next mark is one period
later (after a gap of more than a period: one period after that sample). A rule of this kind
only changes its state on the samples it takes, so a camera at fps = state_rate_hz that applies
it to the samples taken takes every one of them: exactly the frames it would pick from the full
grid, for any fps (250, 300, ...), since both start from the same first state after a reset.
No rclpy (a core module).
"""

from __future__ import annotations

import math

import numpy as np

from leaf_sim.errors import ModelError


class StatePicker:
    """rows(t_s) -> the row indices of a batch of grid samples to publish."""

    def __init__(self, state_rate_hz: float, rate_hz: float) -> None:
        self.set_rates(state_rate_hz, rate_hz)

    def set_rates(self, state_rate_hz: float, rate_hz: float) -> None:
        """0 (or at least rate_hz) = every grid sample; the next sample starts the marks."""
        if not (math.isfinite(state_rate_hz) and state_rate_hz >= 0.0):
            raise ModelError(f"state_rate_hz = {state_rate_hz!r}: allowed 0 (= rate_hz) or > 0")
        every = state_rate_hz <= 0.0 or state_rate_hz >= rate_hz
        self.period_ns = 0 if every else round(1e9 / state_rate_hz)
        self.reset()

    def reset(self) -> None:
        self._next_ns = -math.inf

    def rows(self, t_s: np.ndarray) -> np.ndarray | None:
        """Indices into t_s (model times, increasing) to publish; None = all of them."""
        if not self.period_ns:
            return None
        period, nxt, keep = self.period_ns, self._next_ns, []
        for i, t in enumerate(np.rint(np.asarray(t_s) * 1e9).astype(np.int64).tolist()):
            if t >= nxt:
                keep.append(i)
                nxt = t + period if t - nxt > period else nxt + period
        self._next_ns = nxt
        return np.array(keep, dtype=np.int64)
