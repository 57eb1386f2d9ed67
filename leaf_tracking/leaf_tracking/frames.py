"""Frame normalisation (any supported frame -> 2-D grayscale the tracker reads) and
dropped-frame detection from frame counters or stamps."""

from __future__ import annotations

import math

import cv2
import numpy as np

from .errors import TrackingError

_DTYPES = (np.uint8, np.uint16, np.float32)


def to_gray(frame: np.ndarray, order: str = "bgr") -> np.ndarray:
    """2-D C-contiguous grayscale of the frame's own depth (uint8, uint16 or float32).

    Colour frames (3 or 4 channels, `order` "bgr" as OpenCV decodes or "rgb" as ROS rgb8) are
    converted with OpenCV's luma weights; the depth is kept (16-bit stays 16-bit)."""
    if not isinstance(frame, np.ndarray):
        raise TrackingError(f"frame: expected a numpy array, got {type(frame).__name__}")
    if frame.dtype.type not in _DTYPES:
        raise TrackingError(f"frame dtype {frame.dtype}: supported are uint8, uint16, float32")
    if frame.ndim == 3 and frame.shape[2] == 1:
        frame = frame[:, :, 0]
    if frame.ndim == 3:
        if frame.shape[2] not in (3, 4):
            raise TrackingError(f"frame shape {frame.shape}: colour frames need 3 or 4 channels")
        if order not in ("bgr", "rgb"):
            raise TrackingError(f"channel order {order!r}: allowed are bgr, rgb")
        code = {
            ("bgr", 3): cv2.COLOR_BGR2GRAY,
            ("bgr", 4): cv2.COLOR_BGRA2GRAY,
            ("rgb", 3): cv2.COLOR_RGB2GRAY,
            ("rgb", 4): cv2.COLOR_RGBA2GRAY,
        }
        return cv2.cvtColor(np.ascontiguousarray(frame), code[(order, frame.shape[2])])
    if frame.ndim != 2 or frame.shape[0] < 8 or frame.shape[1] < 8:
        raise TrackingError(
            f"frame shape {frame.shape}: expected (rows, cols[, channels]) with at least 8x8 px"
        )
    return np.ascontiguousarray(frame)


class DroppedFrameDetector:
    """Counts frames missing before each frame: from a frame counter when the source has one
    (camera counter, numbered file names), else from stamps and the nominal frame period."""

    def __init__(self, fps: float | None = None) -> None:
        if fps is not None and not (math.isfinite(fps) and fps > 0):
            raise TrackingError(f"fps={fps}: must be > 0")
        self.period_s = 1.0 / fps if fps else None
        self._last_counter: int | None = None
        self._last_t: float | None = None
        self.total = 0

    def update(self, counter: int | None = None, t_s: float | None = None) -> int:
        dropped = 0
        if counter is not None:
            if self._last_counter is not None:
                gap = int(counter) - self._last_counter
                if gap < 1:
                    raise TrackingError(
                        f"frame counter {counter} after {self._last_counter}: "
                        "counters must increase"
                    )
                dropped = gap - 1
            self._last_counter = int(counter)
        elif t_s is not None and self.period_s is not None:
            if self._last_t is not None:
                # a gap of 1.5 periods or more means at least one frame went missing
                dropped = max(int(round((t_s - self._last_t) / self.period_s)) - 1, 0)
        if t_s is not None:
            self._last_t = t_s
        self.total += dropped
        return dropped
