"""Contact-separation triboelectric generator (TENG) into a load resistor, driven by a gap x(t).

Standard contact-mode relations (Niu & Wang, Nano Energy 2014; Zi et al., Nat. Commun. 6:8376):

    V = -Q/(S eps0) * (d0 + x) + sigma x / eps0,      V = R dQ/dt  (the load)

Q is the charge transferred through the external circuit (0 when the laminae touch), S the
contact area, sigma the tribo-charge density, d0 = sum(d_i / eps_ri) the effective dielectric
thickness. With x held over a step h the ODE is linear: Q relaxes to the short-circuit charge
Q_sc = S sigma x/(d0 + x) with rate b = (d0 + x)/(S eps0 R); the step is integrated exactly
(Q <- Q_sc + (Q - Q_sc) e^{-b h}), which is stable however small R C gets when x is large.

Defaults give the paper's magnitudes (Meder et al. 2022: ~0.9 nC per contact, ~20 V into the scope
input, uA spikes): S = 5 cm^2 (the overlapping part of the laminae), sigma = 1.8 uC/m^2 (low end of
published polymer/leaf pairs), d0 = 50 um (100 um PTFE-like film, eps_r ~ 2), R = 10 MOhm (a 10x
probe on the scope input). S sigma = 0.9 nC (Q_sc(5 mm) = 0.89 nC); a 0.2 m/s approach
(5 Hz, 5 mm flapping) gives ~2 uA, ~20 V peaks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from leaf_common.errors import CommonError

EPS0 = 8.8541878128e-12  # vacuum permittivity [F/m] (CODATA 2018)

try:  # numba makes the recursion ~100x faster; the pure-Python loop is the same arithmetic
    from numba import njit
except ImportError:  # pragma: no cover - numba is pinned in requirements.txt

    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]


@dataclass(frozen=True)
class TengParams:
    area_m2: float = 5e-4
    sigma_c_m2: float = 1.8e-6
    d0_m: float = 50e-6
    load_ohm: float = 10e6

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("area_m2", 1e-8, 1.0),
            ("sigma_c_m2", 1e-9, 1e-2),
            ("d0_m", 1e-8, 1e-2),
            ("load_ohm", 1.0, 1e15),
        ):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise CommonError(f"TENG {name}={v!r} is outside {lo:g}..{hi:g}")

    def q_sc(self, gap_m: np.ndarray | float) -> np.ndarray:
        """Short-circuit transferred charge at gap x [C]."""
        x = np.maximum(np.asarray(gap_m, dtype=float), 0.0)
        return self.area_m2 * self.sigma_c_m2 * x / (self.d0_m + x)


@njit(cache=True, nogil=True)
def _integrate(gap, dt, q0, area, sigma, d0, load, q_out, i_out):  # pragma: no cover - jitted
    q = q0
    for n in range(gap.shape[0]):
        x = gap[n]
        if x < 0.0 or x != x:
            x = 0.0
        qsc = area * sigma * x / (d0 + x)
        b = (d0 + x) / (area * EPS0 * load)
        qn = qsc + (q - qsc) * math.exp(-b * dt)
        i_out[n] = (qn - q) / dt
        q = qn
        q_out[n] = q
    return q


class TengCircuit:
    """Stateful integrator: feed gap samples, get Q, I (= dQ/dt) and V (= I R) per sample."""

    def __init__(self, params: TengParams, dt_s: float, q0: float | None = None) -> None:
        if not 1e-8 <= dt_s <= 1e-2:
            raise CommonError(f"TENG step dt_s={dt_s!r} is outside 1e-8..1e-2 s")
        self.params = params
        self.dt_s = dt_s
        self.q = q0 if q0 is not None else float("nan")

    def step(self, gap_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        gap = np.ascontiguousarray(gap_m, dtype=np.float64)
        if not math.isfinite(self.q):  # start in equilibrium with the first gap
            self.q = float(self.params.q_sc(gap[0])) if gap.size else 0.0
        q = np.empty_like(gap)
        i = np.empty_like(gap)
        p = self.params
        self.q = _integrate(
            gap, self.dt_s, self.q, p.area_m2, p.sigma_c_m2, p.d0_m, p.load_ohm, q, i
        )
        return q, i, i * p.load_ohm


def contact_crossings(t: np.ndarray, gap_m: np.ndarray) -> list[tuple[float, str]]:
    """Times where the gap closes (impact) or opens (separation), linearly interpolated."""
    closed = np.asarray(gap_m) <= 0.0
    out = []
    for n in np.flatnonzero(closed[1:] != closed[:-1]):
        g0, g1 = gap_m[n], gap_m[n + 1]
        frac = 0.0 if g0 == g1 else float(np.clip(g0 / (g0 - g1), 0.0, 1.0))
        out.append(
            (float(t[n] + frac * (t[n + 1] - t[n])), "impact" if closed[n + 1] else "separation")
        )
    return out
