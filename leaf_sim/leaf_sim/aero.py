"""Normal-force coefficient CN(psi) of a thin flat plate (Eq. 2 bracket).

Ortiz et al. 2015 found the resultant normal to the plate (CD/CL = tan psi), so
CD sin(psi) + CL cos(psi) = CN(psi) with CL = CN cos(psi), CD = CN sin(psi).
Both models are odd in psi and symmetric about 90 deg: CN(-psi) = -CN(psi),
CN(180 - psi) = CN(psi), valid on the whole circle.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MODEL_SINE = 0  # CN = CN90 sin(psi)
MODEL_KPKV = 1  # CN = Kp sin cos + Kv sin|sin| below alpha_m, blended into CN90 sin above


def helmbold_kp(aspect_ratio: float) -> float:
    """Potential-flow lift slope Kp = 2 pi AR / (2 + sqrt(AR^2 + 4)) (Helmbold)."""
    if not aspect_ratio > 0:
        raise ValueError(f"aspect_ratio = {aspect_ratio!r}; allowed > 0")
    return 2 * math.pi * aspect_ratio / (2 + math.sqrt(aspect_ratio**2 + 4))


@njit(cache=True)
def fold_psi(psi: float) -> float:
    """Map any angle to the equivalent angle of attack in [-pi/2, pi/2] (same CN)."""
    s = math.sin(psi)
    c = math.cos(psi)
    return math.atan2(s, abs(c))


@njit(cache=True)
def cn(psi: float, model: int, cn90: float, kp: float, kv: float, alpha_m: float) -> float:
    """CN(psi) for psi in radians, any range."""
    if model == MODEL_SINE:
        return cn90 * math.sin(psi)
    a = fold_psi(psi)
    s = math.sin(a)
    high = cn90 * s
    low = kp * s * math.cos(a) + kv * s * abs(s)
    # cosine blend over [alpha_m, alpha_m + 10 deg]: C1-smooth, no kink for the stiff solver
    width = math.radians(10.0)
    x = (abs(a) - alpha_m) / width
    if x <= 0.0:
        return low
    if x >= 1.0:
        return high
    w = 0.5 - 0.5 * math.cos(math.pi * x)
    return (1.0 - w) * low + w * high


def cn_array(
    psi,
    model: str = "sine",
    cn90: float = 1.17,
    kp: float = 0.0,
    kv: float = math.pi,
    alpha_m_deg: float = 40.0,
) -> np.ndarray:
    """Vectorised CN for plotting and tests."""
    mid = {"sine": MODEL_SINE, "kpkv": MODEL_KPKV}[model]
    psi = np.atleast_1d(np.asarray(psi, dtype=float))
    am = math.radians(alpha_m_deg)
    return np.array([cn(float(p), mid, cn90, kp, kv, am) for p in psi])
