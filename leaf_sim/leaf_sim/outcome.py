"""The paper's four behaviours (Fig. 6), decided from a gap series by written criteria.

Works on a model run or on a measured (tracked) separation series alike:

* contact: gap <= contact_gap_m; a contact ends only when gap > release_gap_m (hysteresis, so
  tracker noise around zero does not count as impacts);
* impact: a transition separated -> contact; n_impacts counts them;
* flip: the artificial leaf's chord angle exceeds flip_angle_rad at any time (default 55 deg:
  with thetaE ~ 1.7 phi the lamina then points past the vertical, i.e. backward);
* class, in this order: "flip" if flipped; "multiple_impacts" if n_impacts >= min_impacts
  (repeated contact and separation); otherwise "constant_contact" if the contact fraction is
  >= 0.5 (joint motion in contact) else "separated".
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from leaf_sim.errors import ModelError

OUTCOME_NAMES = ("constant_contact", "multiple_impacts", "separated", "flip")
# the paper's Fig. 6 colours: dark blue, pink, yellow, light blue
OUTCOME_COLOURS = {
    "constant_contact": "#1f3b8c",
    "multiple_impacts": "#f06eaa",
    "separated": "#f5d033",
    "flip": "#8ecae6",
}
DEFAULT_CONTACT_GAP_M = 0.5e-3
DEFAULT_FLIP_ANGLE_RAD = math.radians(55.0)


@dataclass(frozen=True)
class Outcome:
    name: str
    contact_fraction: float
    n_impacts: int
    impact_rate_hz: float
    mean_separation_m: float
    flipped: bool
    max_phi_artificial_rad: float = float("nan")
    duration_s: float = 0.0

    @property
    def colour(self) -> str:
        return OUTCOME_COLOURS[self.name]

    def as_dict(self) -> dict:
        return asdict(self)


def classify(
    t_s,
    gap_m,
    phi_artificial_rad=None,
    *,
    contact_gap_m: float = DEFAULT_CONTACT_GAP_M,
    flip_angle_rad: float = DEFAULT_FLIP_ANGLE_RAD,
    release_gap_m: float | None = None,
    min_impacts: int = 2,
    settle_s: float = 0.0,
) -> Outcome:
    """Classify a run. gap_m may hold NaN (lost tracking): those samples are skipped.

    phi_artificial_rad may be None for a separation-only measurement (then flipped = False).
    settle_s drops the first seconds (start transient) from all statistics.
    """
    t = np.asarray(t_s, dtype=float).reshape(-1)
    gap = np.asarray(gap_m, dtype=float).reshape(-1)
    if t.size < 2 or gap.shape != t.shape:
        raise ModelError(
            f"classify: t_s and gap_m need equal length >= 2, got {t.shape} and {gap.shape}"
        )
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ModelError("classify: t_s must be finite and strictly increasing")
    if not (math.isfinite(contact_gap_m) and contact_gap_m >= 0):
        raise ModelError(f"classify: contact_gap_m = {contact_gap_m!r}; allowed >= 0 m")
    release = 2.0 * contact_gap_m if release_gap_m is None else float(release_gap_m)
    if not (math.isfinite(release) and release >= contact_gap_m):
        raise ModelError(
            f"classify: release_gap_m = {release_gap_m!r}; allowed >= "
            f"contact_gap_m = {contact_gap_m}"
        )
    if not math.isfinite(flip_angle_rad):
        raise ModelError(f"classify: flip_angle_rad = {flip_angle_rad!r}; must be finite")
    if not (isinstance(min_impacts, int) and min_impacts >= 1):
        raise ModelError(f"classify: min_impacts = {min_impacts!r}; allowed integer >= 1")
    keep = t >= t[0] + settle_s
    if keep.sum() < 2:
        raise ModelError(f"classify: settle_s = {settle_s!r} leaves fewer than 2 samples")
    t, gap = t[keep], gap[keep]
    phi_max = float("nan")
    flipped = False
    if phi_artificial_rad is not None:
        phi = np.asarray(phi_artificial_rad, dtype=float).reshape(-1)
        if phi.shape != keep.shape:
            raise ModelError(
                f"classify: phi_artificial_rad has shape {phi.shape}, expected {keep.shape}"
            )
        phi = phi[keep]
        if np.any(np.isfinite(phi)):
            phi_max = float(np.nanmax(phi))
            flipped = phi_max > flip_angle_rad
    valid = np.isfinite(gap)
    if valid.sum() < 2:
        raise ModelError("classify: fewer than 2 finite gap samples")
    tv, gv = t[valid], gap[valid]
    # sample weights: each sample stands for half the interval to each neighbour
    w = np.gradient(tv)
    duration = float(tv[-1] - tv[0])
    touching = gv <= contact_gap_m
    contact_fraction = float(np.sum(w * touching) / np.sum(w))
    n_impacts = _count_impacts(gv, contact_gap_m, release)
    mean_sep = float(np.sum(w * np.maximum(gv, 0.0)) / np.sum(w))
    if flipped:
        name = "flip"
    elif n_impacts >= min_impacts:
        name = "multiple_impacts"
    elif contact_fraction >= 0.5:
        name = "constant_contact"
    else:
        name = "separated"
    return Outcome(
        name=name,
        contact_fraction=contact_fraction,
        n_impacts=n_impacts,
        impact_rate_hz=n_impacts / duration if duration > 0 else 0.0,
        mean_separation_m=mean_sep,
        flipped=bool(flipped),
        max_phi_artificial_rad=phi_max,
        duration_s=duration,
    )


def _count_impacts(gap: np.ndarray, contact_gap: float, release_gap: float) -> int:
    """Separated -> contact transitions with hysteresis: a sample at or below contact_gap is in
    contact, one above release_gap apart, one in between (or NaN) keeps the state before; the
    first sample starts in contact only if it is at or below contact_gap. The state is carried
    forward from the last sample that decides it (numpy, no Python loop: the live comparison
    classifies two windows of ~2000 samples 20 times a second)."""
    gap = np.asarray(gap, dtype=float)
    if len(gap) < 2:
        return 0
    contact = gap <= contact_gap
    decides = contact | (gap > release_gap)
    last = np.maximum.accumulate(np.where(decides, np.arange(len(gap)), 0))
    state = contact[last]
    return int(np.count_nonzero(state[1:] & ~state[:-1]))
