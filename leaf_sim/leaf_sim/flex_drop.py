"""The gravity drop test (paper, Fig. 5) of one leaf with a flexible lamina.

As leaf_sim.identify.simulate_drop for Eq. 1, on leaf_sim.flex_solver: the leaf alone (contact
off, no wind), released at rest from phi_start with a straight lamina, its lamina bending as it
swings. The recorded quantity is the chord angle phi or y_c, the height of the lamina point at
arc length l (Eq. 5's centre C, where the tracker's centre marker sits) above the joint.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from leaf_sim.errors import ModelError
from leaf_sim.params import LeafParams

QUANTITIES = ("phi", "y_c")


def points_at(shape: np.ndarray, arcs: tuple[float, ...]) -> np.ndarray:
    """(N, len(arcs), 2): the points at the given arc lengths from the base along (N, P, 2)
    polylines."""
    seg = np.linalg.norm(np.diff(shape, axis=1), axis=2)  # (N, P-1)
    cum = np.concatenate([np.zeros((shape.shape[0], 1)), np.cumsum(seg, axis=1)], axis=1)
    out = np.empty((shape.shape[0], len(arcs), 2))
    rows = np.arange(shape.shape[0])
    for j, s in enumerate(arcs):
        k = np.clip((cum < s).sum(axis=1) - 1, 0, seg.shape[1] - 1)
        f = (s - cum[rows, k]) / seg[rows, k]
        out[:, j] = shape[rows, k] + f[:, None] * (shape[rows, k + 1] - shape[rows, k])
    return out


def point_at_arc(shape: np.ndarray, s_m: float) -> np.ndarray:
    """(N, 2) positions of the point at arc length s_m from the base along (N, P, 2) polylines."""
    return points_at(shape, (s_m,))[:, 0]


def run_drop(
    leaf: LeafParams,
    t_end_s: float,
    dt_s: float,
    *,
    g: float,
    segments: int,
    phi_start_rad: float | None,
    rtol: float,
):
    """The flexible drop itself (leaf_sim.flex_solver's result): the leaf alone, released at
    rest from phi_start (default: its rest angle) with straight laminae, output every
    min(dt_s, 1 ms)."""
    from leaf_sim.flex_solver import simulate_flexible
    from leaf_sim.identify import drop_pair

    pair = dataclasses.replace(
        drop_pair(leaf, g), lamina_model="flexible", lamina_segments=int(segments)
    )
    n1 = int(segments) + 1
    y0 = np.zeros(4 * n1)
    y0[0] = y0[n1] = leaf.theta_e.phi0_rad if phi_start_rad is None else float(phi_start_rad)
    res = simulate_flexible(
        pair,
        float(t_end_s),
        y0=y0,
        output_dt_s=min(float(dt_s), 1e-3),
        rtol=rtol,
        atol=1e-10,
        lamina_contact=False,
    )
    if not res.ok:
        raise ModelError(f"flexible drop simulation failed: {res.message}")
    return res


def simulate_drop_flexible(
    leaf: LeafParams,
    t_s,
    *,
    g: float = 9.806,
    quantity: str = "y_c",
    phi_start_rad: float | None = None,
    segments: int = 3,
) -> np.ndarray:
    """phi or y_c of the flexible leaf at the times t_s (released at t = 0)."""
    if quantity not in QUANTITIES:
        raise ModelError(f"quantity = {quantity!r}; allowed {list(QUANTITIES)}")
    t = np.asarray(t_s, dtype=float)
    if t.size < 2 or np.any(np.diff(t) <= 0) or t[0] < 0:
        raise ModelError("simulate_drop_flexible: t_s must be >= 0 and increasing")
    res = run_drop(
        leaf,
        t[-1],
        np.min(np.diff(t)),
        g=g,
        segments=segments,
        phi_start_rad=phi_start_rad,
        rtol=1e-8,
    )
    if quantity == "phi":
        col = res.phi[:, 0]
    else:
        col = point_at_arc(res.shape[:, 0], leaf.lever_m)[:, 1]
    return np.interp(t, res.t_s, col)
