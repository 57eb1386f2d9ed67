"""simulate() and Stepper: agreement, events, live parameter changes, failure as status."""

import math

import numpy as np
import pytest

from leaf_sim.errors import ModelError
from leaf_sim.params import load_pair
from leaf_sim.solver import Stepper, simulate

IMPACTS = {"wind.speed_mps": 5.0, "mu": 0.6, "kappa": 1.0}  # a multiple-impact point of Fig. 6


def test_result_arrays_have_the_contract_shapes():
    res = simulate(load_pair(), 1.0)
    n = res.t_s.size
    assert res.ok and n == 1001
    for name in ("phi", "phi_dot", "theta_e", "gamma", "y_c", "psi"):
        assert getattr(res, name).shape == (n, 2), name
    for name in ("gap_m", "contact_force_n", "wind_speed_mps"):
        assert getattr(res, name).shape == (n,), name


def test_stepper_in_chunks_matches_simulate():
    pair = load_pair(overrides=IMPACTS)
    ref = simulate(pair, 4.0)
    st = Stepper(pair)
    times = np.arange(0.05, 4.0 + 1e-9, 0.05)
    arrays, _ = st.sample(times)
    idx = np.searchsorted(ref.t_s, times - 1e-9)
    # both are rtol 1e-6 solutions with different step sequences (chunk ends); through impacts
    # the difference stays at the tolerance level: 1e-4 rad
    assert np.max(np.abs(arrays["phi"] - ref.phi[idx])) < 1e-4
    assert st.t == pytest.approx(4.0)


def test_contact_events_alternate_and_sit_at_zero_gap():
    pair = load_pair(overrides=IMPACTS)
    res = simulate(pair, 10.0)
    ev = res.events
    assert len(ev) >= 4
    t = [e.t_s for e in ev]
    assert all(a < b for a, b in zip(t, t[1:]))
    for a, b in zip(ev, ev[1:]):
        assert a.kind != b.kind
    for e in ev:
        # impact: penetration grows (delta' > 0); separation: it shrinks
        assert (e.rel_velocity_rad_s > 0) == (e.kind == "impact")
        assert e.rel_velocity_mps == pytest.approx(
            e.rel_velocity_rad_s * (pair.artificial.lever_m + pair.artificial.petiole_chord_m)
        )
        # gap changes sign at the event: within one output sample (1 ms) of it
        i = np.searchsorted(res.t_s, e.t_s)
        g0, g1 = res.gap_m[i - 1], res.gap_m[i]
        assert (g0 <= 1e-9) != (g1 <= 1e-9) or abs(g1) < 1e-6


def test_contact_has_no_adhesion_and_small_penetration():
    res = simulate(load_pair(overrides={"wind.speed_mps": 4.0}), 5.0)
    assert np.all(res.contact_force_n >= 0.0)
    r_ref = 0.06  # |O C_A| = lP_A + l_A
    # notes sect. 4: kc ~ 1e3 Kt_A keeps the penetration below ~0.1 deg
    assert np.max(-res.gap_m) / r_ref < math.radians(0.1)
    assert np.max(-res.gap_m) > 0  # resting contact does press


def test_live_changes_take_effect_without_restart():
    pair = load_pair(overrides={"wind.speed_mps": 6.0})
    a, b = Stepper(pair), Stepper(pair)
    a.advance_to(1.0)
    b.advance_to(1.0)
    assert np.array_equal(a.y, b.y)
    y_before = b.y
    b.set_kappa(0.6)
    b.set_mu(0.6)
    assert np.array_equal(b.y, y_before) and b.t == 1.0  # state kept
    a.advance_to(3.0)
    b.advance_to(3.0)
    assert b.pair.kappa == 0.6 and b.pair.mu == 0.6
    assert np.max(np.abs(a.y[:2] - b.y[:2])) > 1e-3
    b.set_wind(speed_mps=0.0, gust_amplitude=0.0)
    assert b.state_at()["wind_speed_mps"] == 0.0
    b.reset()
    assert b.t == 0.0 and b.pair.kappa == 0.6  # reset keeps the current parameters


def test_measured_constant_wind_equals_constant_model_wind():
    pair = load_pair(overrides={"wind.speed_mps": 5.0, "wind.gust_amplitude": 0.0})
    ref = simulate(pair, 2.0)
    meas = simulate(pair, 2.0, wind=(np.array([0.0, 10.0]), np.array([5.0, 5.0])))
    assert np.max(np.abs(ref.phi - meas.phi)) < 1e-12
    st = Stepper(pair)
    st.set_measured_wind([0.0, 1.0, 2.0], [5.0, 5.0, 5.0])
    st.advance_to(2.0)
    assert np.max(np.abs(st.y[:2] - ref.phi[-1])) < 1e-9


def test_state_at_inside_last_step_and_errors():
    st = Stepper(load_pair())
    st.advance_to(0.5)
    s = st.state_at(0.5)
    assert set(("phi", "phi_dot", "theta_e", "gap_m", "contact_force_n", "wind_speed_mps")) <= set(
        s
    )
    with pytest.raises(ModelError, match="advance_to"):
        st.state_at(0.1)
    with pytest.raises(ModelError, match=">= t"):
        st.advance_to(0.2)
    with pytest.raises(ModelError, match="mu"):
        st.set_mu(-1.0)


def test_numerical_failure_is_a_status_not_a_crash():
    res = simulate(load_pair(), 1.0, max_steps=10)
    assert res.status == "failed"
    assert "maximum number of steps" in res.message
    assert res.t_s.size >= 1 and res.t_s[-1] < 1.0  # what was computed is kept


def test_bad_arguments():
    pair = load_pair()
    with pytest.raises(ModelError, match="t_end_s"):
        simulate(pair, -1.0)
    with pytest.raises(ModelError, match="y0"):
        simulate(pair, 1.0, y0=[0.0, float("nan"), 0.0, 0.0])
    with pytest.raises(ModelError, match="wind"):
        simulate(pair, 1.0, wind="strong")


def test_fed_wind_samples_drive_the_model():
    pair = load_pair(overrides={"wind.speed_mps": 0.0, "wind.gust_amplitude": 0.0})
    st = Stepper(pair)
    for k in range(11):  # a live anemometer at 10 Hz reading 7 m/s
        st.feed_wind(0.1 * k, 7.0)
    st.advance_to(1.0)
    s = st.state_at()
    assert s["wind_speed_mps"] == pytest.approx(7.0)
    calm = Stepper(pair)
    calm.advance_to(1.0)
    assert abs(st.y[1] - calm.y[1]) > 1e-3  # the wind moved the artificial leaf
    with pytest.raises(ModelError, match="not after the last sample"):
        st.feed_wind(0.5, 7.0)
