"""Outside the beam tables (after a flip) the model is flagged invalid: state, sweep, events."""

import math

import numpy as np
import pytest

from leaf_sim import validity
from leaf_sim.live import LiveSim
from leaf_sim.params import load_pair
from leaf_sim.solver import simulate
from leaf_sim.sweep import ito_strain_table, run_one


@pytest.fixture(scope="module")
def flip_pair():
    # Fig. 6: mu = kappa = 0.6 flips at 8 m/s; the old code reported phi_A up to 157 deg and an
    # ITO strain of 0.078 as if they were physics
    return load_pair(overrides={"mu": 0.6, "kappa": 0.6, "wind.speed_mps": 8.0})


def test_sweep_row_of_a_flip_is_flagged_and_reports_only_the_valid_part(flip_pair):
    row = run_one(flip_pair, 8.0, 0.6, 0.6, 5.0, ito_strain_table(flip_pair))
    assert row.outcome == "flip" and row.status == "ok"
    assert not row.valid and 0.0 < row.valid_until_s < 5.0
    assert "phi_artificial" in row.invalid_reason and "beam table" in row.invalid_reason
    hi = validity.ranges(flip_pair)[1][1]
    assert row.max_phi_artificial_rad <= hi
    phi_tab, strain_tab = ito_strain_table(flip_pair)
    assert row.max_ito_strain <= float(np.max(strain_tab)) + 1e-12  # never extrapolated


def test_a_run_inside_the_tables_stays_valid():
    pair = load_pair(overrides={"mu": 0.6, "wind.speed_mps": 5.0})
    row = run_one(pair, 5.0, 0.6, 1.0, 5.0)
    assert row.valid and row.invalid_reason == "" and row.valid_until_s == pytest.approx(5.0)
    assert simulate(pair, 2.0).valid_until_s == math.inf


def test_live_states_and_events_after_the_flip_are_invalid(flip_pair):
    live = LiveSim(flip_pair, rate_hz=200.0)
    samples, events = live.due(3.0)
    flags = [s.valid for s in samples]
    assert flags[0] and not flags[-1]
    k = flags.index(False)
    assert all(not f for f in flags[k:])  # sticky: what follows grew out of it
    assert "beam table" in samples[k].invalid_reason
    t_bad = samples[k].t_s
    assert all(not e.valid for e in events if e.t_s >= t_bad)
    assert all(e.valid for e in events if e.t_s < samples[k - 1].t_s)
    live.reset()
    assert live.due(0.1)[0][-1].valid
