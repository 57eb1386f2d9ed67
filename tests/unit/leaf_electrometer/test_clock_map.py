"""ClockMap on synthetic bounds: a drifting instrument clock seen through a busy host."""

import numpy as np
import pytest

from leaf_electrometer.clock_map import ClockMap


def test_offset_and_drift_from_lower_bounds_under_load():
    rng = np.random.default_rng(5)
    offset, drift = 1234.5678, -90e-6  # host = tau + offset + drift * tau
    cm = ClockMap()
    truth = lambda tau: tau + offset + drift * tau  # noqa: E731
    for _ in range(24):  # anchors at connect: sends late by 0-3 ms
        tau = rng.uniform(0.0, 0.1)
        cm.add(
            tau, truth(tau) - rng.exponential(3e-4) - rng.uniform(0, 3e-3) * (rng.random() < 0.7)
        )
    # drift probes every 10 ms for 120 s: slack of the 2 ms reading grid, a constant 0.1 s
    # visibility lag (virtual instrument on a topic), and busy stretches 5-20 ms late
    taus = np.arange(0.2, 120.0, 0.01)
    busy = (np.sin(taus / 3.0) > 0.4) | (taus > 100.0)  # the end of the run is all busy
    late = (
        rng.exponential(2e-4, taus.size)
        + rng.uniform(0, 2e-3, taus.size)
        + busy * rng.uniform(5e-3, 20e-3, taus.size)
    )
    for tau, d in zip(taus, late):
        cm.add(tau, truth(tau) - 0.1 - d, anchor=False)
    assert cm.drift == pytest.approx(drift, abs=3e-6)
    for tau in (0.05, 30.0, 60.0, 119.0):
        assert abs(cm.host(tau) - truth(tau)) < 0.5e-3


def test_no_drift_is_invented_from_a_short_history():
    cm = ClockMap()
    cm.add(0.0, 100.0)
    for tau in np.arange(0.0, 2.0, 0.01):
        cm.add(tau, 100.0 - np.random.default_rng(int(tau * 100)).uniform(0, 2e-3), anchor=False)
    assert cm.drift == 0.0 and cm.host(1.0) == pytest.approx(101.0)
