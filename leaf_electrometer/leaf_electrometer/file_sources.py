"""CSV/TSV exports of the electrometer or the scope (time, value), read and replayed in blocks.

A header line is optional; ``#`` lines are comments; the delimiter (comma, tab, semicolon or
blanks) is detected from the first data line. Replay yields uniform blocks at the file's own
rate (sleeping between blocks) or as fast as possible.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from leaf_electrometer.errors import InstrumentError

_SPLIT = re.compile(r"[,\t; ]+")


def read_table(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Return (time_s, value) columns; bad rows raise InstrumentError naming file, line, text."""
    p = Path(path)
    if not p.is_file():
        raise InstrumentError(f"data file {str(p)!r} does not exist")
    times: list[float] = []
    values: list[float] = []
    with p.open() as fh:
        for lineno, line in enumerate(fh, 1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            cells = [c for c in _SPLIT.split(text) if c]
            try:
                t, v = float(cells[0]), float(cells[1])
            except (ValueError, IndexError):
                if not times:
                    continue  # a header line before the first data row
                raise InstrumentError(
                    f"{p}:{lineno}: expected 'time, value' numbers, got {text[:60]!r}"
                ) from None
            times.append(t)
            values.append(v)
    if not times:
        raise InstrumentError(f"data file {str(p)!r} holds no (time, value) rows")
    t_arr = np.asarray(times)
    if np.any(np.diff(t_arr) <= 0):
        bad = int(np.flatnonzero(np.diff(t_arr) <= 0)[0])
        raise InstrumentError(
            f"{p}: time must increase; row {bad + 2} has "
            f"t={float(t_arr[bad + 1])!r} after t={float(t_arr[bad])!r}"
        )
    return t_arr, np.asarray(values)


@dataclass
class Block:
    t0_s: float
    period_s: float
    first_index: int
    values: np.ndarray


class FileSource:
    """Replays a table as uniform blocks; the period is the median step of the time column."""

    def __init__(self, path: str | Path, block_size: int = 1000, realtime: bool = True) -> None:
        if not 1 <= block_size <= 10_000_000:
            raise InstrumentError(f"block_size={block_size!r} is outside 1..10000000")
        self.t, self.v = read_table(path)
        self.period_s = float(np.median(np.diff(self.t))) if self.t.size > 1 else 1.0
        jitter = np.abs(np.diff(self.t) - self.period_s).max() if self.t.size > 1 else 0.0
        if jitter > 0.01 * self.period_s:
            # a block claims uniform sampling; resample rather than publish wrong stamps
            grid = self.t[0] + self.period_s * np.arange(
                int(round((self.t[-1] - self.t[0]) / self.period_s)) + 1
            )
            self.v = np.interp(grid, self.t, self.v)
            self.t = grid
        self.block_size = block_size
        self.realtime = realtime

    def blocks(self) -> Iterator[Block]:
        start = time.monotonic()
        for i in range(0, self.v.size, self.block_size):
            j = min(i + self.block_size, self.v.size)
            if self.realtime:  # release a block once its last sample "has been taken"
                due = start + (self.t[j - 1] - self.t[0])
                delay = due - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
            yield Block(float(self.t[i]), self.period_s, i, self.v[i:j].copy())
