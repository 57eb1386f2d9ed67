"""Growable, time-sorted columns of float64 samples (the comparison's sample store).

Rows arrive one message at a time (900 fps tracking, 500 Hz model); numpy arrays are updated
only when a window is asked for, by writing the pending rows once into a buffer with spare
capacity (doubled when full), so that a tick costs O(new rows), not a copy of the whole run.
"""

from __future__ import annotations

import numpy as np

from leaf_lab.compare.errors import CompareError

_MIN_CAPACITY = 1024  # rows


class Series:
    """Columns ``t`` plus ``names``; rows may arrive slightly out of order (they are sorted)."""

    def __init__(self, names: tuple[str, ...]) -> None:
        if "t" in names:
            raise CompareError("Series column name 't' is reserved for the stamp")
        self.names = tuple(names)
        self._pending: list[tuple[float, ...]] = []
        self._blocks: list[np.ndarray] = []
        # rows self._lo:self._hi of self._buf are the data; the rest is spare capacity. Rows
        # once written never change in place (a view handed out stays valid): a sort or a
        # growth writes a new buffer.
        self._buf = np.empty((0, 1 + len(self.names)))
        self._lo = self._hi = 0
        # results callers derive from the rows and extend as rows arrive (compare/incremental.py);
        # each entry checks itself that the rows it was built from are unchanged
        self.derived: dict[str, dict] = {}

    def __len__(self) -> int:
        return self._hi - self._lo + len(self._pending) + sum(len(b) for b in self._blocks)

    def append(self, t: float, *values: float) -> None:
        if len(values) != len(self.names):
            raise CompareError(
                f"Series.append got {len(values)} values, expected {len(self.names)} "
                f"({', '.join(self.names)})"
            )
        self._pending.append((float(t), *map(float, values)))

    def extend(self, t: np.ndarray, *columns: np.ndarray) -> None:
        """Append a block of rows (e.g. one SampleBlock)."""
        if len(columns) != len(self.names):
            raise CompareError(
                f"Series.extend got {len(columns)} columns, expected {len(self.names)}"
            )
        block = np.column_stack([np.asarray(t, float)] + [np.asarray(c, float) for c in columns])
        self._blocks.append(block)

    def _compact(self) -> np.ndarray:
        if self._pending or self._blocks:
            parts = list(self._blocks)
            if self._pending:
                parts.append(np.asarray(self._pending, float).reshape(-1, 1 + len(self.names)))
            self._pending, self._blocks = [], []
            new = parts[0] if len(parts) == 1 else np.vstack(parts)
            old = self._buf[self._lo : self._hi]
            last = old[-1, 0] if len(old) else -np.inf
            new_t = new[:, 0]
            # Only sort when needed: stamps normally arrive in order.
            if len(new_t) and (new_t[0] < last or np.any(np.diff(new_t) < 0)):
                data = np.vstack([old, new])
                self._set(data[np.argsort(data[:, 0], kind="stable")])
            elif self._hi + len(new) <= len(self._buf):
                self._buf[self._hi : self._hi + len(new)] = new
                self._hi += len(new)
            else:
                self._set(np.vstack([old, new]))
        return self._buf[self._lo : self._hi]

    def _set(self, data: np.ndarray) -> None:
        """A new buffer holding `data` with as much spare capacity again."""
        n = len(data)
        buf = np.empty((max(2 * n, _MIN_CAPACITY), data.shape[1]))
        buf[:n] = data
        self._buf, self._lo, self._hi = buf, 0, n

    def all(self) -> dict[str, np.ndarray]:
        data = self._compact()
        out = {"t": data[:, 0]}
        for i, name in enumerate(self.names):
            out[name] = data[:, 1 + i]
        return out

    def between(self, t0: float, t1: float) -> dict[str, np.ndarray]:
        """Rows with t0 <= t <= t1 (views, not copies)."""
        data = self._compact()
        i0 = int(np.searchsorted(data[:, 0], t0, side="left"))
        i1 = int(np.searchsorted(data[:, 0], t1, side="right"))
        sub = data[i0:i1]
        out = {"t": sub[:, 0]}
        for i, name in enumerate(self.names):
            out[name] = sub[:, 1 + i]
        return out

    def span(self) -> tuple[float, float]:
        data = self._compact()
        if not len(data):
            return (np.nan, np.nan)
        return float(data[0, 0]), float(data[-1, 0])

    def drop_before(self, t0: float) -> None:
        """Forget the rows stamped before t0 (a restarted run: its earlier samples are another
        run's)."""
        data = self._compact()
        self._lo += int(np.searchsorted(data[:, 0], t0, side="left"))
