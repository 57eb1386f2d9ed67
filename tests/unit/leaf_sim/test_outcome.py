"""Outcome classes from synthetic gap series with known answers."""

import math

import numpy as np
import pytest

from leaf_sim.errors import ModelError
from leaf_sim.outcome import OUTCOME_COLOURS, OUTCOME_NAMES, classify

T = np.arange(0.0, 10.0, 1e-3)


def test_constant_contact():
    oc = classify(T, np.full(T.size, -1e-5), np.full(T.size, -0.3))
    assert oc.name == "constant_contact"
    assert oc.contact_fraction == pytest.approx(1.0)
    assert oc.n_impacts == 0 and oc.mean_separation_m == 0.0 and not oc.flipped


def test_periodic_impacts_are_counted():
    # gap = 5 mm * max(0, sin(2 pi 2 t)): apart on (0, 0.25) of every 0.5 s cycle, back in
    # contact at 0.25, 0.75, ..., 9.75 s -> 20 impacts in 10 s
    gap = 5e-3 * np.maximum(0.0, np.sin(2 * np.pi * 2.0 * T))
    oc = classify(T, gap, np.zeros(T.size))
    assert oc.name == "multiple_impacts"
    assert oc.n_impacts == 20
    assert oc.impact_rate_hz == pytest.approx(20 / T[-1], rel=1e-9)
    # contact = gap <= 0.5 mm: the clipped half plus sin < 0.1 -> 0.5 + asin(0.1)/pi
    # (sampling at 1 ms: 0.002)
    assert oc.contact_fraction == pytest.approx(0.5 + math.asin(0.1) / math.pi, abs=0.002)
    # mean of 5 mm * max(0, sin): 5 mm / pi
    assert oc.mean_separation_m == pytest.approx(5e-3 / math.pi, rel=0.01)


def test_tracker_noise_does_not_create_impacts():
    rng = np.random.default_rng(0)
    gap = 0.1e-3 * rng.standard_normal(T.size)  # +-0.1 mm noise around contact
    oc = classify(T, gap, None, contact_gap_m=0.5e-3)
    assert oc.n_impacts == 0 and oc.name == "constant_contact"


def test_separated_and_flip_and_nan_samples():
    gap = np.full(T.size, 0.01)
    gap[::7] = np.nan  # lost tracking
    assert classify(T, gap, np.zeros(T.size)).name == "separated"
    phi = np.linspace(-0.2, 1.5, T.size)
    oc = classify(T, gap, phi)
    assert oc.name == "flip" and oc.flipped
    assert oc.max_phi_artificial_rad == pytest.approx(1.5)


def test_one_release_is_not_multiple_impacts():
    gap = np.where(T < 5.0, -1e-5, 0.02)  # contact, then held apart
    oc = classify(T, gap, None)
    assert oc.n_impacts == 0 and oc.name == "separated"


def test_names_and_colours():
    assert set(OUTCOME_NAMES) == set(OUTCOME_COLOURS)
    assert len(set(OUTCOME_COLOURS.values())) == 4


@pytest.mark.parametrize(
    "kwargs,fragment",
    [
        ({"t_s": [0.0], "gap_m": [0.0]}, "length"),
        ({"t_s": [0.0, 0.0, 1.0], "gap_m": [0.0, 0.0, 0.0]}, "increasing"),
        ({"t_s": [0.0, 1.0], "gap_m": [0.0, 0.0], "contact_gap_m": -1.0}, "contact_gap_m"),
        ({"t_s": [0.0, 1.0], "gap_m": [np.nan, np.nan]}, "finite gap"),
    ],
)
def test_bad_input(kwargs, fragment):
    with pytest.raises(ModelError, match=fragment):
        classify(phi_artificial_rad=None, **kwargs)


def _count_impacts_loop(gap, contact_gap, release_gap):
    """The state machine sample by sample (the rule as first written)."""
    in_contact = bool(gap[0] <= contact_gap)
    n = 0
    for g in gap[1:]:
        if in_contact:
            if g > release_gap:
                in_contact = False
        elif g <= contact_gap:
            in_contact = True
            n += 1
    return n


def test_impact_count_equals_the_sample_by_sample_rule():
    from leaf_sim.outcome import _count_impacts

    rng = np.random.default_rng(3)
    for k in range(300):
        n = int(rng.integers(2, 400))
        # noise around the thresholds, runs inside the hysteresis band, NaN (lost tracking)
        gap = rng.choice([0.0, 0.8e-3, 1.2e-3, 2e-3], n) + rng.normal(0, 0.4e-3, n)
        gap[rng.random(n) < 0.05] = np.nan
        if k % 3 == 0:
            gap[0] = 1.2e-3  # the first sample inside the band
        c, r = 1e-3, (1e-3, 1.5e-3)[k % 2]
        assert _count_impacts(gap, c, r) == _count_impacts_loop(gap, c, r), k
