"""Full-frame marker detection: used to list candidate markers in a first frame and to
re-acquire markers lost for a while (all of them jointly, identity.py). ~2-4 ms per 640x480
frame, so the tracker calls it only when markers are lost.

Markers are found by their contrast to their own surroundings (a morphological top-hat), not
against the frame's median: a dark marker on a bright leaf strip can be brighter than the
background around the leaf, and a global threshold then misses it."""

from __future__ import annotations

import math

import cv2
import numpy as np

from .errors import TrackingError


def detect_blobs(
    img: np.ndarray,
    polarity: str,
    radius_px: float,
    min_contrast: float | None = None,
    k_noise: float = 6.0,
) -> np.ndarray:
    """Blobs of marker size (area pi r^2 / 4 .. 4 pi r^2) darker (or brighter) than their
    surroundings (a closing / opening with a square of side ~4 r) by more than k_noise x the
    response's robust noise and than min_contrast [grey levels] (default: 0.4 x the strongest
    response). Returns an (N, 4) array
    x, y, area [px], peak response, strongest first. Centroids are the binary components'
    (~0.3 px); refine them."""
    if img.ndim != 2:
        raise TrackingError(f"detect_blobs: expected a 2-D grayscale frame, got shape {img.shape}")
    if polarity not in ("dark", "bright"):
        raise TrackingError(f"detect_blobs: polarity={polarity!r}; allowed are dark, bright")
    f = cv2.GaussianBlur(img.astype(np.float32), (0, 0), 1.0)
    side = 2 * int(math.ceil(2.0 * radius_px)) + 1
    se = cv2.getStructuringElement(cv2.MORPH_RECT, (side, side))
    op = cv2.MORPH_BLACKHAT if polarity == "dark" else cv2.MORPH_TOPHAT
    resp = cv2.morphologyEx(f, op, se)
    sub = resp[::3, ::3]
    med = float(np.median(sub))
    noise = 1.4826 * float(np.median(np.abs(sub - med)))
    thr = med + k_noise * max(noise, 1e-6 * max(float(resp.max()), 1.0))
    # without a known marker contrast: 0.4 x the strongest response
    thr = max(thr, float(min_contrast) if min_contrast is not None else 0.4 * float(resp.max()))
    a0 = math.pi * radius_px**2
    found: list[tuple[float, float, float, float]] = []
    # several levels (as MSER does): a dark gap between two bright strips close together also
    # responds and joins the markers beside it into one large blob at a low level; at a higher
    # one the markers stand alone. A higher level is looked at only inside the components that
    # may hold more than one marker (too large, elongated, or larger than 1.5 markers): the
    # others only shrink there. One labelling of the frame instead of four (each 4-9 ms for a
    # 560x560 frame on the loaded 2-core machine: OpenCV's threads wait for a core).
    top = float(resp.max())
    levels = [v for v in (thr, 1.5 * thr, 2.2 * thr, 3.2 * thr) if v < top]
    work = [(0, 0, 0, resp, None)] if levels else []
    while work:
        li, ox, oy, r_win, keep = work.pop()
        mask = cv2.compare(r_win, levels[li], cv2.CMP_GT)
        if keep is not None:
            mask[~keep] = 0
        n, lab, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        for i in range(1, n):
            x, y, w, h, area = (int(v) for v in stats[i, :5])
            elongated = max(w, h) > 2.5 * min(w, h) + 1
            win = lab[y : y + h, x : x + w] == i
            if li + 1 < len(levels) and (elongated or area > 1.5 * a0):
                work.append((li + 1, ox + x, oy + y, r_win[y : y + h, x : x + w], win))
            if not (a0 / 4 <= area <= 4 * a0) or elongated:
                continue
            cx, cy = float(cents[i, 0]) + ox, float(cents[i, 1]) + oy
            if any(math.hypot(cx - fx, cy - fy) < radius_px for fx, fy, _a, _p in found):
                continue  # already found at a lower level
            found.append((cx, cy, float(area), float(r_win[y : y + h, x : x + w][win].max())))
    if not found:
        return np.zeros((0, 4))
    out = np.array(found)
    return out[np.argsort(-out[:, 3])]
