"""Rows of several publishing ticks gathered into one block (sim_node's /model/electrical).

sim_node's 50 Hz tick brings 10 grid samples at 500 Hz; one SampleBlock per quantity and tick was
200 messages/s per sim, each recorded (~250 us of the recorder per message, docs/rig.md). The
buffer keeps the rows until they span at least a stated block length and hands them out as one
block: the same samples, the same stamps (a uniform grid: sample i at t_s[0] + i * period), in
fewer messages. No rclpy (a core module).
"""

from __future__ import annotations

import numpy as np


class SampleBuffer:
    """add() rows (times + named columns of equal length), take() them as one block once they
    span at least block_s (or at once with force: a reset, a rate change, the end of a run)."""

    def __init__(self, block_s: float) -> None:
        if not (block_s >= 0 and np.isfinite(block_s)):
            raise ValueError(f"block_s={block_s!r}: must be a finite number >= 0")
        self.block_s = float(block_s)
        self._t: list[np.ndarray] = []
        self._cols: list[dict[str, np.ndarray]] = []
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def add(self, t_s: np.ndarray, columns: dict[str, np.ndarray]) -> None:
        t = np.asarray(t_s, dtype=float).reshape(-1)
        cols = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in columns.items()}
        for k, v in cols.items():
            if v.size != t.size:
                raise ValueError(f"column {k!r}: {v.size} values for {t.size} times")
        if self._cols and cols.keys() != self._cols[0].keys():
            raise ValueError(f"columns {sorted(cols)} differ from {sorted(self._cols[0])}")
        if t.size:
            self._t.append(t)
            self._cols.append(cols)
            self._n += t.size

    def take(self, period_s: float, force: bool = False):
        """(t_s, {name: values}) of every row held, or None while they span less than block_s
        (n rows of period_s span n * period_s; a 1e-9 s tolerance for the float grid)."""
        if not self._n or (not force and self._n * period_s < self.block_s - 1e-9):
            return None
        t = np.concatenate(self._t) if len(self._t) > 1 else self._t[0]
        cols = {k: np.concatenate([c[k] for c in self._cols]) for k in self._cols[0]}
        self.clear()
        return t, cols

    def clear(self) -> None:
        self._t, self._cols, self._n = [], [], 0
