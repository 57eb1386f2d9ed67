"""Side view of the two leaves and their six markers (the virtual camera's geometry); the
pixels are drawn by leaf_tracking.synthetic.FrameRenderer, the project's one marker renderer.

Geometry (world frame: origin = petiole joint O, x along the leaves, y up, metres), per leaf:
P = O + lP (cos phi, sin phi), C = P + l (cos theta_E, sin theta_E),
tip = P + L_lamina (cos theta_E, sin theta_E); the base marker sits on P.
A flexible lamina (LeafPose.lamina_x_m/_y_m: its points P ... tip in this frame, from the model)
is drawn as that polyline; its markers sit on it at their arc length: base at the first point,
tip at the last, centre at the fraction l / L_lamina of the polyline's length (paint stays where
it was put on the blade; the fraction keeps it there when the model's lamina is not exactly this
geometry's length).
Both petioles start at the same O (the artificial leaf is clamped on the natural petiole).
Pixels: u = origin_u + x / (mm_per_px * 1e-3), v = origin_v - y / (mm_per_px * 1e-3) (rows down).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import NamedTuple

import numpy as np

from leaf_lab.rig.errors import RigError
from leaf_tracking.synthetic import FrameRenderer, Stroke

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


class LeafPose(NamedTuple):
    """What the camera sees of one leaf: the model's angles and, for a flexible lamina, its
    points P ... tip in the joint frame [m] (empty = rigid)."""

    phi_rad: float
    theta_e_rad: float
    lamina_x_m: tuple | np.ndarray = ()
    lamina_y_m: tuple | np.ndarray = ()

    @classmethod
    def of(cls, state, leaf: str = "leaf") -> LeafPose:
        """From a leaf_interfaces/LeafState (or anything with its four fields); RigError (one
        line) if its lamina shape is unusable."""
        pose = cls(state.phi_rad, state.theta_e_rad, state.lamina_x_m, state.lamina_y_m)
        pts = lamina_polyline(pose, leaf)
        if pts is None:
            return pose
        xs, ys = zip(*pts)
        return pose._replace(lamina_x_m=xs, lamina_y_m=ys)


def _pose(p) -> LeafPose:
    return p if isinstance(p, LeafPose) else LeafPose(*p)


def lamina_polyline(pose: LeafPose, leaf: str = "leaf") -> list[tuple[float, float]] | None:
    """The points [m] of a flexible lamina, None for a rigid one; RigError if the shape is
    unusable (one line: which leaf, what is wrong). Plain floats: a model's chain has a handful
    of points, where numpy's per-call cost is all the cost."""
    xs, ys = pose.lamina_x_m, pose.lamina_y_m
    if len(xs) == 0 and len(ys) == 0:
        return None
    if len(xs) != len(ys) or len(xs) < 2:
        raise RigError(
            f"{leaf} lamina shape: {len(xs)} x and {len(ys)} y points; expected the "
            "same number, >= 2 (base ... tip), or none for a rigid lamina"
        )
    pts = [(float(x), float(y)) for x, y in zip(xs, ys)]
    if not all(math.isfinite(x) and math.isfinite(y) for x, y in pts):
        raise RigError(f"{leaf} lamina shape has non-finite points: {pts}")
    return pts


def point_at_arc(pts: list[tuple[float, float]], s: float) -> tuple[float, float]:
    """The point at arc length s [m] along a polyline (clamped to its ends)."""
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        d = math.hypot(x1 - x0, y1 - y0)
        if s <= d:
            f = max(s, 0.0) / d if d > 0 else 0.0
            return x0 + f * (x1 - x0), y0 + f * (y1 - y0)
        s -= d
    return pts[-1]


def _on_lamina(pts: list[tuple[float, float]], g: LeafGeometry) -> dict[str, tuple]:
    length = sum(math.dist(a, b) for a, b in zip(pts, pts[1:]))
    return {
        "origin": (0.0, 0.0),
        "base": pts[0],
        "center": point_at_arc(pts, length * g.lever_m / g.lamina_length_m),
        "tip": pts[-1],
    }


def leaf_points(
    phi_rad: float,
    theta_e_rad: float,
    g: LeafGeometry,
    lamina_x_m=(),
    lamina_y_m=(),
    leaf: str = "leaf",
) -> dict[str, tuple]:
    """World positions [m] of O, base (P), center (C) and tip of one leaf; with a flexible
    lamina's points (lamina_x_m, lamina_y_m) on its polyline (module docstring)."""
    pts = lamina_polyline(LeafPose(phi_rad, theta_e_rad, lamina_x_m, lamina_y_m), leaf)
    if pts is not None:
        return _on_lamina(pts, g)
    px, py = g.petiole_chord_m * math.cos(phi_rad), g.petiole_chord_m * math.sin(phi_rad)
    c, s = math.cos(theta_e_rad), math.sin(theta_e_rad)
    return {
        "origin": (0.0, 0.0),
        "base": (px, py),
        "center": (px + g.lever_m * c, py + g.lever_m * s),
        "tip": (px + g.lamina_length_m * c, py + g.lamina_length_m * s),
    }


def marker_world(
    angles: dict[str, tuple | LeafPose], geometry: dict[str, LeafGeometry] = DEFAULT_GEOMETRY
) -> dict[str, tuple[float, float]]:
    """{marker name: (x_m, y_m)} from {leaf: (phi, theta_e) or LeafPose}."""
    out = {}
    for leaf in LEAVES:
        p = _pose(angles[leaf])
        pts = leaf_points(p.phi_rad, p.theta_e_rad, geometry[leaf], *p[2:], leaf=leaf)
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
PETIOLE_PX, LAMINA_PX = 2, 3  # stroke thickness of the leaves


class CameraRenderer:
    """Leaf poses -> mono8 frames through the calibration (FrameRenderer draws the pixels).
    reuse: FrameRenderer's (the last frame's drawing cleared instead of the scene repainted,
    one output buffer: a frame is overwritten by the next render)."""

    def __init__(
        self,
        calib: Calibration,
        settings: RenderSettings,
        geometry: dict[str, LeafGeometry] = DEFAULT_GEOMETRY,
        reuse: bool = False,
    ) -> None:
        self.calib, self.s, self.geometry = calib, settings, geometry
        self.rng = np.random.default_rng(settings.seed)
        levels = (BACKGROUND, LEAF, MARKER)
        if settings.polarity == "dark":
            levels = tuple(255.0 - v for v in levels)
        self._leaf_level = levels[1]
        self._frame = FrameRenderer(
            (settings.height, settings.width),
            levels[0],
            levels[2],
            settings.marker_radius_px,
            noise_std=settings.noise_std,
            noise_bank=NOISE_BANK,
            rng=self.rng,
            reuse=reuse,
        )

    def markers_px(self, angles: dict[str, tuple | LeafPose]) -> dict[str, tuple[float, float]]:
        return self.scene_px(angles)[0]

    def scene_px(self, angles) -> tuple[dict[str, tuple[float, float]], list[Stroke]]:
        """Marker pixels and the leaves' strokes (petiole O-P, lamina P ... tip) of one frame."""
        to_px, markers, strokes = self.calib.to_px, {}, []
        for leaf in LEAVES:
            pose = _pose(angles[leaf])
            lamina = lamina_polyline(pose, leaf)
            g = self.geometry[leaf]
            if lamina is None:
                pts = leaf_points(pose.phi_rad, pose.theta_e_rad, g)
            else:
                pts = _on_lamina(lamina, g)
            for part in ("tip", "center", "base"):
                markers[f"{leaf}_{part}"] = to_px(*pts[part])
            if lamina is None:
                line = [markers[f"{leaf}_base"], markers[f"{leaf}_tip"]]
            else:
                line = [to_px(x, y) for x, y in lamina]
            strokes.append(Stroke((to_px(0.0, 0.0), line[0]), PETIOLE_PX, self._leaf_level))
            strokes.append(Stroke(line, LAMINA_PX, self._leaf_level))
        return markers, strokes

    def render(
        self, angles: dict[str, tuple | LeafPose], scene=None
    ) -> tuple[np.ndarray, list[str]]:
        """(mono8 frame, names of the markers hidden in it) for {leaf: (phi, theta_e) or
        LeafPose}, or for the scene_px(angles) already computed; RigError for an unusable
        lamina shape."""
        s = self.s
        markers, strokes = self.scene_px(angles) if scene is None else scene
        markers = dict(markers)  # a hidden marker is taken out of this frame's copy only
        hidden: list[str] = []
        if s.occlusion_prob > 0 and self.rng.random() < s.occlusion_prob:
            hidden.append(MARKERS[int(self.rng.integers(len(MARKERS)))])
            markers[hidden[0]] = None
        brightness = 1.0
        if s.flicker > 0:
            brightness += self.rng.uniform(-s.flicker, s.flicker)
        return self._frame.render(markers, strokes, brightness), hidden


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
