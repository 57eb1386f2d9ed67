"""Live simulation for the sim node: the model sampled on a fixed publication grid.

Plain Python (no rclpy): the node asks for "everything due up to model time t" and gets the
grid samples (decimated from the solver's dense output) and the contact events in between.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from leaf_sim import validity
from leaf_sim.errors import ModelError
from leaf_sim.flex_live import make_stepper
from leaf_sim.params import PairParams
from leaf_sim.solver import ContactEventData
from leaf_sim.wind import WindSeries


@dataclass(frozen=True)
class Sample:
    """One published state; arrays hold (natural, artificial)."""

    t_s: float
    phi: tuple[float, float]
    phi_dot: tuple[float, float]
    theta_e: tuple[float, float]
    gamma: tuple[float, float]
    y_c: tuple[float, float]
    psi: tuple[float, float]
    wind_moment_nm: tuple[float, float]
    normal_force_n: tuple[float, float]
    gap_m: float
    penetration_rad: float
    contact_force_n: float
    wind_speed_mps: float
    # the laminae's gaps (a flexible model fills them along the laminae; rigid: = gap_m)
    lamina_gap_min_m: float = math.nan
    lamina_gap_mean_m: float = math.nan
    laminae_in_contact: bool = False
    petioles_in_contact: bool = False
    valid: bool = True  # inside the model's validity (leaf_sim.validity); else invalid_reason
    invalid_reason: str = ""
    # flexible: (2, points, 2) base..tip of each lamina in the joint frame [m]; rigid: None
    lamina_shape: np.ndarray | None = None


class LiveSim:
    """A Stepper plus a publication grid of `rate_hz` samples per second of model time."""

    def __init__(self, pair: PairParams, rate_hz: float, wind: WindSeries | None = None) -> None:
        if not (math.isfinite(rate_hz) and 1.0 <= rate_hz <= 10000.0):
            raise ModelError(f"rate_hz = {rate_hz!r}: allowed 1..10000 Hz")
        self.stepper = make_stepper(pair, wind=wind)
        self.flexible = pair.lamina_model == "flexible"
        self.rate_hz = float(rate_hz)
        self._k = -1  # last grid index published
        self._invalid_reason = ""  # sticky until reset: set at the first invalid state
        self._t_valid = -math.inf  # last published grid time still valid
        self._pair_cache = None  # (pair, levers, validity ranges)

    @property
    def t_s(self) -> float:
        return self.stepper.t

    def reset(self) -> None:
        self.stepper.reset()
        self._k = -1
        self._invalid_reason = ""
        self._t_valid = -math.inf

    @property
    def valid(self) -> bool:
        return not self._invalid_reason

    def set_rate(self, rate_hz: float) -> None:
        if not (math.isfinite(rate_hz) and 1.0 <= rate_hz <= 10000.0):
            raise ModelError(f"rate_hz = {rate_hz!r}: allowed 1..10000 Hz")
        t_pub = max(self._k, 0) / self.rate_hz
        self.rate_hz = float(rate_hz)
        self._k = int(math.floor(t_pub * self.rate_hz + 1e-9))

    def due(self, t_model_s: float) -> tuple[list[Sample], list[ContactEventData]]:
        """Samples on the grid in (last published, t_model_s] and the events up to there."""
        cols, events = self.due_columns(t_model_s)
        if not cols:
            return [], events
        out = []
        for i in range(cols["t_s"].size):
            out.append(
                Sample(
                    t_s=float(cols["t_s"][i]),
                    **{k: tuple(map(float, cols[k][i])) for k in PAIR_FIELDS},
                    **{k: float(cols[k][i]) for k in SCALAR_FIELDS},
                    laminae_in_contact=bool(cols["laminae_in_contact"][i]),
                    petioles_in_contact=bool(cols["petioles_in_contact"][i]),
                    valid=bool(cols["valid"][i]),
                    invalid_reason="" if cols["valid"][i] else cols["invalid_reason"],
                    lamina_shape=cols["lamina_shape"][i] if "lamina_shape" in cols else None,
                )
            )
        return out, events

    def _of_pair(self, pair: PairParams):
        """The levers and validity ranges of the stepper's pair, computed again only when the
        pair is another one (a mu or kappa set replaces it: PairParams is frozen)."""
        cached = self._pair_cache
        if cached is None or cached[0] is not pair:
            levers = np.array([pair.natural.lever_m, pair.artificial.lever_m])
            self._pair_cache = cached = (pair, levers, validity.ranges(pair))
        return cached[1], cached[2]

    def due_columns(self, t_model_s: float) -> tuple[dict, list[ContactEventData]]:
        """As due(), as arrays (one row per grid sample; pair fields (N, 2)) without a Python
        object per sample: the offline node publishes ~10^4-10^5 states per second this way.
        invalid_reason (one string) applies to the rows where valid is False."""
        if self.stepper.status != "ok":
            return {}, []
        k_end = int(math.floor(t_model_s * self.rate_hz + 1e-9))
        if k_end <= self._k:
            return {}, []
        times = np.arange(self._k + 1, k_end + 1) / self.rate_hz
        arrays, events = self.stepper.sample_many(times)
        # on a failure only the times reached come back; the node reports the status
        n = arrays["t_s"].size if arrays else 0
        self._k = k_end if self.stepper.status == "ok" else self._k + n
        if n == 0:
            return {}, events
        levers, ranges = self._of_pair(self.stepper.pair)
        gam = arrays["gamma"]
        pen = np.maximum(gam[:, 0] - gam[:, 1], 0.0)  # Eq. 3: A must stay above N
        gap = arrays["gap_m"]
        valid = np.full(n, not self._invalid_reason)
        if not self._invalid_reason:
            bad, why = validity.first_invalid(arrays["phi"], ranges)
            if bad is not None:
                valid[bad:] = False
                self._invalid_reason = f"since t = {arrays['t_s'][bad]:.4f} s: {why}"
                if bad > 0:
                    self._t_valid = float(arrays["t_s"][bad - 1])
            else:
                self._t_valid = float(arrays["t_s"][-1])
        cols = {
            k: arrays[k]
            for k in ("t_s", *PAIR_FIELDS[:-1], "gap_m", "contact_force_n", "wind_speed_mps")
        }
        cols.update(
            # Eq. 2 uses the arm l: the normal force on the lamina is M / l.
            normal_force_n=arrays["wind_moment_nm"] / levers,
            penetration_rad=pen,
            lamina_gap_min_m=gap,
            lamina_gap_mean_m=gap,
            laminae_in_contact=pen > 0.0,
            petioles_in_contact=np.zeros(n, dtype=bool),
            valid=valid,
            invalid_reason=self._invalid_reason,
        )
        if self.flexible:  # gaps along the laminae; pen / gap_m are the petioles' (Eq. 3-4)
            for k in FLEX_FIELDS:
                cols[k] = arrays[k]
        # an event counts only up to the last state known valid (a wrong value is never valid)
        events = [dataclasses.replace(e, valid=e.t_s <= self._t_valid) for e in events]
        return cols, events


PAIR_FIELDS = (
    "phi",
    "phi_dot",
    "theta_e",
    "gamma",
    "y_c",
    "psi",
    "wind_moment_nm",
    "normal_force_n",
)
FLEX_FIELDS = (
    "lamina_gap_min_m",
    "lamina_gap_mean_m",
    "laminae_in_contact",
    "petioles_in_contact",
    "lamina_shape",
)
SCALAR_FIELDS = (
    "gap_m",
    "penetration_rad",
    "contact_force_n",
    "wind_speed_mps",
    "lamina_gap_min_m",
    "lamina_gap_mean_m",
)
