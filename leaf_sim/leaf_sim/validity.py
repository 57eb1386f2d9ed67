"""Where the lumped model is valid: inside the beam (NMSA) tables of both petioles.

theta_E(phi) (and the ITO strain) come from tables over the load range the petiole analysis
covered; outside it they are extrapolated linearly. After a flip that extrapolation runs far
(phi_A up to 206 deg, ITO strain 0.10, "impacts" while the leaf swings over): such states are
not physics. A run is valid up to the first state with a chord angle outside its table and
invalid from then on (sticky: what follows grew out of an unphysical state).
"""

from __future__ import annotations

import math

import numpy as np

from leaf_sim.params import PairParams

NAMES = ("natural", "artificial")
# Allowed linear extrapolation beyond a table: against an NMSA over a 2.7x wider load range
# (lambda -8..8) the extrapolated theta_E is off by <= 0.46 deg (artificial) and <= 0.05 deg
# (natural) within 2 deg of the ends (fit error inside: 0.19 deg); 5 deg would allow 1.3 deg.
# It keeps a heavy device's rest (phi_N 0.2 deg below the natural table at mu = 1.4) valid.
MARGIN_RAD = math.radians(2.0)


def ranges(pair: PairParams) -> tuple[tuple[float, float], tuple[float, float]]:
    """(lo, hi) valid chord-angle range [rad] of the natural and the artificial petiole: the
    beam table's range plus MARGIN_RAD on each side. The flexible model's are those of its
    calibrated petioles (leaf_sim.flex_calibration), whose tables differ (a stiffer petiole
    sags less: the calibrated natural one spans 35-55 deg, the packaged one 19-70 deg)."""
    leaves = (pair.natural, pair.artificial)
    if pair.lamina_model == "flexible":
        from leaf_sim.flex_calibration import calibrated

        leaves = tuple(calibrated(leaf, pair.gravity_mps2) for leaf in leaves)
    return tuple(
        (float(lo) - MARGIN_RAD, float(hi) + MARGIN_RAD)
        for lo, hi in (leaf.theta_e.range_rad for leaf in leaves)
    )


def reason(phi: tuple[float, float] | np.ndarray, rng) -> str:
    """'' if both chord angles lie inside their tables, else why not (one line)."""
    for name, x, (lo, hi) in zip(NAMES, phi, rng):
        if not (math.isfinite(x) and lo <= x <= hi):
            return (
                f"phi_{name} = {math.degrees(x):.1f} deg outside the beam table "
                f"{math.degrees(lo + MARGIN_RAD):.1f}.."
                f"{math.degrees(hi - MARGIN_RAD):.1f} deg "
                f"(+- {math.degrees(MARGIN_RAD):g} deg; extrapolated beyond)"
            )
    return ""


def first_invalid(phi: np.ndarray, rng) -> tuple[int | None, str]:
    """Index of the first row of phi (N, 2) outside the tables (None: all valid) and why."""
    phi = np.asarray(phi, dtype=float)
    bad = np.zeros(phi.shape[0], dtype=bool)
    for j, (lo, hi) in enumerate(rng):
        bad |= ~((phi[:, j] >= lo) & (phi[:, j] <= hi))
    if not bad.any():
        return None, ""
    i = int(np.argmax(bad))
    return i, reason(phi[i], rng)
