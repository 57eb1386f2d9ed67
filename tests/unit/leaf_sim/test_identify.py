"""Drop-test identification recovers the parameters that generated the data."""

import dataclasses

import numpy as np
import pytest

from leaf_sim.assemble import effective_leaves
from leaf_sim.errors import ModelError
from leaf_sim.identify import fit_drop, log_decrement, petiole_stiffness_model, simulate_drop
from leaf_sim.params import load_pair

T = np.arange(0.0, 3.0, 1 / 900)  # 3 s at the paper's ~900 fps


def _noisy(x, seed):
    rng = np.random.default_rng(seed)
    return x + 0.01 * np.std(x) * rng.standard_normal(x.size)  # 1 % noise


@pytest.mark.parametrize("which,quantity", [(1, "y_c"), (0, "phi")])
def test_recovers_kt_and_r_within_3_percent(which, quantity):
    truth = effective_leaves(load_pair())[which]
    data = _noisy(simulate_drop(truth, T, quantity=quantity), seed=which + 1)
    start = dataclasses.replace(
        truth, kt_nm_per_rad=truth.kt_nm_per_rad * 1.6, damping_nms_per_rad=None
    )
    fit = fit_drop(T, data, start, quantity=quantity)
    assert fit.success
    # issue 3: "recovers Kt and R from model-generated drop data with 1 % noise within 3 %"
    assert fit.kt_nm_per_rad == pytest.approx(truth.kt_nm_per_rad, rel=0.03)
    assert fit.damping_nms_per_rad == pytest.approx(truth.damping_nms_per_rad, rel=0.03)
    # the 1-sigma uncertainties are honest: the true value lies within 4 sigma
    assert abs(fit.kt_nm_per_rad - truth.kt_nm_per_rad) < 4 * fit.kt_std
    assert fit.residual_rms == pytest.approx(0.01 * np.std(data), rel=0.2)


def test_log_decrement_of_a_damped_sine():
    # x = e^{-zeta w t} cos(wd t): delta = 2 pi zeta / sqrt(1 - zeta^2) exactly (1 %)
    zeta, w = 0.05, 2 * np.pi * 4.0
    t = np.arange(0.0, 3.0, 1e-3)
    x = 1.0 + np.exp(-zeta * w * t) * np.cos(w * np.sqrt(1 - zeta**2) * t)
    x = np.append(x, np.ones(2000))  # a settled tail sets the rest level
    t = np.arange(x.size) * 1e-3
    delta, z = log_decrement(t, x)
    assert delta == pytest.approx(2 * np.pi * zeta / np.sqrt(1 - zeta**2), rel=0.01)
    assert z == pytest.approx(zeta, rel=0.01)


def test_fit_petiole_modulus():
    pair = load_pair(overrides={"artificial.petiole.e_pa": 4.2e9})
    truth = effective_leaves(pair)[1]
    data = _noisy(simulate_drop(truth, T, quantity="y_c"), seed=7)
    model = petiole_stiffness_model(truth, "e_pa")
    fit = fit_drop(
        T,
        data,
        dataclasses.replace(truth, damping_nms_per_rad=None),
        quantity="y_c",
        stiffness_model=model,
        extra_name="e_pa",
        extra_guess=3.0e9,
    )
    assert fit.extra_value == pytest.approx(4.2e9, rel=0.03)
    assert fit.kt_nm_per_rad == pytest.approx(truth.kt_nm_per_rad, rel=0.03)


def test_fit_natural_diameter_and_tracker_offset():
    # a tracker measures yC from its own origin: 12 mm offset, fitted with d of the petiole
    pair = load_pair(overrides={"natural.petiole.d_m": 3.3e-3})
    truth = effective_leaves(pair)[0]
    data = _noisy(simulate_drop(truth, T, quantity="y_c"), seed=11) + 0.012
    model = petiole_stiffness_model(truth, "d_m")
    fit = fit_drop(
        T,
        data,
        dataclasses.replace(truth, damping_nms_per_rad=None),
        quantity="y_c",
        stiffness_model=model,
        extra_name="d_m",
        extra_guess=3.0e-3,
        fit_offset=True,
    )
    assert fit.extra_value == pytest.approx(3.3e-3, rel=0.03)
    assert fit.offset == pytest.approx(0.012, abs=1e-4)  # 1 % of the ~10 mm swing


def test_bad_records():
    leaf = effective_leaves(load_pair())[1]
    with pytest.raises(ModelError, match="equal length"):
        fit_drop(T, T[:-1], leaf)
    with pytest.raises(ModelError, match="finite"):
        fit_drop(T, np.where(T > 1, np.nan, 0.0), leaf)
    with pytest.raises(ModelError, match="crossings"):
        fit_drop(T, np.linspace(0.0, 1.0, T.size), leaf)
    with pytest.raises(ModelError, match="quantity"):
        fit_drop(T, simulate_drop(leaf, T), leaf, quantity="theta")
