"""Synthetic model/measurement series with known answers for the comparison tests."""

from __future__ import annotations

import numpy as np

from leaf_lab.compare.data import CompareData


def leaf_motion(t, f_hz, zeta, amp, y0, phase=0.0):
    wn = 2 * np.pi * f_hz / np.sqrt(1 - zeta**2)
    return y0 + amp * np.exp(-zeta * wn * t) * np.cos(2 * np.pi * f_hz * t + phase)


def fill(
    data: CompareData,
    which: str,
    t,
    *,
    f_a=4.0,
    f_n=5.0,
    zeta_a=0.02,
    zeta_n=0.03,
    impact_hz=6.0,
    gap_amp=3e-3,
    lag=0.0,
    noise=0.0,
    rng=None,
):
    """Add rows to data.model or data.measured: y_c of both leaves (damped cosines), lamina angles
    following y_c, a gap that touches 0 once per 1/impact_hz, and phi_a. `lag` delays the
    signal: value(t) = clean(t - lag)."""
    rng = rng or np.random.default_rng(0)
    ts = t - lag
    yc_a = leaf_motion(ts, f_a, zeta_a, 0.01, -0.02)
    yc_n = leaf_motion(ts, f_n, zeta_n, 0.008, -0.03)
    th_a = np.arcsin(np.clip(yc_a / 0.06, -1, 1))
    th_n = np.arcsin(np.clip(yc_n / 0.07, -1, 1))
    gap = np.maximum(0.0, gap_amp * np.sin(2 * np.pi * impact_hz * ts))
    phi_a = -0.3 + 0.1 * np.sin(2 * np.pi * f_a * ts)
    if noise:
        yc_a = yc_a + rng.normal(0, noise, len(t))
        yc_n = yc_n + rng.normal(0, noise, len(t))
    if which == "model":
        for row in zip(t, th_n, th_a, yc_n, yc_a, gap, phi_a, np.maximum(gap, 0.0)):
            data.model.append(*row)
    else:  # the tracker's separation column (sep_raw) equal to the gap here
        for row in zip(t, th_n, th_a, yc_n, yc_a, gap, phi_a, gap):
            data.measured.append(*row)
