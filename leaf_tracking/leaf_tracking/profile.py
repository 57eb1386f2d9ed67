"""The marker's radial profile: a disc of radius R whose edge is blurred over a width s,

    E(d) = 0.5 erfc((d - R) / (sqrt(2) s)),   grey(p) = B + A E(|p - c|)  (sign-corrected),

fitted once per marker on the first frame (R, s: least squares over the disc and its rim,
numpy) and then used by the kernel (refine.py) as a table over d^2, for a per-frame
Gauss-Newton fit of (c_x, c_y, A, B). Why a fit: the thresholded centroid weights pixels near
the threshold by noise (a pixel flips in and out of the sum), which gave 0.34 px RMS at
contrast/noise 3; least squares on the whole rim uses every pixel by its information (0.14 px
on the same frames, docs/tracking.md).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erfc

NB = 256  # table bins over d^2
S_DEFAULT = 0.9  # edge width when the first frame cannot tell [px]


def edge(d: np.ndarray, radius: float, s: float) -> np.ndarray:
    return 0.5 * erfc((d - radius) / (math.sqrt(2.0) * s))


def tables(radius: float, s: float) -> tuple[np.ndarray, np.ndarray, float]:
    """E and dE/d(d^2) sampled at NB + 1 points over d^2 in [0, d2max]; d2max covers the
    disc and its rim out to 3 s beyond R (+ 0.5 px): farther out the pixels carry no position
    information, only the background's structure."""
    d2max = (radius + 3.0 * s + 0.5) ** 2
    d2 = np.linspace(0.0, d2max, NB + 1)
    d = np.sqrt(d2)
    e = edge(d, radius, s)
    de_dd = -np.exp(-((d - radius) ** 2) / (2 * s * s)) / (math.sqrt(2 * math.pi) * s)
    de_dd2 = de_dd / (2.0 * np.maximum(d, 1e-3))
    return e, de_dd2, float(d2max)


def fit_profile(
    img: np.ndarray, x: float, y: float, radius: float, sign: float
) -> tuple[float, float]:
    """(R, s) of the marker centred near (x, y): damped Gauss-Newton on (c_x, c_y, A, B, R, s)
    over the disc + rim, starting from the configured radius (which may be off by half);
    falls back to (radius, S_DEFAULT) when the fit does not settle inside sane bounds
    (0.4..2.5 x radius, 0.3..3 px)."""
    rad = 1.6 * radius + 3.0
    h, w = img.shape
    i0, i1 = max(int(y - rad) - 1, 0), min(int(y + rad) + 2, h)
    j0, j1 = max(int(x - rad) - 1, 0), min(int(x + rad) + 2, w)
    yy, xx = np.mgrid[i0:i1, j0:j1].astype(float)
    keep = np.hypot(xx - x, yy - y) <= rad
    v = sign * img[i0:i1, j0:j1].astype(float)[keep]
    X, Y = xx[keep], yy[keep]
    if v.size < 20:
        return radius, S_DEFAULT
    d0 = np.hypot(X - x, Y - y)
    inner, outer = d0 < 0.6 * radius, d0 > radius + 2.0
    if not inner.any() or not outer.any():
        return radius, S_DEFAULT
    b0 = float(np.median(v[outer]))
    p = np.array([x, y, float(v[inner].mean()) - b0, b0, radius, S_DEFAULT])
    for _ in range(30):
        d = np.hypot(X - p[0], Y - p[1])
        e = edge(d, p[4], p[5])
        g = np.exp(-((d - p[4]) ** 2) / (2 * p[5] ** 2)) / (math.sqrt(2 * math.pi) * p[5])
        dd = np.maximum(d, 1e-6)
        jac = np.column_stack(
            [
                p[2] * g * (X - p[0]) / dd,
                p[2] * g * (Y - p[1]) / dd,
                e,
                np.ones_like(e),
                p[2] * g,
                p[2] * g * (d - p[4]) / p[5],
            ]
        )
        r = v - (p[3] + p[2] * e)
        try:
            step = np.linalg.solve(jac.T @ jac + 1e-6 * np.eye(6), jac.T @ r)
        except np.linalg.LinAlgError:
            return radius, S_DEFAULT
        # steps limited to 0.5 px (centre, R) and 0.25 px (s): far from the solution the
        # linearisation overshoots, and a wrong start radius is far
        lim = np.array([0.5, 0.5, np.inf, np.inf, 0.5, 0.25])
        p += np.clip(step, -lim, lim)
        p[5] = min(max(abs(p[5]), 0.2), 4.0)
        if np.abs(step[[0, 1, 4, 5]]).max() < 1e-4:
            break
    if not (
        0.4 * radius <= p[4] <= 2.5 * radius
        and 0.3 <= p[5] <= 3.0
        and p[2] > 0
        and math.hypot(p[0] - x, p[1] - y) < radius
    ):
        return radius, S_DEFAULT
    return float(p[4]), float(p[5])
