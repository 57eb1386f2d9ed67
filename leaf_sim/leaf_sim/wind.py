"""Wind speed U~(t): constant, the paper's gust (Eq. 8), Eq. 8 plus turbulence, or a measured
time series. The tables ts, us carry the series samples, or the turbulence modes
(leaf_sim.turbulence): ts = omega_k [rad/s], us = [amplitude_k (m/s) ..., phase_k (rad) ...]."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from leaf_sim.errors import ModelError

MODE_CONSTANT = 0
MODE_GUST = 1  # U (1 + a sin(2 pi t / T)), Eq. 8
MODE_SERIES = 2  # linear interpolation of measured samples, held at the ends
MODE_TURBULENT = 3  # Eq. 8 + sum_k a_k cos(omega_k t + phase_k), clipped at 0


@njit(cache=True)
def wind_speed(
    t: float, mode: int, u: float, a: float, period: float, ts: np.ndarray, us: np.ndarray
) -> float:
    if mode == MODE_CONSTANT:
        return u
    if mode == MODE_GUST:
        return u * (1.0 + a * math.sin(2.0 * math.pi * t / period))
    if mode == MODE_TURBULENT:
        v = u * (1.0 + a * math.sin(2.0 * math.pi * t / period))
        n = ts.size
        for k in range(n):
            v += us[k] * math.cos(ts[k] * t + us[n + k])
        return v if v > 0.0 else 0.0  # air does not blow backwards through the tunnel
    return np.interp(t, ts, us)


@dataclass(frozen=True)
class WindSeries:
    """A measured wind record (e.g. from an anemometer topic), SI units."""

    t_s: np.ndarray
    speed_mps: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=float)
        u = np.asarray(self.speed_mps, dtype=float)
        if t.ndim != 1 or t.shape != u.shape or t.size < 1:
            raise ModelError(
                f"wind series: t_s and speed_mps must be 1-D of equal length >= 1, got "
                f"{t.shape} and {u.shape}"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u))):
            bad = int(np.flatnonzero(~(np.isfinite(t) & np.isfinite(u)))[0])
            raise ModelError(f"wind series: sample {bad} is not finite (t={t[bad]}, U={u[bad]})")
        if np.any(np.diff(t) <= 0):
            raise ModelError("wind series: t_s must be strictly increasing")
        if np.any(u < 0) or np.any(u > 60):
            raise ModelError("wind series: speed_mps out of range; allowed 0..60 m/s")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "speed_mps", u)


def speed_at(
    t,
    mode: int,
    u: float,
    a: float,
    period: float,
    series: WindSeries | None = None,
    tables: tuple[np.ndarray, np.ndarray] | None = None,
):
    """Vectorised U~(t) (the same function the integrator uses); tables = (ts, us) as packed
    (assemble.pack) for the turbulent mode."""
    ts = series.t_s if series is not None else np.zeros(1)
    us = series.speed_mps if series is not None else np.zeros(1)
    if tables is not None:
        ts, us = tables
    t = np.atleast_1d(np.asarray(t, dtype=float))
    return np.array([wind_speed(float(x), mode, u, a, period, ts, us) for x in t])
