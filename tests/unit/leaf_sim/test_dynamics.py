"""Eq. 1 against closed forms: energy without damping, the linear damped oscillator, and the
drop-test frequencies of Fig. 5."""

import dataclasses
import math

import numpy as np
import pytest

from leaf_sim.assemble import effective_leaves, k_eff, leaf_equilibrium
from leaf_sim.identify import natural_frequency_hz, simulate_drop
from leaf_sim.params import ContactParams, PairParams, ThetaE, WindParams, load_pair
from leaf_sim.solver import simulate


def _free_pair(pair: PairParams, **kw) -> PairParams:
    nat, art = effective_leaves(pair)
    return dataclasses.replace(
        pair,
        natural=nat,
        artificial=art,
        start="unloaded",
        wind=WindParams(speed_mps=0.0, gust_amplitude=0.0),
        contact=ContactParams(enabled=False),
        **kw,
    )


def test_energy_is_conserved_without_damping_wind_and_contact():
    base = load_pair()
    pair = _free_pair(base)
    pair = dataclasses.replace(
        pair,
        natural=dataclasses.replace(pair.natural, damping_nms_per_rad=0.0),
        artificial=dataclasses.replace(pair.artificial, damping_nms_per_rad=0.0),
    )
    res = simulate(pair, 5.0, rtol=1e-9, atol=1e-11)
    assert res.ok
    g = pair.gravity_mps2
    for j, leaf in enumerate((pair.natural, pair.artificial)):
        phi, dphi = res.phi[:, j], res.phi_dot[:, j]
        # gravity potential of Eq. 1: V_g(phi) = m g l int_phi0^phi cos thE(s) ds (fine grid)
        grid = np.linspace(phi.min() - 0.01, phi.max() + 0.01, 40001)
        integrand = np.cos(leaf.theta_e(grid))
        cum = np.concatenate(
            [[0.0], np.cumsum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(grid))]
        )
        vg = leaf.mass_kg * g * leaf.lever_m * np.interp(phi, grid, cum)
        energy = (
            0.5 * leaf.jt_kgm2 * dphi**2
            + 0.5 * leaf.kt_nm_per_rad * (phi - leaf.theta_e.phi0_rad) ** 2
            + vg
        )
        kinetic_max = np.max(0.5 * leaf.jt_kgm2 * dphi**2)
        assert kinetic_max > 0
        # rtol 1e-9 per step over ~20 cycles: drift well below 1e-6 of the exchanged energy;
        # the trapezoid potential adds < 1e-9 relative (grid 1e-5 rad)
        assert np.max(np.abs(energy - energy[0])) / kinetic_max < 1e-6


def test_linear_damped_oscillator_matches_closed_form():
    # g = 0 and a linear thetaE: Jt phi'' + R phi' + Kt (phi - phi0) = 0 exactly
    base = load_pair()
    leaf = dataclasses.replace(
        base.artificial,
        theta_e=ThetaE(0.0, (0.0, 1.7, 0.0, 0.0), (-2.0, 2.0)),
        damping_nms_per_rad=3e-5,
        kt_nm_per_rad=2e-3,
    )
    pair = _free_pair(dataclasses.replace(base, artificial=leaf), gravity_mps2=0.0)
    phi_start = 0.3
    phi0_n = pair.natural.theta_e.phi0_rad
    res = simulate(pair, 3.0, y0=np.array([phi0_n, phi_start, 0.0, 0.0]))
    jt, r, k = leaf.jt_kgm2, 3e-5, 2e-3
    wn = math.sqrt(k / jt)
    zeta = r / (2 * math.sqrt(k * jt))
    wd = wn * math.sqrt(1 - zeta**2)
    t = res.t_s
    exact = (
        phi_start
        * np.exp(-zeta * wn * t)
        * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    )
    # default rtol 1e-6 on a 0.3 rad swing over ~19 cycles, dense output between steps:
    # global error of order 1e-6 x cycles; 2e-5 rad bound
    assert np.max(np.abs(res.phi[:, 1] - exact)) < 2e-5
    assert np.allclose(res.phi[:, 0], phi0_n, atol=1e-12)  # unloaded at g = 0: stays put


def _drop_frequency(pair: PairParams, which: int) -> float:
    leaf = effective_leaves(pair)[which]
    t = np.arange(0.0, 3.0, 1 / 900)  # the paper's ~900 fps camera
    return natural_frequency_hz(t, simulate_drop(leaf, t, quantity="y_c"))


def test_drop_frequency_artificial_default_in_paper_range():
    # paper Fig. 5A: model "almost 4 Hz", measured "about 3.5 Hz" -> accept 3.5..4.0 Hz
    f = _drop_frequency(load_pair(), 1)
    assert 3.5 <= f <= 4.0


@pytest.mark.parametrize("e_pa,f_notes", [(3.5e9, 3.51), (5.0e9, 3.75)])
def test_drop_frequency_artificial_vs_notes_table(e_pa, f_notes):
    # notes sect. 8: linearised f_eff 3.51 / 3.75 Hz; the drop is damped (zeta 0.07 lowers f by
    # 0.25 %) and of finite amplitude: 2 % tolerance
    f = _drop_frequency(load_pair(overrides={"artificial.petiole.e_pa": e_pa}), 1)
    assert f == pytest.approx(f_notes, rel=0.02)


def test_drop_frequency_natural_about_5_hz():
    # paper Fig. 5B: ~5 Hz, "very good agreement"; notes sect. 10: 4.6-4.9 Hz for d = 3 mm,
    # lP = 5 mm -> accept 5 Hz +- 10 %
    f = _drop_frequency(load_pair(), 0)
    assert 4.5 <= f <= 5.5


def test_linearised_frequency_agrees_with_drop():
    # small drops are linear: f_drop -> sqrt(K_eff / Jt) sqrt(1 - zeta^2) / 2 pi (0.5 %)
    pair = load_pair()
    leaf = effective_leaves(pair)[1]
    g = pair.gravity_mps2
    phi_eq = leaf_equilibrium(leaf, g)
    t = np.arange(0.0, 3.0, 1 / 2000)
    x = simulate_drop(leaf, t, phi_start_rad=phi_eq + 0.01)
    k = k_eff(leaf, g, phi_eq)
    zeta = leaf.damping_nms_per_rad / (2 * math.sqrt(k * leaf.jt_kgm2))
    f_lin = math.sqrt(k / leaf.jt_kgm2) * math.sqrt(1 - zeta**2) / (2 * math.pi)
    assert natural_frequency_hz(t, x) == pytest.approx(f_lin, rel=0.005)
