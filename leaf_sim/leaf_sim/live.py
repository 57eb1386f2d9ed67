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
from leaf_sim.params import PairParams
from leaf_sim.solver import ContactEventData, Stepper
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


class LiveSim:
    """A Stepper plus a publication grid of `rate_hz` samples per second of model time."""

    def __init__(self, pair: PairParams, rate_hz: float, wind: WindSeries | None = None) -> None:
        if not (math.isfinite(rate_hz) and 1.0 <= rate_hz <= 10000.0):
            raise ModelError(f"rate_hz = {rate_hz!r}: allowed 1..10000 Hz")
        self.stepper = Stepper(pair, wind=wind)
        self.rate_hz = float(rate_hz)
        self._k = -1  # last grid index published
        self._invalid_reason = ""  # sticky until reset: set at the first invalid state
        self._t_valid = -math.inf  # last published grid time still valid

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
        if self.stepper.status != "ok":
            return [], []
        k_end = int(math.floor(t_model_s * self.rate_hz + 1e-9))
        if k_end <= self._k:
            return [], []
        times = np.arange(self._k + 1, k_end + 1) / self.rate_hz
        arrays, events = self.stepper.sample(times)
        if self.stepper.status != "ok":
            # Keep what was integrated before the failure; the node reports the status.
            ok = times <= self.stepper.t
            times = times[ok]
            arrays = {k: v[: times.size] for k, v in arrays.items()}
        self._k = k_end if self.stepper.status == "ok" else self._k + times.size
        pair = self.stepper.pair
        levers = (pair.natural.lever_m, pair.artificial.lever_m)
        rng = validity.ranges(pair)
        out = []
        for i, t in enumerate(times):
            gam = arrays["gamma"][i]
            pen = max(0.0, float(gam[0] - gam[1]))  # Eq. 3: A must stay above N
            mw = arrays["wind_moment_nm"][i]
            gap = float(arrays["gap_m"][i])
            if not self._invalid_reason:
                why = validity.reason(arrays["phi"][i], rng)
                if why:
                    self._invalid_reason = f"since t = {t:.4f} s: {why}"
                else:
                    self._t_valid = float(t)
            out.append(Sample(
                t_s=float(t),
                phi=tuple(map(float, arrays["phi"][i])),
                phi_dot=tuple(map(float, arrays["phi_dot"][i])),
                theta_e=tuple(map(float, arrays["theta_e"][i])),
                gamma=(float(gam[0]), float(gam[1])),
                y_c=tuple(map(float, arrays["y_c"][i])),
                psi=tuple(map(float, arrays["psi"][i])),
                wind_moment_nm=(float(mw[0]), float(mw[1])),
                # Eq. 2 uses the arm l: the normal force on the lamina is M / l.
                normal_force_n=(float(mw[0]) / levers[0], float(mw[1]) / levers[1]),
                gap_m=gap,
                penetration_rad=pen,
                contact_force_n=float(arrays["contact_force_n"][i]),
                wind_speed_mps=float(arrays["wind_speed_mps"][i]),
                lamina_gap_min_m=gap, lamina_gap_mean_m=gap,
                laminae_in_contact=pen > 0.0, petioles_in_contact=False,
                valid=not self._invalid_reason, invalid_reason=self._invalid_reason,
            ))
        # an event counts only up to the last state known valid (a wrong value is never valid)
        events = [dataclasses.replace(e, valid=e.t_s <= self._t_valid) for e in events]
        return out, events
