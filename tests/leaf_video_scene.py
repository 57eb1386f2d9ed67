"""An independent renderer of high-speed leaf-pair videos, for the tracker's tests and bench.

Written apart from leaf_tracking.synthetic, with other assumptions on purpose:
- scene: a textured, unevenly lit background; each lamina a bright band (a curved, bending
  strip with a darker midrib) on which the markers sit; a petiole strip to the left;
- markers: opaque paint discs (not added contrast) with a soft raised-cosine rim, composited
  over the scene, so the marker's surroundings differ by side (band / background, band end);
- optics: a defocus (pillbox) PSF, not a Gaussian;
- sensor: shot noise (variance growing with the grey level) + read noise + a per-row offset
  per frame (readout banding), mains flicker (100 Hz) + slow drift, 8-bit quantisation;
- motion: two curved laminae on their own hinge law at 5.5 Hz (bending with the stroke).
Truth is exact: each disc is rendered by symmetric supersampling about its centre, so its
coverage centroid is the centre (checked by the tests); everything else only adds background.

`contrast` is the paint's depth below the background (not below the band, which is brighter
by `band_gain`), `noise` the noise std at the background level: contrast / noise is the ratio
the issue talks about.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

LEAVES = ("natural", "artificial")
PARTS = (("base", 0.16), ("center", 0.56), ("tip", 0.95))  # arc-length fractions


@dataclass
class LeafVideo:
    shape: tuple[int, int] = (240, 320)
    fps: float = 900.0
    freq_hz: float = 5.5
    pivot: tuple[float, float] = (52.0, 118.0)
    pivot_gap: float = 26.0  # natural pivot above, artificial below [px]
    length: float = 190.0  # arc length of a lamina [px]
    band_px: float = 11.0  # lamina width
    radius: float = 4.6  # paint disc radius [px]
    rim: float = 0.8  # raised-cosine rim width [px]
    psf_radius: float = 1.2  # defocus disc radius [px]
    background: float = 95.0
    band_gain: float = 42.0  # lamina brighter than the background by this much
    contrast: float = 60.0  # paint below the background
    noise: float = 4.0  # noise std at the background level
    flicker: float = 0.06  # 100 Hz flicker amplitude (fraction)
    min_tip_gap: float = 13.0  # closest approach of the two tip markers [px]
    seed: int = 0

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        h, w = self.shape
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        # uneven illumination + blotchy texture, fixed for the scene
        light = 1.0 + 0.12 * (xx / w - 0.5) - 0.08 * ((yy / h - 0.5) ** 2)
        tex = cv2.GaussianBlur(self._rng.standard_normal((h, w)).astype(np.float32), (0, 0), 6)
        tex *= 4.0 / max(float(tex.std()), 1e-6)
        self._bg = (self.background * light + tex).astype(np.float32)
        self._row = np.arange(h, dtype=np.float32)
        # fixed supersampling grid, symmetric about 0 (exact coverage centroid)
        self._sub = (np.arange(7, dtype=np.float32) - 3.0) / 7.0

    # -- kinematics ---------------------------------------------------------------------------
    def _angles(self, t: float) -> dict[str, tuple[float, float]]:
        """(base angle, curvature) of each lamina; image y down, angles y-up."""
        w = 2 * math.pi * self.freq_hz * t
        sway = 0.12 * math.sin(w + 0.4)
        # opening angle: the tips close to min_tip_gap once per cycle
        close = math.asin((self.pivot_gap - self.min_tip_gap) / (2 * self.length * 0.95))
        half = close * (0.5 - 0.5 * math.cos(w)) - 0.035 * (0.5 + 0.5 * math.cos(w))
        kap = 0.0009 * math.sin(w + 1.3)
        return {"natural": (sway - half, kap), "artificial": (sway + half, kap)}

    def _arc(self, leaf: str, t: float, s: np.ndarray) -> np.ndarray:
        ang, kap = self._angles(t)[leaf]
        dy = -self.pivot_gap / 2 if leaf == "natural" else self.pivot_gap / 2
        px, py = self.pivot[0], self.pivot[1] + dy
        if abs(kap) < 1e-9:
            u, v = s, 0.0 * s
        else:
            u, v = np.sin(kap * s) / kap, (1 - np.cos(kap * s)) / kap
        c, sn = math.cos(ang), math.sin(ang)
        return np.column_stack([px + c * u - sn * v, py - (sn * u + c * v)])

    def truth(self, k: int) -> dict[str, tuple[float, float]]:
        t = k / self.fps
        out = {}
        for leaf in LEAVES:
            pts = self._arc(leaf, t, np.array([f * self.length for _, f in PARTS]))
            for (part, _), (x, y) in zip(PARTS, pts):
                out[f"{leaf}_{part}"] = (float(x), float(y))
        return out

    # -- rendering ----------------------------------------------------------------------------
    def clean(self, k: int, hidden: tuple[str, ...] = ()) -> np.ndarray:
        """Noise-free float frame k (before flicker and noise)."""
        t = k / self.fps
        h, w = self.shape
        band = np.zeros((h, w), np.uint8)
        rib = np.zeros_like(band)
        sh = 3  # polylines' fractional bits: 1/8 px vertices, anti-aliased edges
        for leaf in LEAVES:
            pts = self._arc(leaf, t, np.linspace(-6.0, self.length + 5.0, 40))
            ip = np.round(pts * (1 << sh)).astype(np.int32)
            cv2.polylines(band, [ip], False, 255, int(round(self.band_px)), cv2.LINE_AA, sh)
            cv2.polylines(rib, [ip], False, 255, 1, cv2.LINE_AA, sh)
        # petiole: a narrower strip from the left edge to the pivots
        p0 = np.array([[0, self.pivot[1] + 3], [self.pivot[0] - 4, self.pivot[1]]])
        cv2.polylines(
            band, [np.round(p0 * (1 << sh)).astype(np.int32)], False, 255, 6, cv2.LINE_AA, sh
        )
        bandf = band.astype(np.float32) * np.float32(1 / 255)
        ribf = rib.astype(np.float32) * np.float32(1 / 255)
        img = self._bg + self.band_gain * bandf - 9.0 * ribf * bandf
        paint = self.background - self.contrast
        for name, (x, y) in self.truth(k).items():
            if name in hidden:
                continue
            self._paint(img, x, y, paint)
        if self.psf_radius > 0:
            img = cv2.filter2D(img, -1, _pillbox(self.psf_radius), borderType=cv2.BORDER_REPLICATE)
        return img

    def _paint(self, img: np.ndarray, x: float, y: float, paint: float) -> None:
        h, w = img.shape
        half = int(math.ceil(self.radius + self.rim)) + 2
        j0, j1 = max(int(math.floor(x)) - half, 0), min(int(math.floor(x)) + half + 2, w)
        i0, i1 = max(int(math.floor(y)) - half, 0), min(int(math.floor(y)) + half + 2, h)
        if j0 >= j1 or i0 >= i1:
            return
        sub = self._sub
        yy = np.arange(i0, i1, dtype=np.float32)[:, None, None, None] + sub[None, None, :, None]
        xx = np.arange(j0, j1, dtype=np.float32)[None, :, None, None] + sub[None, None, None, :]
        d = np.sqrt((xx - x) ** 2 + (yy - y) ** 2)
        # raised-cosine rim: opaque inside radius - rim/2, clear beyond radius + rim/2
        z = np.clip((d - (self.radius - self.rim / 2)) / self.rim, 0.0, 1.0)
        alpha = (0.5 + 0.5 * np.cos(np.pi * z)).mean(axis=(2, 3)).astype(np.float32)
        patch = img[i0:i1, j0:j1]
        patch *= 1 - alpha
        patch += alpha * paint

    def frame(self, k: int, hidden: tuple[str, ...] = ()) -> np.ndarray:
        """8-bit frame k with flicker and sensor noise (noise drawn from the scene's rng)."""
        img = self.clean(k, hidden)
        t = k / self.fps
        img *= np.float32(
            1
            + self.flicker * math.sin(2 * math.pi * 100 * t + 0.3)
            + 0.02 * math.sin(2 * math.pi * 0.7 * t)
        )
        if self.noise > 0:
            rng = self._rng
            read = 0.5 * self.noise
            shot2 = self.noise**2 - read**2  # at the background level
            var = np.float32(read**2) + np.float32(shot2 / self.background) * np.maximum(img, 0)
            img += np.sqrt(var) * rng.standard_normal(img.shape, dtype=np.float32)
            img += (0.25 * self.noise * rng.standard_normal(img.shape[0], dtype=np.float32))[
                :, None
            ]
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def _pillbox(r: float) -> np.ndarray:
    n = int(math.ceil(r)) + 1
    sub = (np.arange(9) - 4) / 9.0
    yy, xx = np.mgrid[-n : n + 1, -n : n + 1].astype(float)
    d2 = (xx[..., None, None] + sub[None, None, :, None]) ** 2 + (
        yy[..., None, None] + sub[None, None, None, :]
    ) ** 2
    k = (d2 <= r * r).mean(axis=(2, 3)).astype(np.float32)
    return k / k.sum()


def names() -> tuple[str, ...]:
    return tuple(f"{leaf}_{part}" for leaf in LEAVES for part, _ in PARTS)
