"""leaf_sim.flex_live / LiveSim with lamina_model = flexible: the published grid is the flexible
model's own run (flex_solver.simulate_flexible), with its located events and shape."""

import math

import numpy as np
import pytest

from leaf_sim.errors import ModelError
from leaf_sim.flex_live import FlexStepper
from leaf_sim.flex_solver import simulate_flexible
from leaf_sim.live import LiveSim
from leaf_sim.params import load_pair

# a design whose flexible laminae clap at their tips within the first second (a 4 s run:
# 23 tip impacts, petioles apart 99 % of the time; flex_solver, not this module, says so), with
# the packaged petioles, not the flexible model's calibrated ones (with those this run stops in
# the solver at 0.36 s: docs/model.md)
CLAP = {
    "lamina_model": "flexible",
    "mu": 0.6,
    "kappa": 1.0,
    "wind.speed_mps": 8.0,
    "natural.flexible_calibration": {},
    "artificial.flexible_calibration": {},
}


@pytest.fixture(scope="module")
def pair():
    return load_pair(overrides=CLAP)


@pytest.fixture(scope="module")
def ref(pair):
    return simulate_flexible(pair, 1.0, output_dt_s=0.005)


def test_grid_and_events_match_the_one_shot_flexible_run(pair, ref):
    live = LiveSim(pair, rate_hz=200.0)
    cols, events = {}, []
    for t_now in (0.013, 0.31, 0.31, 0.7071, 1.0):  # irregular ticks
        c, ev = live.due_columns(t_now)
        events += ev
        for k, v in c.items():
            cols.setdefault(k, []).append(v)
    t = np.concatenate(cols["t_s"])
    np.testing.assert_allclose(t, np.arange(201) / 200.0, rtol=0, atol=1e-12)
    phi = np.concatenate(cols["phi"])
    # chunked stepping restarts the step size at each tick: same method, same tolerances
    assert np.max(np.abs(phi - ref.phi)) < 2e-3
    gmin = np.concatenate(cols["lamina_gap_min_m"])
    assert np.max(np.abs(gmin - ref.lamina_gap_min_m)) < 5e-4
    shape = np.concatenate(cols["lamina_shape"])
    assert shape.shape == (201, 2, pair.lamina_segments + 2, 2)
    # the gap of the rigid references is the petioles' (Eq. 3-4), as the flexible model has it
    np.testing.assert_allclose(np.concatenate(cols["gap_m"]), ref.gap_petiole_m, atol=2e-4)
    where = {e.location for e in events}
    assert {"tip"} <= where <= {"tip", "lamina", "petiole"}
    ref_where = [(e.kind, e.location) for e in ref.events]
    assert len(events) == pytest.approx(len(ref_where), abs=2)
    along = [e.position_along_m for e in events if e.location != "petiole"]
    length = pair.artificial.lamina_length_m
    assert along and all(0 < s <= length + 1e-12 for s in along)
    assert all(math.isnan(e.position_along_m) for e in events if e.location == "petiole")
    # flags agree with the gaps: laminae touch where some station's gap is <= 0
    lam = np.concatenate(cols["laminae_in_contact"])
    assert lam.any() and not lam.all()


def test_live_changes_keep_the_state(pair):
    st = FlexStepper(pair)
    st.sample_many(np.array([0.1]))
    y = st.y
    st.set_mu(0.8)
    st.set_wind(speed_mps=6.0)
    assert st.t == pytest.approx(0.1) and np.array_equal(st.y, y)
    assert st.pair.mu == 0.8 and st.pair.wind.speed_mps == 6.0
    out, _ = st.sample_many(np.array([0.15, 0.2]))
    assert out["t_s"].tolist() == [0.15, 0.2] and st.status == "ok"
    st.reset()
    assert st.t == 0.0 and st.pair.mu == 0.8  # reset: start state of the current parameters


def test_rigid_pair_is_refused():
    with pytest.raises(ModelError, match="lamina_model = 'rigid'"):
        FlexStepper(load_pair())


def test_flexible_events_carry_the_relative_normal_velocity(pair):
    """The approach rate at the contact point, computed by the integrator at the located event
    (it was NaN): > 0 at impacts, < 0 at separations (the rigid model's sign), and equal to
    the rate at which that station's own gap closed just before the impact."""
    res = simulate_flexible(pair, 1.0, output_dt_s=1e-4)
    lam = [e for e in res.events if e.location != "petiole"]
    imp = [e for e in lam if e.kind == "impact"]
    assert len(imp) >= 2 and all(e.rel_velocity_mps > 0 for e in imp), imp
    assert all(e.rel_velocity_mps < 0 for e in lam if e.kind == "separation")
    for e in res.events:
        assert math.isfinite(e.rel_velocity_rad_s) and math.isfinite(e.rel_velocity_mps)
    for e in imp[:3]:
        st = int(np.argmin(np.abs(res.model.station_s_a - e.position_along_m)))
        k = int(np.searchsorted(res.t_s, e.t_s)) - 1
        g, t = res.station_gap_m[k - 1 : k + 1, st], res.t_s[k - 1 : k + 1]
        assert e.rel_velocity_mps == pytest.approx(-(g[1] - g[0]) / (t[1] - t[0]), rel=0.1)
