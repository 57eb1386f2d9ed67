"""Side-view rendering of the two leaves and their six markers (the virtual camera's core).

Geometry (world frame: origin = petiole joint O, x along the leaves, y up, metres), per leaf:
P = O + lP (cos phi, sin phi), C = P + l (cos theta_E, sin theta_E),
tip = P + L_lamina (cos theta_E, sin theta_E); the base marker sits on P.
Both petioles start at the same O (the artificial leaf is clamped on the natural petiole).
Pixels: u = origin_u + x / (mm_per_px * 1e-3), v = origin_v - y / (mm_per_px * 1e-3) (rows down).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import cv2
import numpy as np

from leaf_lab.rig.errors import RigError

LEAVES = ("natural", "artificial")
MARKERS = tuple(f"{leaf}_{part}" for leaf in LEAVES for part in ("tip", "center", "base"))


@dataclass(frozen=True)
class LeafGeometry:
    petiole_chord_m: float  # lP, joint O -> petiole end P
    lever_m: float  # l, P -> lamina centre C
    lamina_length_m: float  # P -> tip

    def __post_init__(self) -> None:
        for name, v in asdict(self).items():
            if not (0 < v < 1.0):
                raise RigError(f"leaf geometry {name}={v} m must be in (0, 1) m")
        if self.lever_m >= self.lamina_length_m:
            raise RigError(
                f"lever_m={self.lever_m} must be shorter than "
                f"lamina_length_m={self.lamina_length_m} (C lies on the lamina)"
            )


# leaf_sim defaults (brief / model_notes §0, §6): artificial lP 10 mm, l 50 mm, lamina 105 mm;
# natural lP 5 mm, l 65 mm, lamina 130 mm.
DEFAULT_GEOMETRY = {
    "artificial": LeafGeometry(0.010, 0.050, 0.105),
    "natural": LeafGeometry(0.005, 0.065, 0.130),
}


@dataclass(frozen=True)
class Calibration:
    mm_per_px: float
    origin_u_px: float  # column of O
    origin_v_px: float  # row of O

    def __post_init__(self) -> None:
        if not self.mm_per_px > 0:
            raise RigError(f"mm_per_px={self.mm_per_px} must be > 0")

    def to_px(self, x_m: float, y_m: float) -> tuple[float, float]:
        s = 1e3 / self.mm_per_px
        return self.origin_u_px + x_m * s, self.origin_v_px - y_m * s

    def to_m(self, u_px: float, v_px: float) -> tuple[float, float]:
        s = self.mm_per_px * 1e-3
        return (u_px - self.origin_u_px) * s, (self.origin_v_px - v_px) * s


def leaf_points(phi_rad: float, theta_e_rad: float, g: LeafGeometry) -> dict[str, tuple]:
    """World positions [m] of O, base (P), center (C) and tip of one leaf."""
    px, py = g.petiole_chord_m * math.cos(phi_rad), g.petiole_chord_m * math.sin(phi_rad)
    c, s = math.cos(theta_e_rad), math.sin(theta_e_rad)
    return {
        "origin": (0.0, 0.0),
        "base": (px, py),
        "center": (px + g.lever_m * c, py + g.lever_m * s),
        "tip": (px + g.lamina_length_m * c, py + g.lamina_length_m * s),
    }


def marker_world(
    angles: dict[str, tuple[float, float]], geometry: dict[str, LeafGeometry] = DEFAULT_GEOMETRY
) -> dict[str, tuple[float, float]]:
    """{marker name: (x_m, y_m)} from {leaf: (phi, theta_e)}."""
    out = {}
    for leaf in LEAVES:
        pts = leaf_points(*angles[leaf], geometry[leaf])
        for part in ("tip", "center", "base"):
            out[f"{leaf}_{part}"] = pts[part]
    return out


def reach_view(
    geometry: dict[str, LeafGeometry], width: int, height: int, margin_m: float = 0.004
) -> Calibration:
    """The view that holds every marker wherever the leaves can go: each point of a leaf lies
    within its reach lP + L_lamina of the joint O. The artificial leaf can flip over (up and
    behind O, seen at >= 8 m/s and at mu = 0.6), the natural one hangs from O and is pushed along
    +x: so x in [-R_A, R], y in [-R, R_A] with R = the larger reach, plus a margin (a marker's
    radius and some). The scale is the larger of the two axes' needs; O is placed so that the
    box is centred in the frame."""
    r_a = geometry["artificial"].petiole_chord_m + geometry["artificial"].lamina_length_m
    r = max(r_a, geometry["natural"].petiole_chord_m + geometry["natural"].lamina_length_m)
    x0, x1, y0, y1 = -r_a - margin_m, r + margin_m, -r - margin_m, r_a + margin_m
    mm_per_px = 1e3 * max((x1 - x0) / width, (y1 - y0) / height)
    s = 1e3 / mm_per_px
    u0 = (width - (x1 - x0) * s) / 2 - x0 * s
    v0 = (height - (y1 - y0) * s) / 2 + y1 * s
    return Calibration(mm_per_px, u0, v0)


@dataclass
class RenderSettings:
    width: int = 640
    height: int = 480
    marker_radius_px: float = 4.0
    polarity: str = "bright"  # bright markers on a dark scene, or dark on bright
    noise_std: float = 2.0  # grey levels
    flicker: float = 0.03  # relative brightness change, uniform in +-flicker per frame
    occlusion_prob: float = 0.0  # probability per frame that one random marker is hidden
    seed: int = 0

    def __post_init__(self) -> None:
        if not (16 <= self.width <= 8192 and 16 <= self.height <= 8192):
            raise RigError(f"image size {self.width}x{self.height} must be 16..8192 px")
        if not 1.0 <= self.marker_radius_px <= 50.0:
            raise RigError(f"marker_radius_px={self.marker_radius_px} must be 1..50")
        if self.polarity not in ("bright", "dark"):
            raise RigError(f"polarity={self.polarity!r} must be 'bright' or 'dark'")
        for name in ("noise_std", "flicker", "occlusion_prob"):
            if not 0 <= getattr(self, name) <= (1.0 if name != "noise_std" else 100.0):
                raise RigError(f"{name}={getattr(self, name)} is out of range")


# grey levels of the scene (bright polarity; dark polarity inverts them)
BACKGROUND, LEAF, MARKER = 50.0, 80.0, 230.0
NOISE_BANK = 8  # pre-drawn noise frames: per-frame normal noise on a full image is the hot spot


class CameraRenderer:
    def __init__(
        self,
        calib: Calibration,
        settings: RenderSettings,
        geometry: dict[str, LeafGeometry] = DEFAULT_GEOMETRY,
    ) -> None:
        self.calib, self.s, self.geometry = calib, settings, geometry
        self.rng = np.random.default_rng(settings.seed)
        h, w = settings.height, settings.width
        self._noise = None
        if settings.noise_std > 0:
            self._noise = self.rng.normal(0, settings.noise_std, (NOISE_BANK, h, w)).astype(
                np.float32
            )

    def markers_px(self, angles: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
        return {k: self.calib.to_px(*v) for k, v in marker_world(angles, self.geometry).items()}

    def render(self, angles: dict[str, tuple[float, float]]) -> tuple[np.ndarray, list[str]]:
        """(mono8 frame, names of the markers hidden in it) for {leaf: (phi, theta_e)}."""
        s = self.s
        img = np.full((s.height, s.width), BACKGROUND, np.float32)
        shift = 4  # cv2 sub-pixel drawing: coordinates in 1/16 px
        for leaf in LEAVES:
            pts = leaf_points(*angles[leaf], self.geometry[leaf])
            o, p, tip = (self.calib.to_px(*pts[k]) for k in ("origin", "base", "tip"))
            for a, b, thick in ((o, p, 2), (p, tip, 3)):
                cv2.line(img, _fix(a, shift), _fix(b, shift), LEAF, thick, cv2.LINE_AA, shift)
        hidden: list[str] = []
        if s.occlusion_prob > 0 and self.rng.random() < s.occlusion_prob:
            hidden.append(MARKERS[int(self.rng.integers(len(MARKERS)))])
        for name, (u, v) in self.markers_px(angles).items():
            if name not in hidden:
                _disk(img, u, v, s.marker_radius_px, MARKER)
        if s.flicker > 0:
            img *= 1.0 + self.rng.uniform(-s.flicker, s.flicker)
        if self._noise is not None:
            img += self._noise[int(self.rng.integers(NOISE_BANK))]
        if s.polarity == "dark":
            img = 255.0 - img
        return np.clip(img, 0, 255).astype(np.uint8), hidden


def _fix(p: tuple[float, float], shift: int) -> tuple[int, int]:
    return int(round(p[0] * (1 << shift))), int(round(p[1] * (1 << shift)))


def _disk(img: np.ndarray, u: float, v: float, r: float, value: float) -> None:
    """Anti-aliased disk centred at (u, v) (pixel centres at integer coordinates): coverage
    clip(r + 0.5 - distance, 0, 1) is symmetric about the centre, so the marker's intensity
    centroid is where the geometry puts it, to well below 0.1 px."""
    h, w = img.shape
    u0, u1 = max(0, int(math.floor(u - r - 1))), min(w, int(math.ceil(u + r + 2)))
    v0, v1 = max(0, int(math.floor(v - r - 1))), min(h, int(math.ceil(v + r + 2)))
    if u0 >= u1 or v0 >= v1:
        return  # outside the frame
    yy, xx = np.mgrid[v0:v1, u0:u1]
    cov = np.clip(r + 0.5 - np.hypot(xx - u, yy - v), 0.0, 1.0).astype(np.float32)
    patch = img[v0:v1, u0:u1]
    patch += cov * (value - patch)


def calibration_document(
    calib: Calibration,
    settings: RenderSettings,
    markers_px: dict[str, tuple[float, float]],
    fps: float | None = None,
    search_px: float | None = None,
) -> dict:
    """The tracker's marker configuration (leaf_tracking.config YAML: fps, defaults, markers,
    calibration) describing this camera: same scale and origin, initial marker pixels; with
    search_px, the tracker's search box half-size (tracking.search_px)."""
    doc: dict = {}
    if fps is not None:
        doc["fps"] = float(fps)
    doc["defaults"] = {
        "radius_px": float(settings.marker_radius_px),
        "polarity": settings.polarity,
    }
    doc["markers"] = {
        k: [round(float(u), 3), round(float(v), 3)] for k, (u, v) in markers_px.items()
    }
    doc["calibration"] = {
        "mm_per_px": float(calib.mm_per_px),
        "origin_px": [float(calib.origin_u_px), float(calib.origin_v_px)],
    }
    if search_px:
        doc["tracking"] = {"search_px": float(search_px)}
    return doc
