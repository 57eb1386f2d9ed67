"""CSV output of a tracking run: one row per marker per frame, and one row per frame with both
leaves' derived quantities and the separation."""

from __future__ import annotations

import csv
import math
from contextlib import ExitStack
from pathlib import Path

from leaf_common.atomic import atomic_open

from .config import LEAVES
from .session import FrameResult

MARKER_COLUMNS = (
    "frame",
    "t_s",
    "marker",
    "x_px",
    "y_px",
    "valid",
    "x_mm",
    "y_mm",
    "quality",
    "dropped_before",
)
_LEAF_FIELDS = ("valid", "lamina_angle_rad", "chord_angle_rad", "x_c_m", "y_c_m", "deflection_m")
LEAF_COLUMNS = (
    ("frame", "t_s", "dropped_before")
    + tuple(f"{leaf}_{f}" for leaf in LEAVES for f in _LEAF_FIELDS)
    + ("separation_m", "separation_valid")
)


def _f(v: float, digits: int) -> str:
    return "nan" if not math.isfinite(v) else f"{v:.{digits}f}"


class CsvWriter:
    """Writes tracks.csv and leaves.csv; use as a context manager so both files are closed (and
    complete up to the last frame processed) even when the run stops on an error."""

    def __init__(self, tracks: str | Path, leaves: str | Path | None) -> None:
        # Each under a temporary name, renamed when complete; a run that stops on an error
        # keeps what it wrote as <name>.partial (never a file that looks complete).
        self._files = ExitStack()
        self._ft = self._files.enter_context(
            atomic_open(tracks, "w", keep_partial=True, newline="")
        )
        self._t = csv.writer(self._ft)
        self._t.writerow(MARKER_COLUMNS)
        self._fl = (
            self._files.enter_context(atomic_open(leaves, "w", keep_partial=True, newline=""))
            if leaves
            else None
        )
        self._l = csv.writer(self._fl) if self._fl else None
        if self._l:
            self._l.writerow(LEAF_COLUMNS)

    def write(self, r: FrameResult) -> None:
        t = _f(r.t_s, 6)
        # Python floats, not numpy scalars: formatting a numpy scalar costs ~3x a float's, and
        # this loop was ~40 % of `track`'s time on a raw 1280x1024 recording
        xs, ys, qs = r.x_px.tolist(), r.y_px.tolist(), r.quality.tolist()
        xmm, ymm, valid = r.x_mm.tolist(), r.y_mm.tolist(), r.valid.tolist()
        frame, dropped = r.frame_index, r.dropped_before
        self._t.writerows(
            (
                frame,
                t,
                name,
                f"{xs[i]:.3f}",
                f"{ys[i]:.3f}",
                int(valid[i]),
                _f(xmm[i], 4),
                _f(ymm[i], 4),
                f"{qs[i]:.3f}",
                dropped,
            )
            for i, name in enumerate(r.names)
        )
        if self._l:
            row: list[object] = [r.frame_index, t, r.dropped_before]
            for leaf in LEAVES:
                p = r.leaves[leaf]
                row += [
                    int(p.valid),
                    _f(p.lamina_angle_rad, 6),
                    _f(p.chord_angle_rad, 6),
                    _f(p.x_c_m, 7),
                    _f(p.y_c_m, 7),
                    _f(p.deflection_m, 7),
                ]
            row += [_f(r.separation_m, 7), int(r.separation_valid)]
            self._l.writerow(row)

    def close(self) -> None:
        self._files.close()

    def __enter__(self) -> CsvWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self._files.__exit__(*exc)
