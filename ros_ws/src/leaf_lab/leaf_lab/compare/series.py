"""Growable, time-sorted columns of float64 samples (the comparison's sample store).

Rows arrive one message at a time (900 fps tracking, 500 Hz model); numpy arrays are rebuilt only
when a window is asked for, by appending the pending rows once (amortised O(new rows)).
"""

from __future__ import annotations

import numpy as np

from leaf_lab.compare.errors import CompareError


class Series:
    """Columns ``t`` plus ``names``; rows may arrive slightly out of order (they are sorted)."""

    def __init__(self, names: tuple[str, ...]) -> None:
        if "t" in names:
            raise CompareError("Series column name 't' is reserved for the stamp")
        self.names = tuple(names)
        self._pending: list[tuple[float, ...]] = []
        self._blocks: list[np.ndarray] = []
        self._data = np.empty((0, 1 + len(self.names)))

    def __len__(self) -> int:
        return len(self._data) + len(self._pending) + sum(len(b) for b in self._blocks)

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
            parts = [self._data] + self._blocks
            if self._pending:
                parts.append(np.asarray(self._pending, float).reshape(-1, 1 + len(self.names)))
            last = self._data[-1, 0] if len(self._data) else -np.inf
            data = np.vstack(parts)
            self._pending, self._blocks = [], []
            new_t = data[len(self._data) :, 0]
            # Only sort when needed: stamps normally arrive in order.
            if len(new_t) and (new_t[0] < last or np.any(np.diff(new_t) < 0)):
                data = data[np.argsort(data[:, 0], kind="stable")]
            self._data = data
        return self._data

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
        self._data = data[int(np.searchsorted(data[:, 0], t0, side="left")) :]
