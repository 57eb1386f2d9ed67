"""The agreement score: one number in [0, 1] summarising a window's comparison.

Definition (also in docs/compare.md). Each available term maps an error e to 1 / (1 + (e/s)^2),
which is 1 for e = 0, 0.5 at the term's scale s and tends to 0 for large errors:

  angle       mean over the two leaves of the lamina-angle RMS error, s = score_angle_scale_rad
  deflection  mean over the two leaves of the y_c RMS error, s = score_yc_scale_m
  frequency   mean over the leaves of |f_meas - f_model|, s = score_freq_rel * f_model
  impacts     |measured - model impact rate| (measured = the match source), s = score_rate_scale_hz
  events      F1 = 2PR / (P + R) of the episode matching (0 when one side has events, the other
              none)
  charge      |q_meas - q_model| / q_model of the mean charge per contact, s = score_charge_rel
  outcome     1 if the measured outcome class equals the model's, else 0

score = sum(w_k * term_k) / sum(w_k) over the terms that have data (NaN if none), weights WEIGHTS.

Which window each term covers (compare/window.py compute_window): angle, deflection, frequency
and outcome the window ending at T (header.stamp); impacts, events and charge the window of the
measured side they compare with: with the electrical match source the one ending at T_e =
T - electrical_lag_s (where the electrometer's events are complete; NaN while it is stale, and
the terms are then left out), with the tracked source the one ending at T. The score thereby
combines terms of two windows up to electrical_lag_s apart: each is complete, none is waited for.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from leaf_lab.compare.config import CompareConfig
    from leaf_lab.compare.window import WindowMetrics

WEIGHTS = {
    "angle": 0.2,
    "deflection": 0.2,
    "frequency": 0.2,
    "impacts": 0.1,
    "events": 0.1,
    "charge": 0.1,
    "outcome": 0.1,
}


def _term(err: float, scale: float) -> float:
    return 1.0 / (1.0 + (err / scale) ** 2)


def _mean(xs: list[float]) -> float:
    xs = [x for x in xs if math.isfinite(x)]
    return sum(xs) / len(xs) if xs else math.nan


def agreement_score(m: WindowMetrics, cfg: CompareConfig) -> tuple[float, dict[str, float]]:
    """(score, terms) of one window, as defined in the module docstring."""
    terms: dict[str, float] = {}
    terms["angle"] = _mean(
        [
            _term(e, cfg.score_angle_scale_rad)
            for e in (m.rms_phi_natural_rad, m.rms_phi_artificial_rad)
        ]
    )
    terms["deflection"] = _mean(
        [_term(e, cfg.score_yc_scale_m) for e in (m.rms_yc_natural_m, m.rms_yc_artificial_m)]
    )
    freq = []
    for fm, fo in (
        (m.freq_natural_measured_hz, m.freq_natural_model_hz),
        (m.freq_artificial_measured_hz, m.freq_artificial_model_hz),
    ):
        if math.isfinite(fm) and math.isfinite(fo) and fo > 0:
            freq.append(_term(fm - fo, cfg.score_freq_rel * fo))
    terms["frequency"] = _mean(freq)
    measured_rate = (
        m.impact_rate_electrical_hz if m.match_source == "electrical" else m.impact_rate_tracked_hz
    )
    terms["impacts"] = (
        _term(measured_rate - m.impact_rate_model_hz, cfg.score_rate_scale_hz)
        if math.isfinite(measured_rate) and math.isfinite(m.impact_rate_model_hz)
        else math.nan
    )
    terms["events"] = m.event_f1  # NaN without events on either side (see window.py)
    qm, qs = m.charge_per_contact_model_c, m.charge_per_contact_measured_c
    terms["charge"] = (
        _term((qs - qm) / qm, cfg.score_charge_rel)
        if math.isfinite(qm) and math.isfinite(qs) and qm > 0
        else math.nan
    )
    if m.outcome_model and m.outcome_measured:
        terms["outcome"] = 1.0 if m.outcome_model == m.outcome_measured else 0.0
    else:
        terms["outcome"] = math.nan
    num = sum(WEIGHTS[k] * v for k, v in terms.items() if math.isfinite(v))
    den = sum(WEIGHTS[k] for k, v in terms.items() if math.isfinite(v))
    return (num / den if den else math.nan), terms
