"""The agreement score's definition (score.py docstring, docs/compare.md) against a hand
computation: every term's value, the weights and the renormalisation over missing terms are
pinned, so swapping two weights or changing a term's form fails here."""

import math
from types import SimpleNamespace

import pytest

from leaf_lab.compare.config import CompareConfig
from leaf_lab.compare.score import agreement_score

CFG = CompareConfig(
    score_angle_scale_rad=0.05, score_yc_scale_m=0.002, score_freq_rel=0.1, score_rate_scale_hz=1.0
)


def window(**over):
    m = dict(
        rms_phi_natural_rad=0.05,
        rms_phi_artificial_rad=0.10,  # terms 1/2, 1/5
        rms_yc_natural_m=0.002,
        rms_yc_artificial_m=0.0,  # terms 1/2, 1
        freq_natural_measured_hz=5.5,
        freq_natural_model_hz=5.0,  # s = 0.5 Hz: 1/2
        freq_artificial_measured_hz=4.0,
        freq_artificial_model_hz=4.0,  # 1
        match_source="electrical",
        impact_rate_electrical_hz=3.0,
        impact_rate_tracked_hz=10.0,
        impact_rate_model_hz=2.0,  # electrical: 1/2
        event_f1=2 / 3,  # P 0.5, R 1
        charge_per_contact_model_c=1.0e-9,
        charge_per_contact_measured_c=1.1e-9,  # 10 % at s 10 %: 1/2
        outcome_model="multiple_impacts",
        outcome_measured="multiple_impacts",
    )  # 1
    m.update(over)
    return SimpleNamespace(**m)


def test_score_by_hand():
    score, terms = agreement_score(window(), CFG)
    hand = {
        "angle": (0.5 + 0.2) / 2,
        "deflection": (0.5 + 1.0) / 2,
        "frequency": (0.5 + 1.0) / 2,
        "impacts": 0.5,
        "events": 2 / 3,
        "charge": 0.5,
        "outcome": 1.0,
    }
    assert terms == pytest.approx(hand, abs=1e-12)
    # weights 0.2 angle, 0.2 deflection, 0.2 frequency, 0.1 impacts, 0.1 events, 0.1 charge,
    # 0.1 outcome
    expected = (
        0.2 * 0.35 + 0.2 * 0.75 + 0.2 * 0.75 + 0.1 * 0.5 + 0.1 * (2 / 3) + 0.1 * 0.5 + 0.1 * 1.0
    )
    assert expected == pytest.approx(0.63666666666666, abs=1e-12)
    assert score == pytest.approx(expected, abs=1e-12)


def test_missing_terms_are_left_out_and_the_weights_renormalised():
    score, terms = agreement_score(
        window(
            freq_natural_measured_hz=math.nan,
            freq_artificial_model_hz=math.nan,
            outcome_measured="",
        ),
        CFG,
    )
    assert math.isnan(terms["frequency"]) and math.isnan(terms["outcome"])
    assert score == pytest.approx(
        (0.2 * 0.35 + 0.2 * 0.75 + 0.1 * 0.5 + 0.1 * (2 / 3) + 0.1 * 0.5)
        / (0.2 + 0.2 + 0.1 + 0.1 + 0.1),
        abs=1e-12,
    )


def test_impacts_follow_the_match_source_and_events_on_one_side_score_zero():
    _, terms = agreement_score(window(match_source="tracked"), CFG)
    assert terms["impacts"] == pytest.approx(1 / (1 + 8.0**2))  # |10 - 2| Hz at s = 1 Hz
    _, terms = agreement_score(window(event_f1=0.0), CFG)  # window.py: events on one side
    assert terms["events"] == 0.0
    _, terms = agreement_score(window(charge_per_contact_measured_c=math.nan), CFG)
    assert math.isnan(terms["charge"])  # no electrical charge (tracked match source)
    _, terms = agreement_score(window(outcome_measured="separated"), CFG)
    assert terms["outcome"] == 0.0


def test_no_data_no_score():
    nan = math.nan
    score, _ = agreement_score(
        window(
            rms_phi_natural_rad=nan,
            rms_phi_artificial_rad=nan,
            rms_yc_natural_m=nan,
            rms_yc_artificial_m=nan,
            freq_natural_measured_hz=nan,
            freq_artificial_measured_hz=nan,
            impact_rate_electrical_hz=nan,
            event_f1=nan,
            charge_per_contact_measured_c=nan,
            outcome_model="",
        ),
        CFG,
    )
    assert math.isnan(score)
