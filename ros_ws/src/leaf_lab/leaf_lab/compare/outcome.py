"""Outcome class of a window, by the model's own criteria: leaf_sim.outcome.classify, the one
classifier of the four outcome classes, applied alike to the model and to the measurement."""

from __future__ import annotations

import numpy as np

from leaf_sim.outcome import OUTCOME_NAMES, classify

OUTCOMES = OUTCOME_NAMES


def classify_window(
    t_s: np.ndarray,
    gap_m: np.ndarray,
    phi_artificial_rad: np.ndarray,
    *,
    contact_gap_m: float,
    flip_angle_rad: float,
    release_gap_m: float | None = None,
) -> tuple[str, str]:
    """(outcome name or "" without data, source "leaf_sim" | "none").

    release_gap_m (contact_gap_m + the comparison's hysteresis) is passed to leaf_sim so that
    its impact counting uses the same hysteresis as the comparison's impact rates."""
    ok = np.isfinite(gap_m) & np.isfinite(t_s)
    t, gap = t_s[ok], gap_m[ok]
    phi = phi_artificial_rad[ok]  # NaN where the pose was invalid (the classifier skips it)
    # leaf_sim wants strictly increasing stamps: drop repeated stamps (duplicated frames)
    keep = np.concatenate([[True], np.diff(t) > 0]) if len(t) else np.zeros(0, bool)
    t, gap, phi = t[keep], gap[keep], phi[keep]
    if len(t) < 2:
        return "", "none"
    out = classify(
        t,
        gap,
        phi,
        contact_gap_m=contact_gap_m,
        flip_angle_rad=flip_angle_rad,
        release_gap_m=release_gap_m,
    )
    return str(out.name), "leaf_sim"
