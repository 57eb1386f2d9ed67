"""Outcome class of a window, by the model's own criteria (leaf_sim.outcome.classify).

ADAPTER: leaf_sim.outcome is written in parallel. When it is importable it is used for both the
model and the measurement (same criteria on both sides). Until then `fallback_classify` stands in;
it is marked in every result (`source`) so nobody mistakes it for the model's definition.
"""

from __future__ import annotations

import numpy as np

OUTCOMES = ("constant_contact", "multiple_impacts", "separated", "flip")


def fallback_classify(t_s: np.ndarray, gap_m: np.ndarray, phi_artificial_rad: np.ndarray, *,
                      contact_gap_m: float, flip_angle_rad: float) -> str:
    """Stand-in for leaf_sim.outcome.classify: flip if the artificial leaf passes flip_angle;
    multiple_impacts with >= 2 apart->contact transitions; else constant_contact when in contact
    at least half the time, otherwise separated."""
    ok = np.isfinite(gap_m)
    gap = gap_m[ok]
    if not len(gap):
        return ""
    phi = phi_artificial_rad[np.isfinite(phi_artificial_rad)]
    if len(phi) and np.max(phi) >= flip_angle_rad:
        return "flip"
    contact = gap <= contact_gap_m
    n_impacts = int(np.count_nonzero(contact[1:] & ~contact[:-1]))
    if n_impacts >= 2:
        return "multiple_impacts"
    return "constant_contact" if contact.mean() >= 0.5 else "separated"


def classify_window(t_s: np.ndarray, gap_m: np.ndarray, phi_artificial_rad: np.ndarray, *,
                    contact_gap_m: float, flip_angle_rad: float,
                    release_gap_m: float | None = None) -> tuple[str, str]:
    """(outcome name or "" without data, source "leaf_sim" | "fallback" | "none").

    release_gap_m (contact_gap_m + the comparison's hysteresis) is passed to leaf_sim so that
    its impact counting uses the same hysteresis as the comparison's impact rates."""
    ok = np.isfinite(gap_m) & np.isfinite(t_s)
    t, gap = t_s[ok], gap_m[ok]
    phi = phi_artificial_rad[ok]  # NaN where the pose was invalid (both classifiers skip it)
    # leaf_sim wants strictly increasing stamps: drop repeated stamps (duplicated frames)
    keep = np.concatenate([[True], np.diff(t) > 0]) if len(t) else np.zeros(0, bool)
    t, gap, phi = t[keep], gap[keep], phi[keep]
    if len(t) < 2:
        return "", "none"
    try:
        from leaf_sim.outcome import classify  # lazy: written in parallel
    except ImportError:
        return fallback_classify(t, gap, phi, contact_gap_m=contact_gap_m,
                                 flip_angle_rad=flip_angle_rad), "fallback"
    out = classify(t, gap, phi, contact_gap_m=contact_gap_m, flip_angle_rad=flip_angle_rad,
                   release_gap_m=release_gap_m)
    return str(out.name), "leaf_sim"
