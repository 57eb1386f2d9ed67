"""Turbulence (leaf_sim.turbulence): the realised signal has the stated spectrum and std, and the
integrator's wind (numba path) is that signal on top of Eq. 8, reproducibly per seed."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch

from leaf_sim import turbulence
from leaf_sim.errors import ModelError
from leaf_sim.params import load_pair
from leaf_sim.solver import simulate

U, TI, L = 4.0, 0.1, 0.2  # the prototype's wind, 10 % intensity, 0.2 m integral scale


def von_karman(f, sigma, length, u):
    """Textbook longitudinal von Karman spectrum (one-sided), written out independently."""
    return 4 * sigma**2 * length / u / (1 + 70.8 * (f * length / u) ** 2) ** (5 / 6)


def kaimal(f, sigma, length, u):
    return 4 * sigma**2 * length / u / (1 + 6 * f * length / u) ** (5 / 3)


@pytest.fixture(scope="module")
def record():
    fs, t_end = 200.0, 1500.0
    t = np.arange(0.0, t_end, 1 / fs)
    m = turbulence.modes(TI, L, U, spectrum="von_karman", seed=7, cutoff_hz=50.0)
    return fs, m(t), m


def test_std_is_that_of_the_stated_spectrum_over_the_band(record):
    _, u, m = record
    sigma = TI * U
    band, _ = quad(von_karman, turbulence.F_LO_HZ, 50.0, args=(sigma, L, U), limit=200)
    # 1500 s = 7500 integral time scales: a realised std within 3 % of the band's
    assert np.std(u) == pytest.approx(math.sqrt(band), rel=0.03)
    assert m.resolved_fraction == pytest.approx(band / sigma**2, rel=1e-3)
    assert 0.85 < m.resolved_fraction < 0.95  # what a 50 Hz cut leaves out at U = 4, L = 0.2
    assert abs(np.mean(u)) < 0.03 * sigma


@pytest.mark.parametrize("f0,f1", [(0.1, 1.0), (1.0, 10.0), (10.0, 45.0)])
def test_band_powers_follow_the_von_karman_spectrum(record, f0, f1):
    fs, u, _ = record
    f, pxx = welch(u, fs=fs, nperseg=2**15)
    sel = (f >= f0) & (f < f1)
    realised = np.sum(pxx[sel]) * (f[1] - f[0])
    stated, _ = quad(von_karman, f0, f1, args=(TI * U, L, U), limit=200)
    # one decade holds ~14 of the 64 modes; a mode near a band edge may fall either side:
    # +- 15 % (the -5/3 range from 10 to 45 Hz holds ~9 modes)
    assert realised == pytest.approx(stated, rel=0.15), (f0, f1)


def test_kaimal_is_selectable_and_integrates_to_sigma():
    m = turbulence.modes(TI, L, U, spectrum="kaimal", cutoff_hz=1000.0, n_modes=256)
    band, _ = quad(kaimal, turbulence.F_LO_HZ, 1000.0, args=(1.0, L, U), limit=400)
    assert m.resolved_fraction == pytest.approx(band, rel=1e-3)
    assert m.resolved_fraction > 0.97  # the full spectrum's sigma^2, less the tail past 1 kHz


def test_integrator_wind_is_eq8_plus_the_modes_and_seeded():
    over = {
        "wind.speed_mps": U,
        "wind.turbulence_intensity": TI,
        "wind.turbulence_length_scale_m": L,
        "wind.turbulence_seed": 3,
    }
    a = simulate(load_pair(overrides=over), 1.0)
    b = simulate(load_pair(overrides=over), 1.0)
    c = simulate(load_pair(overrides={**over, "wind.turbulence_seed": 4}), 1.0)
    np.testing.assert_array_equal(a.wind_speed_mps, b.wind_speed_mps)
    np.testing.assert_array_equal(a.phi, b.phi)
    assert not np.array_equal(a.wind_speed_mps, c.wind_speed_mps)
    w = load_pair().wind
    m = turbulence.modes(
        TI, L, U, seed=3, cutoff_hz=w.turbulence_cutoff_hz, n_modes=w.turbulence_modes
    )
    eq8 = U * (1 + w.gust_amplitude * np.sin(2 * np.pi * a.t_s / w.gust_period_s))
    np.testing.assert_allclose(a.wind_speed_mps, np.maximum(eq8 + m(a.t_s), 0.0), atol=1e-9)
    assert a.ok and np.std(a.wind_speed_mps - eq8) > 0.2 * TI * U


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"intensity": 1.5}, "intensity"),
        ({"spectrum": "dryden"}, "spectrum"),
        ({"length_scale_m": 0.0}, "length scale"),
    ],
)
def test_bad_turbulence_is_refused(kw, match):
    args = {"intensity": TI, "length_scale_m": L, **kw}
    spectrum = args.pop("spectrum", "von_karman")
    with pytest.raises(ModelError, match=match):
        turbulence.modes(args["intensity"], args["length_scale_m"], U, spectrum=spectrum)


def test_bad_turbulence_in_the_pair_is_refused():
    with pytest.raises(ModelError, match="wind.turbulence_spectrum"):
        load_pair(overrides={"wind.turbulence_spectrum": "dryden"})


def test_turbulence_changes_live_from_the_current_state():
    from leaf_sim.solver import Stepper

    st = Stepper(load_pair(overrides={"wind.speed_mps": U}))
    st.advance_to(0.5)
    y = st.y
    st.set_turbulence(intensity=TI, length_scale_m=L, seed=5)
    assert np.array_equal(st.y, y)  # the state is kept
    a, _ = st.sample_many(np.linspace(0.5, 1.5, 101))
    w = load_pair().wind
    eq8 = U * (1 + w.gust_amplitude * np.sin(2 * np.pi * a["t_s"] / w.gust_period_s))
    assert np.std(a["wind_speed_mps"] - eq8) > 0.2 * TI * U
    st.set_turbulence(intensity=0.0)
    b, _ = st.sample_many(np.linspace(1.5, 2.0, 11))
    eq8 = U * (1 + w.gust_amplitude * np.sin(2 * np.pi * b["t_s"] / w.gust_period_s))
    np.testing.assert_allclose(b["wind_speed_mps"], eq8, atol=1e-12)
    with pytest.raises(ModelError, match="turbulence_spectrum"):
        st.set_turbulence(spectrum="dryden")
