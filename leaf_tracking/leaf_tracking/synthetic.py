"""Synthetic frames of round markers with known sub-pixel centres (ground truth for tests,
benchmarks and the virtual rig's camera).

Coordinate convention (the tracker's too): pixel (row i, column j) has its centre at
x = j, y = i, as in OpenCV's moments.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import cv2
import numba
import numpy as np

from .errors import TrackingError

_POLARITIES = ("dark", "bright")
_SUBROWS = 8  # sub-rows per pixel row of a disk's coverage (exact along each sub-row)
_SUB = (np.arange(_SUBROWS) - (_SUBROWS - 1) / 2.0) / _SUBROWS
_SHIFT = 4  # cv2 sub-pixel drawing of strokes: coordinates in 1/16 px


def render_on_one_thread() -> None:
    """Run OpenCV (the renderer's full-frame passes) on the calling thread only. Its thread
    pool's workers busy-wait after each parallel call: a live camera rendering at 100 frames/s
    paid ~1 ms of CPU per frame for that spin, more than the frame itself (docs/rig.md,
    bench/e2e_parts.py camera_threads). Process-wide: for a node that renders live."""
    cv2.setNumThreads(1)


def compile_kernels() -> None:
    """Compile (or load from numba's cache) the markers' loops before the first frame: a live
    camera's first frame would otherwise wait for the compiler (about a second)."""
    i0, j0, cov = disk_coverage(np.array([[2.0, 2.0]]), 1.0)
    _paint_disks(
        np.zeros((4, 4), np.float32), i0, j0, cov, np.float32(1), np.empty((1, 4), np.int64)
    )


def disk_coverage(xy: np.ndarray, radius_px: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coverage of disks centred at xy[k] = (x, y): (row0 [k], col0 [k], cov [k, n, n]), cov the
    fraction of each pixel's area inside the disk, exact along 8 sub-rows per pixel row (a
    chord's overlap with each pixel column), so it is symmetric about the centre and the blob's
    centroid is the centre to < 0.01 px for radii >= 4 px (the pixel grid itself leaves a few
    1/1000 px: tests/unit/leaf_tracking/test_synthetic.py). One compiled loop over all disks
    (the numpy formula, _disk_coverage_numpy, in the same operations: the same numbers; its ~15
    small array calls were ~100 us of a live camera's frame)."""
    r = float(radius_px)
    n = math.ceil(2.0 * r + 1.0) + 1
    xy = np.ascontiguousarray(xy, dtype=np.float64).reshape(-1, 2)
    i0 = np.floor(xy[:, 1] - r + 0.5).astype(np.int64)
    j0 = np.floor(xy[:, 0] - r + 0.5).astype(np.int64)
    cov = np.empty((xy.shape[0], n, n), np.float32)
    _coverage(xy, r, i0, j0, _SUB, cov)
    return i0, j0, cov


@numba.njit(cache=True, nogil=True)
def _coverage(xy, r, i0, j0, sub, cov):  # pragma: no cover - jitted
    n = cov.shape[1]
    m = sub.shape[0]
    for k in range(xy.shape[0]):
        x, y = xy[k, 0], xy[k, 1]
        for a in range(n):
            base = (i0[k] - y) + a
            for c in range(n):
                edge = ((j0[k] - x) + c) - 0.5
                acc = 0.0
                for s in range(m):
                    dy = base + sub[s]
                    half = math.sqrt(max(r * r - dy * dy, 0.0))
                    acc += max(min(half, edge + 1.0) - max(-half, edge), 0.0)
                cov[k, a, c] = acc / m


@numba.njit(cache=True, nogil=True)
def _paint_disks(img, i0s, j0s, covs, level, box):  # pragma: no cover - jitted
    """FrameRenderer._paint_numpy's arithmetic per pixel (float32: c * (level - p) + p);
    the drawn patches' (a, b, cl, cr) into box, their count returned."""
    h, w = img.shape
    n = covs.shape[1]
    drawn = 0
    for k in range(covs.shape[0]):
        i0, j0 = i0s[k], j0s[k]
        a, b = max(i0, 0), min(i0 + n, h)
        cl, cr = max(j0, 0), min(j0 + n, w)
        if a >= b or cl >= cr:
            continue  # outside the frame
        for i in range(a, b):
            for j in range(cl, cr):
                p = img[i, j]
                img[i, j] = p + covs[k, i - i0, j - j0] * (level - p)
        box[drawn, 0], box[drawn, 1], box[drawn, 2], box[drawn, 3] = a, b, cl, cr
        drawn += 1
    return drawn


def _disk_coverage_numpy(xy: np.ndarray, radius_px: float):
    """disk_coverage as numpy arrays (the reference its compiled loop is tested against)."""
    r = float(radius_px)
    n = math.ceil(2.0 * r + 1.0) + 1
    x, y = xy[:, 0], xy[:, 1]
    i0 = np.floor(y - r + 0.5).astype(np.int64)
    j0 = np.floor(x - r + 0.5).astype(np.int64)
    steps = np.arange(n, dtype=np.float64)
    dy = (i0 - y)[:, None, None] + steps[None, :, None] + _SUB[None, None, :]  # (k, n, sub)
    half = np.sqrt(np.maximum(r * r - dy * dy, 0.0))[..., None]  # (k, n, sub, 1)
    edge = ((j0 - x)[:, None] + steps[None, :] - 0.5)[:, None, None, :]  # (k, 1, 1, n)
    inside = np.minimum(half, edge + 1.0) - np.maximum(-half, edge)
    cov = np.maximum(inside, 0.0).mean(axis=2).astype(np.float32)
    return i0, j0, cov


@dataclass(frozen=True)
class Stroke:
    """A polyline painted under the markers (a leaf): points [px] (k, 2) as (x, y), line
    thickness [px] and grey level."""

    points_px: np.ndarray
    thickness_px: int
    level: float


class FrameRenderer:
    """The one renderer of marker frames (synth_video, the tracker tests and benchmarks, the
    virtual rig's camera): a flat background, optional strokes (leaves) under the markers,
    anti-aliased disks painted at sub-pixel centres, then blur, illumination (flicker) and
    Gaussian noise, converted to uint8 or uint16 (the same numbers x 256) in one pass.

    shape (height, width) [px]; background and marker_level grey levels (0..255 scale);
    radius_px the disks' radius; noise_std the std of additive noise [grey levels]: drawn afresh
    per frame from rng (noise_bank=0) or picked per frame from noise_bank frames drawn once
    (a fresh full-frame normal draw costs more than everything else: the live camera's choice);
    blur: Gaussian sigma [px] (0 = none). Noise needs rng, for reproducible frames.

    reuse=True (a live camera's choice): the scene is not repainted from scratch per frame;
    what the last frame drew (its strokes, its markers' patches) is cleared back to the
    background and the new ones drawn, and the frame is written into one output buffer, so the
    returned array is overwritten by the next render (copy it to keep it). The frames are the
    same as without reuse (tests/unit/leaf_tracking/test_synthetic.py)."""

    def __init__(
        self,
        shape: tuple[int, int],
        background: float,
        marker_level: float,
        radius_px: float = 4.0,
        *,
        noise_std: float = 0.0,
        noise_bank: int = 0,
        blur: float = 0.0,
        rng: np.random.Generator | None = None,
        dtype: type = np.uint8,
        reuse: bool = False,
    ) -> None:
        if len(shape) != 2 or shape[0] < 1 or shape[1] < 1:
            raise TrackingError(f"shape={shape!r}: expected (height, width) with both >= 1")
        if not radius_px > 0:
            raise TrackingError(f"radius_px={radius_px}: must be > 0")
        if not (noise_std >= 0 and blur >= 0 and noise_bank >= 0):
            raise TrackingError(
                f"noise_std={noise_std}, blur={blur}, noise_bank={noise_bank}: must be >= 0"
            )
        if noise_std > 0 and rng is None:
            raise TrackingError(
                "noise_std > 0 needs rng (a numpy Generator) for reproducible frames"
            )
        if dtype not in (np.uint8, np.uint16):
            raise TrackingError(f"dtype={dtype!r}: allowed are numpy.uint8 and numpy.uint16")
        self.shape = (int(shape[0]), int(shape[1]))
        self.background, self.marker_level = float(background), float(marker_level)
        self.radius_px, self.noise_std, self.blur = float(radius_px), float(noise_std), blur
        self.rng, self.dtype = rng, dtype
        self._scene = np.empty(self.shape, np.float32)
        self.reuse = bool(reuse)
        self._drawn = None  # reuse: (strokes as drawn, marker patches) of the last frame
        self._out = np.empty(self.shape, dtype) if reuse else None
        self._bank = None
        self._fresh = None
        if noise_std > 0 and noise_bank > 0:
            self._bank = rng.normal(0, noise_std, (noise_bank, *self.shape)).astype(np.float32)
        elif noise_std > 0:
            self._fresh = np.empty(self.shape, np.float32)

    def _paint(self, img: np.ndarray, i0s, j0s, covs) -> list[tuple[int, int, int, int]]:
        """Blend the marker level over what is there (paint over a leaf), clipped to the frame;
        returns the patches painted (rows a:b, columns cl:cr). One compiled loop
        (_paint_disks); _paint_numpy is the same per patch in numpy (the same pixels)."""
        box = np.empty((covs.shape[0], 4), np.int64)
        drawn = _paint_disks(img, i0s, j0s, covs, np.float32(self.marker_level), box)
        return [tuple(b) for b in box[:drawn].tolist()]

    def _paint_numpy(self, img: np.ndarray, i0s, j0s, covs) -> list[tuple[int, int, int, int]]:
        h, w = self.shape
        n = covs.shape[1]
        level = np.float32(self.marker_level)
        patches = []
        for i0, j0, c in zip(i0s.tolist(), j0s.tolist(), covs):
            a, b = max(i0, 0), min(i0 + n, h)
            cl, cr = max(j0, 0), min(j0 + n, w)
            if a >= b or cl >= cr:
                continue  # outside the frame
            patch = img[a:b, cl:cr]
            patch += c[a - i0 : b - i0, cl - j0 : cr - j0] * (level - patch)
            patches.append((a, b, cl, cr))
        return patches

    def _clear(self, img: np.ndarray, drawn) -> None:
        """Back to the background where the last frame drew: its marker patches, then its
        strokes drawn again in the background level (cv2 sets a float image's stroke pixels,
        it does not blend them: the same pixels come back)."""
        strokes, patches = drawn
        bg = self.background
        for a, b, cl, cr in patches:
            img[a:b, cl:cr] = bg
        for pts, thickness in strokes:
            cv2.polylines(img, [pts], False, bg, thickness, cv2.LINE_AA, _SHIFT)

    def render(
        self,
        markers: Mapping[str, tuple[float, float] | None],
        strokes: Sequence[Stroke] = (),
        brightness: float = 1.0,
    ) -> np.ndarray:
        """One frame: markers name -> (x_px, y_px) centre, or None for a hidden marker (pixel
        (row i, column j) has its centre at x = j, y = i); brightness: illumination factor."""
        if not brightness >= 0:
            raise TrackingError(f"brightness={brightness}: must be >= 0")
        shown = [(n, p) for n, p in markers.items() if p is not None]
        xy = None
        if shown:
            xy = np.array([p for _, p in shown], np.float64).reshape(-1, 2)
            bad = ~np.isfinite(xy).all(axis=1)
            if bad.any():
                n, p = shown[int(np.argmax(bad))]
                raise TrackingError(f"marker {n!r}: position {tuple(p)} is not finite")
        img = self._scene
        drawn, self._drawn = self._drawn, None  # None until this frame is complete
        if drawn is not None:
            self._clear(img, drawn)
        else:
            img.fill(self.background)
        lines = []
        for s in strokes:
            pts = np.rint(np.asarray(s.points_px, np.float64) * (1 << _SHIFT)).astype(np.int32)
            # on a float image cv2 draws LINE_AA as 8-connected: the leaves are not measured
            cv2.polylines(img, [pts], False, s.level, s.thickness_px, cv2.LINE_AA, _SHIFT)
            lines.append((pts, s.thickness_px))
        patches = [] if xy is None else self._paint(img, *disk_coverage(xy, self.radius_px))
        if self.reuse:
            self._drawn = (lines, patches)
        if self.blur > 0:
            img = cv2.GaussianBlur(
                img, (0, 0), sigmaX=self.blur, sigmaY=self.blur, borderType=cv2.BORDER_REPLICATE
            )
        scale = 256.0 if self.dtype == np.uint16 else 1.0
        depth = cv2.CV_16U if self.dtype == np.uint16 else cv2.CV_8U
        if self._bank is not None:
            noise, k = self._bank[int(self.rng.integers(len(self._bank)))], scale
        elif self._fresh is not None:
            noise = self.rng.standard_normal(out=self._fresh, dtype=np.float32)
            k = scale * self.noise_std
        else:
            noise, k = img, 0.0
        # brightness x scene + noise, rounded and saturated to the output type in one pass
        if self._out is not None:
            return cv2.addWeighted(img, scale * brightness, noise, k, 0.0, self._out, depth)
        return cv2.addWeighted(img, scale * brightness, noise, k, 0.0, dtype=depth)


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
    """Render one grayscale frame of round markers (FrameRenderer, fresh noise).

    shape: (height, width) in px. markers: name -> (x_px, y_px) centre, or None for a marker
    that is hidden (occluded) in this frame. radius_px: disk radius. polarity: "dark" markers on
    a bright background or "bright" ones on a dark background. noise_std: std of additive
    Gaussian noise [grey levels]. blur: Gaussian blur sigma [px] (0 = none). brightness:
    multiplicative illumination factor (flicker). rng: noise generator (required when
    noise_std > 0, so that frames are reproducible). background: grey level of the background
    (default 200 for dark markers, 50 for bright). contrast: |marker - background| [grey
    levels]. dtype: np.uint8 or np.uint16 (16-bit frames use the same numbers x 256).
    """
    if polarity not in _POLARITIES:
        raise TrackingError(f"polarity={polarity!r}: allowed are {_POLARITIES}")
    if noise_std < 0 or blur < 0 or brightness < 0:
        raise TrackingError(
            f"noise_std={noise_std}, blur={blur}, brightness={brightness}: must all be >= 0"
        )
    bg = (200.0 if polarity == "dark" else 50.0) if background is None else float(background)
    level = bg + (-contrast if polarity == "dark" else contrast)
    r = FrameRenderer(
        shape, bg, level, radius_px, noise_std=noise_std, blur=blur, rng=rng, dtype=dtype
    )
    return r.render(markers, brightness=brightness)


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
