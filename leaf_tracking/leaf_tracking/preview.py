"""Annotated images: the debug image of the node and the --preview PNG of the CLI."""

from __future__ import annotations

import cv2
import numpy as np

# BGR colours per marker (cycled), chosen to stay distinct on gray frames
_COLOURS = (
    (0, 200, 255),
    (0, 255, 0),
    (255, 128, 0),
    (255, 0, 255),
    (0, 0, 255),
    (255, 255, 0),
    (128, 255, 128),
    (200, 100, 255),
)


def to_bgr8(gray: np.ndarray) -> np.ndarray:
    """Display copy: 16-bit and float frames are stretched to their own min..max."""
    if gray.dtype != np.uint8:
        g = gray.astype(np.float32)
        lo, hi = float(g.min()), float(g.max())
        gray = np.clip((g - lo) * (255.0 / max(hi - lo, 1e-9)), 0, 255).astype(np.uint8)
    return cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR)


def annotate(
    gray: np.ndarray,
    names,
    x_px,
    y_px,
    valid,
    radius_px: float = 4.0,
    tracks: dict[str, list[tuple[float, float]]] | None = None,
    scale: int = 1,
) -> np.ndarray:
    """BGR image with each marker circled (solid: valid, cross: invalid/predicted), labelled,
    and optionally its track drawn as a polyline."""
    img = to_bgr8(gray)
    if scale > 1:
        img = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    sh = 4  # fixed-point bits: sub-pixel positions drawn without rounding
    f = scale * (1 << sh)
    for i, name in enumerate(names):
        col = _COLOURS[i % len(_COLOURS)]
        if tracks and tracks.get(name):
            pts = np.array([[x * f, y * f] for x, y in tracks[name]], np.int32)
            cv2.polylines(img, [pts], False, col, 1, cv2.LINE_AA, sh)
        c = (int(x_px[i] * f), int(y_px[i] * f))
        r = int((radius_px + 3) * f)
        if valid[i]:
            cv2.circle(img, c, r, col, 1, cv2.LINE_AA, sh)
        else:
            cv2.drawMarker(
                img,
                (int(x_px[i] * scale), int(y_px[i] * scale)),
                col,
                cv2.MARKER_TILTED_CROSS,
                int(3 * radius_px * scale),
                1,
            )
        cv2.putText(
            img,
            name,
            (int(x_px[i] * scale + (radius_px + 5) * scale), int(y_px[i] * scale - 4)),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4 + 0.1 * scale,
            col,
            1,
            cv2.LINE_AA,
        )
    return img
