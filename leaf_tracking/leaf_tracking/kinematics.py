"""Per-leaf quantities from the base (petiole end P), centre (C) and tip (T) markers, in the
calibrated world frame (origin = petiole joint O, x along the leaves, y up), as defined in
leaf_interfaces/LeafPose.msg:

- lamina_angle = atan2 of the P->T line from +x (needs only the axis angle);
- chord_angle = atan2(y_c, x_c), the line O->C (needs the origin);
- x_c, y_c = C in metres (needs scale and origin); deflection = y_c - y_c of the first frame in
  which the leaf was valid.
Separation = distance from the artificial tip to the natural lamina (polyline P->C->T) [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .calibration import Calibration
from .config import LEAVES, PARTS

NAN = float("nan")


@dataclass(frozen=True)
class LeafPose:
    valid: bool = False
    lamina_angle_rad: float = NAN
    chord_angle_rad: float = NAN
    x_c_m: float = NAN
    y_c_m: float = NAN
    deflection_m: float = NAN


def point_to_polyline(p: tuple[float, float], pts: list[tuple[float, float]]) -> float:
    """Shortest distance from p to the polyline through pts (same units)."""
    best = math.inf
    for (ax, ay), (bx, by) in zip(pts[:-1], pts[1:]):
        dx, dy = bx - ax, by - ay
        L2 = dx * dx + dy * dy
        t = 0.0 if L2 == 0 else min(max(((p[0] - ax) * dx + (p[1] - ay) * dy) / L2, 0.0), 1.0)
        best = min(best, math.hypot(p[0] - ax - t * dx, p[1] - ay - t * dy))
    return best


class LeafKinematics:
    def __init__(self, names: tuple[str, ...], calibration: Calibration) -> None:
        self.cal = calibration
        self._idx = {
            leaf: tuple(
                names.index(f"{leaf}_{part}") if f"{leaf}_{part}" in names else -1
                for part in PARTS
            )
            for leaf in LEAVES
        }
        self.leaves = tuple(leaf for leaf, ix in self._idx.items() if min(ix) >= 0)
        self._y0: dict[str, float] = {}
        a_tip = f"{LEAVES[1]}_tip"
        self._a_tip = names.index(a_tip) if a_tip in names else -1
        # the origin in the rotated frame: the same for every frame
        self._origin_uv = cal_origin_uv(calibration) if calibration.origin_px is not None else None

    def compute(
        self, x_px: np.ndarray, y_px: np.ndarray, valid: np.ndarray, mm=None
    ) -> tuple[dict[str, LeafPose], float, bool]:
        """mm: (x_mm, y_mm) of the markers if the caller has them (calibration.to_mm of the
        same points), else computed here."""
        cal = self.cal
        u, v = cal.rotate_up(x_px, y_px)  # axis-aligned, y up, px
        xm, ym = cal.to_mm(x_px, y_px) if mm is None else mm  # NaN without scale/origin
        # Python floats and bools: per-element numpy indexing costs more than the arithmetic
        # (issue 15: the tracker's per-frame Python at 100-900 fps); the same doubles
        u, v, xm, ym, ok = u.tolist(), v.tolist(), xm.tolist(), ym.tolist(), valid.tolist()
        poses = {}
        for leaf in LEAVES:
            ix = self._idx[leaf]
            if leaf not in self.leaves or not (ok[ix[0]] and ok[ix[1]] and ok[ix[2]]):
                poses[leaf] = LeafPose()
                continue
            b, c, t = ix
            lamina = math.atan2(v[t] - v[b], u[t] - u[b])
            chord = NAN
            if self._origin_uv is not None:
                uo, vo = self._origin_uv
                chord = math.atan2(v[c] - vo, u[c] - uo)
            xc, yc = xm[c] * 1e-3, ym[c] * 1e-3
            defl = NAN
            if math.isfinite(yc):
                y0 = self._y0.setdefault(leaf, yc)
                defl = yc - y0
            poses[leaf] = LeafPose(True, lamina, chord, xc, yc, defl)
        sep, sep_ok = NAN, False
        nat = self._idx[LEAVES[0]]
        if (
            cal.has_scale
            and self._a_tip >= 0
            and LEAVES[0] in self.leaves
            and ok[self._a_tip]
            and all(ok[i] for i in nat)
        ):
            pts = [(xm[i], ym[i]) for i in nat]
            sep = point_to_polyline((xm[self._a_tip], ym[self._a_tip]), pts) * 1e-3
            sep_ok = True
        return poses, sep, sep_ok


def cal_origin_uv(cal: Calibration) -> tuple[float, float]:
    """The origin in rotate_up's frame (as compute did per leaf and frame before)."""
    uo, vo = cal.rotate_up(np.array(cal.origin_px[0]), np.array(cal.origin_px[1]))
    return float(uo), float(vo)
