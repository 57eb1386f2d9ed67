"""Image -> world calibration, as Tracker's calibration stick and axes: a scale (mm per px), an
origin (the petiole joint O, in px) and the angle of the world x axis.

World frame: x along the leaves, y up. The axis angle is measured counter-clockwise (as seen on
screen, y up) from the image +x axis to the world +x axis, as in Tracker.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import TrackingError


@dataclass(frozen=True)
class Calibration:
    """mm_per_px / origin_px may be None (unknown): world coordinates are then NaN."""

    mm_per_px: float | None = None
    origin_px: tuple[float, float] | None = None
    axis_angle_rad: float = 0.0

    def __post_init__(self) -> None:
        if self.mm_per_px is not None and not (
            math.isfinite(self.mm_per_px) and self.mm_per_px > 0
        ):
            raise TrackingError(f"calibration mm_per_px={self.mm_per_px}: must be finite and > 0")
        if self.origin_px is not None and not all(math.isfinite(v) for v in self.origin_px):
            raise TrackingError(f"calibration origin_px={self.origin_px}: must be finite")
        if not math.isfinite(self.axis_angle_rad):
            raise TrackingError(f"calibration axis_angle={self.axis_angle_rad}: must be finite")

    @classmethod
    def from_stick(
        cls,
        p1_px: tuple[float, float],
        p2_px: tuple[float, float],
        length_mm: float,
        origin_px: tuple[float, float] | None = None,
        axis_angle_rad: float = 0.0,
    ) -> Calibration:
        """Scale from two image points a known distance apart (Tracker's calibration stick)."""
        d = math.dist(p1_px, p2_px)
        if not d > 0:
            raise TrackingError(f"calibration stick p1={p1_px} p2={p2_px}: the points coincide")
        if not (math.isfinite(length_mm) and length_mm > 0):
            raise TrackingError(f"calibration stick length_mm={length_mm}: must be > 0")
        return cls(length_mm / d, origin_px, axis_angle_rad)

    @property
    def has_scale(self) -> bool:
        return self.mm_per_px is not None and self.origin_px is not None

    def rotate_up(
        self, x_px: np.ndarray, y_px: np.ndarray, origin: tuple[float, float] = (0.0, 0.0)
    ) -> tuple[np.ndarray, np.ndarray]:
        """Image coordinates -> world axes in px units (y up), relative to `origin`."""
        dx = np.asarray(x_px, float) - origin[0]
        dy = -(np.asarray(y_px, float) - origin[1])  # image rows grow downwards
        c, s = math.cos(self.axis_angle_rad), math.sin(self.axis_angle_rad)
        return c * dx + s * dy, -s * dx + c * dy

    def to_mm(self, x_px: np.ndarray, y_px: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World coordinates [mm]; NaN where the scale or the origin is unknown."""
        if not self.has_scale:
            nan = np.full(np.shape(x_px), np.nan)
            return nan, nan.copy()
        u, v = self.rotate_up(x_px, y_px, self.origin_px)
        return u * self.mm_per_px, v * self.mm_per_px

    def to_px(self, x_mm: np.ndarray, y_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of to_mm (for rendering world-frame scenes, e.g. the virtual camera)."""
        if not self.has_scale:
            raise TrackingError("calibration to_px needs mm_per_px and origin_px")
        u = np.asarray(x_mm, float) / self.mm_per_px
        v = np.asarray(y_mm, float) / self.mm_per_px
        c, s = math.cos(self.axis_angle_rad), math.sin(self.axis_angle_rad)
        dx, dy = c * u - s * v, s * u + c * v
        return dx + self.origin_px[0], self.origin_px[1] - dy
