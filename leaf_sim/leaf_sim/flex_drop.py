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
from leaf_sim.params import ContactParams, LeafParams, PairParams, WindParams

QUANTITIES = ("phi", "y_c")


def point_at_arc(shape: np.ndarray, s_m: float) -> np.ndarray:
    """(N, 2) positions of the point at arc length s_m from the base along (N, P, 2) polylines."""
    seg = np.linalg.norm(np.diff(shape, axis=1), axis=2)  # (N, P-1)
    cum = np.concatenate([np.zeros((shape.shape[0], 1)), np.cumsum(seg, axis=1)], axis=1)
    out = np.empty((shape.shape[0], 2))
    for i in range(shape.shape[0]):
        k = int(np.clip(np.searchsorted(cum[i], s_m) - 1, 0, seg.shape[1] - 1))
        f = (s_m - cum[i, k]) / seg[i, k]
        out[i] = shape[i, k] + f * (shape[i, k + 1] - shape[i, k])
    return out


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
    from leaf_sim.flex_solver import simulate_flexible

    if quantity not in QUANTITIES:
        raise ModelError(f"quantity = {quantity!r}; allowed {list(QUANTITIES)}")
    t = np.asarray(t_s, dtype=float)
    if t.size < 2 or np.any(np.diff(t) <= 0) or t[0] < 0:
        raise ModelError("simulate_drop_flexible: t_s must be >= 0 and increasing")
    pair = PairParams(
        natural=leaf,
        artificial=leaf,
        gravity_mps2=g,
        start="unloaded",
        wind=WindParams(speed_mps=0.0, gust_amplitude=0.0),
        contact=ContactParams(enabled=False),
    )
    pair = dataclasses.replace(pair, lamina_model="flexible", lamina_segments=int(segments))
    phi_s = leaf.theta_e.phi0_rad if phi_start_rad is None else float(phi_start_rad)
    n1 = segments + 1
    y0 = np.zeros(4 * n1)
    y0[0] = y0[n1] = phi_s  # straight laminae at rest
    dt = float(np.min(np.diff(t)))
    res = simulate_flexible(
        pair,
        float(t[-1]),
        y0=y0,
        output_dt_s=min(dt, 1e-3),
        rtol=1e-8,
        atol=1e-10,
        lamina_contact=False,
    )
    if not res.ok:
        raise ModelError(f"flexible drop simulation failed: {res.message}")
    if quantity == "phi":
        col = res.phi[:, 0]
    else:
        col = point_at_arc(res.shape[:, 0], leaf.lever_m)[:, 1]
    return np.interp(t, res.t_s, col)
