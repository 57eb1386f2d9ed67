"""Full-frame marker detection (threshold + connected components): used to list candidate
markers in a first frame and to re-acquire a marker lost for a while. ~1-3 ms per frame, so the
tracker calls it only when a marker has been lost for several frames."""

from __future__ import annotations

import math

import cv2
import numpy as np

from .errors import TrackingError


def detect_blobs(img: np.ndarray, polarity: str, radius_px: float,
                 level: float = 0.5) -> np.ndarray:
    """Blobs of marker size (area pi r^2 / 4 .. 4 pi r^2) darker (or brighter) than the frame's
    median by more than `level` x (median - extreme). Returns an (N, 3) array x, y, area [px],
    largest first. The centroids are those of the binary components (~0.3 px); refine them."""
    if img.ndim != 2:
        raise TrackingError(f"detect_blobs: expected a 2-D grayscale frame, got shape {img.shape}")
    if polarity not in ("dark", "bright"):
        raise TrackingError(f"detect_blobs: polarity={polarity!r}; allowed are dark, bright")
    sub = img[::4, ::4]
    med = float(np.median(sub))
    if polarity == "dark":
        extreme = float(img.min())
        thr = med - level * (med - extreme)
        mask = cv2.compare(img, thr, cv2.CMP_LT)
    else:
        extreme = float(img.max())
        thr = med + level * (extreme - med)
        mask = cv2.compare(img, thr, cv2.CMP_GT)
    if abs(extreme - med) <= 0:
        return np.zeros((0, 3))
    n, _lab, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
    area = stats[1:, cv2.CC_STAT_AREA].astype(float)
    a0 = math.pi * radius_px ** 2
    keep = (area >= a0 / 4) & (area <= 4 * a0)
    out = np.column_stack([cents[1:, 0], cents[1:, 1], area])[keep]
    return out[np.argsort(-out[:, 2])] if len(out) else np.zeros((0, 3))
