"""Synthetic frames of round markers with known sub-pixel centres (ground truth for tests,
benchmarks and the virtual rig's camera).

Coordinate convention (the tracker's too): pixel (row i, column j) has its centre at
x = j, y = i, as in OpenCV's moments.
"""

from __future__ import annotations

from collections.abc import Mapping

import cv2
import numpy as np

from .errors import TrackingError

_POLARITIES = ("dark", "bright")


def render_markers(
    shape: tuple[int, int],
    markers: Mapping[str, tuple[float, float] | None],
    radius_px: float = 4.0,
    polarity: str = "dark",
    noise_std: float = 0.0,
    blur: float = 0.0,
    brightness: float = 1.0,
    rng: np.random.Generator | None = None,
    *,
    background: float | None = None,
    contrast: float = 140.0,
    dtype: type = np.uint8,
) -> np.ndarray:
    """Render one grayscale frame of round markers.

    shape: (height, width) in px. markers: name -> (x_px, y_px) centre, or None for a marker
    that is hidden (occluded) in this frame. radius_px: disk radius. polarity: "dark" markers on
    a bright background or "bright" ones on a dark background. noise_std: std of additive
    Gaussian noise [grey levels]. blur: Gaussian blur sigma [px] (0 = none). brightness:
    multiplicative illumination factor (flicker). rng: noise generator (required when
    noise_std > 0, so that frames are reproducible). background: grey level of the background
    (default 200 for dark markers, 50 for bright). contrast: |marker - background| [grey
    levels]. dtype: np.uint8 or np.uint16 (16-bit frames use the same numbers x 256).
    """
    if len(shape) != 2 or shape[0] < 1 or shape[1] < 1:
        raise TrackingError(f"shape={shape!r}: expected (height, width) with both >= 1")
    if polarity not in _POLARITIES:
        raise TrackingError(f"polarity={polarity!r}: allowed are {_POLARITIES}")
    if not radius_px > 0:
        raise TrackingError(f"radius_px={radius_px}: must be > 0")
    if noise_std < 0 or blur < 0 or brightness < 0:
        raise TrackingError(
            f"noise_std={noise_std}, blur={blur}, brightness={brightness}: must all be >= 0"
        )
    if noise_std > 0 and rng is None:
        raise TrackingError("noise_std > 0 needs rng (a numpy Generator) for reproducible frames")
    if dtype not in (np.uint8, np.uint16):
        raise TrackingError(f"dtype={dtype!r}: allowed are numpy.uint8 and numpy.uint16")
    h, w = int(shape[0]), int(shape[1])
    bg = (200.0 if polarity == "dark" else 50.0) if background is None else float(background)
    sign = -1.0 if polarity == "dark" else 1.0
    img = np.full((h, w), bg, np.float32)
    # Only a patch around each marker is rendered: full-frame supersampling would cost ~100x.
    half = int(np.ceil(radius_px + 4.0 * blur + 3.0))
    for name, pos in markers.items():
        if pos is None:
            continue
        x, y = float(pos[0]), float(pos[1])
        if not (np.isfinite(x) and np.isfinite(y)):
            raise TrackingError(f"marker {name!r}: position ({x}, {y}) is not finite")
        j0, j1 = max(int(np.floor(x)) - half, 0), min(int(np.floor(x)) + half + 2, w)
        i0, i1 = max(int(np.floor(y)) - half, 0), min(int(np.floor(y)) + half + 2, h)
        if j0 >= j1 or i0 >= i1:
            continue
        # 8x8 supersampling of the disk edge: area coverage per pixel, symmetric about (x, y),
        # so the rendered blob's centroid is the true centre to < 0.01 px.
        sub = (np.arange(8, dtype=np.float32) - 3.5) / 8.0
        yy = np.arange(i0, i1, dtype=np.float32)[:, None, None, None] + sub[None, None, :, None]
        xx = np.arange(j0, j1, dtype=np.float32)[None, :, None, None] + sub[None, None, None, :]
        cover = (((xx - x) ** 2 + (yy - y) ** 2) <= radius_px**2).mean(axis=(2, 3))
        patch = img[i0:i1, j0:j1]
        patch += sign * contrast * cover.astype(np.float32)
    if blur > 0:
        img = cv2.GaussianBlur(
            img, (0, 0), sigmaX=blur, sigmaY=blur, borderType=cv2.BORDER_REPLICATE
        )
    img *= np.float32(brightness)
    if noise_std > 0:
        img += np.float32(noise_std) * rng.standard_normal((h, w), dtype=np.float32)
    if dtype == np.uint16:
        return np.clip(img * 256.0, 0, 65535).astype(np.uint16)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def leaf_scene(
    t_s: float,
    origin_px: tuple[float, float] = (150.0, 240.0),
    length_px: float = 200.0,
    pivot_gap_px: float = 30.0,
    min_gap_px: float = 10.0,
    freq_hz: float = 6.0,
    sway_rad: float = 0.15,
) -> dict[str, tuple[float, float]]:
    """Marker centres of a flapping leaf pair at time t_s (image coordinates, y down).

    The natural lamina hangs from a pivot pivot_gap_px/2 above origin_px, the artificial one
    from a pivot as far below; both sway together by sway_rad and open/close against each
    other at freq_hz so that the two tips come within min_gap_px once per cycle. Base, centre and
    tip markers sit at 0.2, 0.6 and 1.0 x length_px from each pivot. Not a mechanical model: a
    ground-truth trajectory for tests and benchmarks."""
    if not 0 <= min_gap_px < pivot_gap_px:
        raise TrackingError(
            f"min_gap_px={min_gap_px}: must be in [0, pivot_gap_px={pivot_gap_px})"
        )
    w = 2 * np.pi * freq_hz * t_s
    phi = np.arcsin((pivot_gap_px - min_gap_px) / (2 * length_px)) * (1 - np.cos(w)) / 2
    psi = sway_rad * np.sin(w + 0.7)
    out = {}
    for leaf, dy, ang in (
        ("natural", -pivot_gap_px / 2, psi - phi),
        ("artificial", pivot_gap_px / 2, psi + phi),
    ):
        for part, f in (("base", 0.2), ("center", 0.6), ("tip", 1.0)):
            r = f * length_px
            # ang is measured y-up (counter-clockwise), image rows grow downwards
            out[f"{leaf}_{part}"] = (
                float(origin_px[0] + r * np.cos(ang)),
                float(origin_px[1] + dy - r * np.sin(ang)),
            )
    return out
