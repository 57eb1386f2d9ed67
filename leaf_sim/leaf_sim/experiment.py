"""The paper's own wind-tunnel experiment (Fig. 4B/C, Supporting Video 2) run on the flexible
model and measured the way reproduce_paper scores it.

The prototype (mu = kappa = 1) at ~4 m/s: repeated contact-separation of the laminae at about
5-7 Hz while the petioles stay in contact, up to 0.9 nC per contact. run_experiment() runs the
flexible model (leaf_sim.flex_solver) with the pair's own parameters at that point; measure()
derives, from that run only:

* the laminae's impact rate: leaf_sim.outcome.classify on the smallest gap along the laminae
  (the criteria of the Fig. 6 classes: contact <= 0.5 mm, release > 1 mm), after settle_s;
* the share of that time the petioles touch (the flexible model's Eq. 3-4 petiole contact);
* the predicted charge per lamina contact: the one TENG core (leaf_sim.electrical, the rig's
  TENG parameters, leaf_common.teng defaults) driven by the blade-area-weighted gap along the
  laminae, as sim_node publishes it; per lamina/tip impact event Q(t + w) - Q(t - w).

Only the part of the run inside the model's validity (leaf_sim.validity) counts: the beam
tables of the petioles as the flexible model runs them (with the leaf YAMLs'
flexible_calibration applied, model_pair).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from leaf_common.teng import TengParams
from leaf_sim import validity
from leaf_sim.electrical import PredictedTeng
from leaf_sim.outcome import classify
from leaf_sim.params import PairParams

U_MPS, MU, KAPPA = 4.0, 1.0, 1.0  # the tested prototype in the tunnel (paper, Fig. 4B/C)
SETTLE_S = 0.5  # the start transient from the static rest is not part of the statistics
CHARGE_WINDOW_S = 0.01  # sim_node's charge_window_s default (the virtual 6517B's)

_CACHE: dict[tuple[str, float], object] = {}


@dataclass(frozen=True)
class ExperimentFigures:
    duration_s: float  # model time run
    valid_until_s: float  # end of the valid part the figures come from
    invalid_reason: str
    status: str
    lamina_impacts: int
    impact_rate_hz: float
    lamina_contact_fraction: float
    petiole_contact_fraction: float
    charges_c: tuple[float, ...]  # per lamina impact event with a full charge window
    # per the same events: the peak |current| of the contact cycle (from the window before the
    # impact to the window after the laminae's next separation: the separation spike is the
    # larger one, paper Fig. 4C), the TENG's fine step [A]
    peak_currents_a: tuple[float, ...] = ()
    load_ohm: float = math.nan  # the TENG's load: peak voltage = peak current x load

    @property
    def charge_per_contact_c(self) -> float:
        """Median |Q| over the lamina impacts (NaN: none)."""
        return float(np.median(np.abs(self.charges_c))) if self.charges_c else math.nan

    @property
    def peak_current_a(self) -> float:
        """Median over the lamina impacts of each one's peak |current| (NaN: none)."""
        return float(np.median(self.peak_currents_a)) if self.peak_currents_a else math.nan

    @property
    def max_voltage_v(self) -> float:
        """The largest peak |voltage| across the load over the lamina impacts (Fig. 4B's
        voltage "reaching over 20 V"; NaN: none)."""
        return max(self.peak_currents_a) * self.load_ohm if self.peak_currents_a else math.nan


def model_pair(pair: PairParams) -> PairParams:
    """The pair with the leaves as the flexible model simulates them: each leaf's
    flexible_calibration applied (leaf_sim.flex_calibration: its petiole's Kt, beam table and
    laminate film). Validity and the reported EI come from these, not from the YAML's rigid
    values (a stiffer calibrated petiole has a narrower beam table)."""
    from leaf_sim.flex_calibration import calibrated

    g = pair.gravity_mps2
    return dataclasses.replace(
        pair, natural=calibrated(pair.natural, g), artificial=calibrated(pair.artificial, g)
    )


def experiment_pair(pair: PairParams, segments: int | None = None) -> PairParams:
    over = {"wind.speed_mps": U_MPS, "mu": MU, "kappa": KAPPA, "lamina_model": "flexible"}
    if segments is not None:
        over["lamina_segments"] = segments
    return pair.replace(over)


def run_experiment(pair: PairParams, duration_s: float):
    """simulate_flexible at the experiment's point (cached per parameters and duration: the
    tests and the CLI ask for the same run)."""
    from leaf_sim.flex_solver import simulate_flexible

    key = (repr(pair), float(duration_s))
    if key not in _CACHE:
        _CACHE.clear()
        _CACHE[key] = simulate_flexible(pair, duration_s)
    return _CACHE[key]


def measure(
    res, pair: PairParams, teng: TengParams | None = None, settle_s: float = SETTLE_S
) -> ExperimentFigures:
    """res: a flex_solver.FlexResult (or anything with its fields)."""
    t = np.asarray(res.t_s, dtype=float)
    nan = math.nan
    bad, why = validity.first_invalid(res.phi, validity.ranges(model_pair(pair)))
    n = t.size if bad is None else int(bad)
    empty = ExperimentFigures(
        float(t[-1]) if t.size else 0.0, nan, why, res.status, 0, nan, nan, nan, ()
    )
    if n < 2 or t[n - 1] - t[0] <= settle_s:
        return empty
    t_valid = float(t[n - 1])
    oc = classify(t[:n], res.lamina_gap_min_m[:n], res.phi[:n, 1], settle_s=settle_s)
    keep = t[:n] >= t[0] + settle_s
    w = np.gradient(t[:n])[keep]
    pet = float(np.sum(w * np.asarray(res.petioles_in_contact[:n])[keep]) / np.sum(w))
    teng = teng or TengParams()
    model = PredictedTeng(teng, window_s=CHARGE_WINDOW_S, history_s=float(t[-1] - t[0]) + 1.0)
    model.feed(t[:n], res.lamina_gap_mean_m[:n])
    charges, peaks = [], []
    lam = [ev for ev in res.events if ev.location in ("lamina", "tip")]
    for k, ev in enumerate(lam):
        inside = t[0] + settle_s <= ev.t_s and ev.t_s + CHARGE_WINDOW_S <= t_valid
        if ev.kind == "impact" and inside:
            q = model.event(ev.t_s).charge_c
            if math.isfinite(q):
                charges.append(q)
                sep = next((e.t_s for e in lam[k + 1 :] if e.kind == "separation"), t_valid)
                end = min(sep + CHARGE_WINDOW_S, t_valid)
                peaks.append(model.peak_current_a(ev.t_s - CHARGE_WINDOW_S, end))
    return ExperimentFigures(
        float(t[-1]),
        t_valid,
        why,
        res.status,
        oc.n_impacts,
        oc.impact_rate_hz,
        oc.contact_fraction,
        pet,
        tuple(charges),
        tuple(peaks),
        float(teng.load_ohm),
    )
