"""leaf_sim.live: the publication grid is the solver's dense output, decimated."""

import math

import numpy as np
import pytest

from leaf_sim.errors import ModelError
from leaf_sim.live import LiveSim
from leaf_sim.params import load_pair
from leaf_sim.solver import simulate


@pytest.fixture(scope="module")
def pair():
    return load_pair(overrides={"mu": 0.6, "kappa": 1.0, "wind.speed_mps": 5.0})


def test_grid_samples_match_one_shot_simulation(pair):
    live = LiveSim(pair, rate_hz=500.0)
    got = []
    for t_now in (0.013, 0.5, 0.5, 1.2071, 3.0):  # irregular "now"s as node ticks give them
        samples, _ = live.due(t_now)
        got += samples
    t = np.array([s.t_s for s in got])
    # every grid point exactly once (t = 0 included), in order, up to the last "now"
    np.testing.assert_allclose(t, np.arange(0, 1501) / 500.0, rtol=0, atol=1e-12)
    ref = simulate(pair, 3.0)
    phi_ref = np.column_stack([np.interp(t, ref.t_s, ref.phi[:, j]) for j in range(2)])
    phi = np.array([s.phi for s in got])
    # same integrator, same tolerances; the reference is linearly interpolated on a 1 ms grid
    assert np.max(np.abs(phi - phi_ref)) < 2e-3


def test_events_are_those_of_the_one_shot_run(pair):
    live = LiveSim(pair, rate_hz=200.0)
    events = []
    for k in range(1, 41):
        events += live.due(k * 0.25)[1]
    ref = simulate(pair, 10.0)
    assert len(ref.events) > 2, "precondition: this design has repeated impacts"
    assert [e.kind for e in events] == [e.kind for e in ref.events]
    np.testing.assert_allclose([e.t_s for e in events], [e.t_s for e in ref.events], atol=5e-3)


def test_penetration_is_positive_only_in_contact(pair):
    live = LiveSim(pair, rate_hz=1000.0)
    samples, _ = live.due(4.0)
    for s in samples:
        assert s.penetration_rad >= 0.0
        if s.penetration_rad > 0:
            assert s.gap_m <= 1e-9


def test_rate_change_keeps_the_timeline(pair):
    live = LiveSim(pair, rate_hz=100.0)
    a, _ = live.due(1.0)
    live.set_rate(50.0)
    b, _ = live.due(2.0)
    assert a[-1].t_s == pytest.approx(1.0)
    assert b[0].t_s == pytest.approx(1.02)
    assert len(b) == 50


def test_reset_starts_over(pair):
    live = LiveSim(pair, rate_hz=100.0)
    first, _ = live.due(0.5)
    live.reset()
    again, _ = live.due(0.5)
    assert [s.phi for s in first] == [s.phi for s in again]


@pytest.mark.parametrize("rate", [0.0, -5.0, math.nan, 1e6])
def test_bad_rate_is_refused(pair, rate):
    with pytest.raises(ModelError, match="rate_hz"):
        LiveSim(pair, rate_hz=rate)
