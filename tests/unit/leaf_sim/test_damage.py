"""Damage checks against the paper's figures and the notes' inversion of Table 1."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from leaf_sim.damage import (
    breaking_added_mass_kg,
    breaking_shear_force_n,
    damage_report,
    drag_force_n,
    first_moment_above_neutral_axis_m3,
    ito_strain_from_curvature,
    jourawski_shear_stress_pa,
    max_wind_speed_m_s,
    safety_factor,
)
from leaf_sim.errors import ModelError
from leaf_sim.sections import semicircle_geometry


def test_first_moment_against_quadrature():
    d = 3e-3
    r, yg = d / 2, 2 * d / (3 * math.pi)
    # Eq. 6 of the paper as a plain integral over the part beyond the centroidal axis,
    # y = r sin t to remove the square-root singularity
    q = quad(
        lambda t: (r * math.sin(t) - yg) * 2 * r * math.cos(t) * r * math.cos(t),
        math.asin(yg / r),
        math.pi / 2,
        epsabs=0.0,
        epsrel=1e-13,
    )[0]
    assert first_moment_above_neutral_axis_m3(d) == pytest.approx(q, rel=1e-10)
    # the part on the flat side has the same |Q| (first moment about the centroid is zero)
    q_flat = quad(
        lambda y: (yg - y) * 2 * math.sqrt(r * r - y * y), 0.0, yg, epsabs=0.0, epsrel=1e-13
    )[0]
    assert q_flat == pytest.approx(q, rel=1e-10)


@pytest.mark.parametrize("d", [2e-3, 3e-3, 4.6e-3])
def test_jourawski_identity(d):
    v = 1.7
    tau = jourawski_shear_stress_pa(v, d)
    # notes section 1: tau_max = 1.402 V/A = 3.57 V/d^2 (4 and 3 digits)
    assert tau == pytest.approx(1.402 * v / semicircle_geometry(d).area_m2, rel=5e-4)
    assert tau == pytest.approx(3.57 * v / d**2, rel=2e-3)


# notes section 1: m_add for tau_U = 0.74 MPa, g = 9.806, printed to 1 g
TABLE1 = [(2.0e-3, 85), (2.5e-3, 132), (3.0e-3, 190), (3.5e-3, 259), (4.0e-3, 338)]


@pytest.mark.parametrize("d, grams", TABLE1)
def test_breaking_added_mass_table(d, grams):
    assert breaking_added_mass_kg(d) * 1e3 == pytest.approx(grams, abs=0.5)
    # consistency: the breaking force produces exactly tau_U
    assert jourawski_shear_stress_pa(breaking_shear_force_n(d), d) == pytest.approx(
        0.74e6, rel=1e-12
    )


def test_drag_check_of_the_paper():
    f = drag_force_n(10.0, 0.13 * 0.02, 1.2, 1.0)
    assert f == pytest.approx(0.156, rel=1e-9)  # 0.5 * 1.2 * 0.0026 * 100, exact
    assert f / 9.806 * 1e3 == pytest.approx(16.0, abs=0.5)  # "about 16 g"
    assert max_wind_speed_m_s(f, 0.0026) == pytest.approx(10.0, rel=1e-12)


def test_safety_factor_range_of_the_paper():
    # the paper's 111-409 with m_l ~ 1.1-1.4 g (notes 1) and d = 2.7-4.6 mm; d = 3.2 mm and
    # m_l = 1.2 g (notes' default row, m_add ~ 220 g) lies inside
    sf = safety_factor(breaking_added_mass_kg(3.2e-3), 1.2e-3)
    assert 111 <= sf <= 409
    assert breaking_added_mass_kg(3.2e-3) * 1e3 == pytest.approx(220, abs=5)


def test_report_margins_and_capacities():
    d, m_leaf, m_dev, u, s = 3.2e-3, 1.2e-3, 3e-3, 10.0, 0.0026
    rep = damage_report(d, m_leaf, m_dev, u, s, ito_strain=np.array([0.001, -0.0097, 0.005]))
    g = 9.806
    assert rep.passed
    assert rep.ito_strain == pytest.approx(0.0097)
    ito = [c for c in rep.checks if c.name == "ITO strain"][0]
    assert ito.margin == pytest.approx(0.022 / 0.0097, rel=1e-12)
    # the paper: 3 g is "50 to 150 times less than m_add"
    assert 50 <= rep.device_ratio <= 150
    # capacities are consistent with the breaking load: adding the remaining mass, or blowing
    # at the max wind, loads the petiole to exactly tau_U
    full = m_dev * g + rep.drag_force_n + rep.remaining_added_mass_kg * g
    assert jourawski_shear_stress_pa(full, d) == pytest.approx(0.74e6, rel=1e-9)
    at_max = m_dev * g + drag_force_n(rep.max_wind_speed_m_s, s)
    assert at_max == pytest.approx(rep.breaking_force_n, rel=1e-9)
    shear = rep.checks[0]
    assert shear.margin == pytest.approx(0.74e6 / rep.shear_stress_pa, rel=1e-12)
    text = "\n".join(rep.lines())
    assert "PASS petiole shear" in text and "PASS ITO strain" in text


def test_report_flags_failures():
    # a 1 mm petiole (m_add = 21 g) with a 25 g device breaks even without wind, and a 3 %
    # ITO strain cracks the electrode
    rep = damage_report(1e-3, 1.2e-3, 25e-3, 10.0, 0.0026, ito_strain=0.03)
    assert not rep.passed
    assert [c.passed for c in rep.checks] == [False, False]
    assert rep.remaining_added_mass_kg == 0.0 and rep.max_wind_speed_m_s == 0.0
    assert "FAIL ITO strain" in "\n".join(rep.lines())
    # 20 g still hangs on, then drag at 10 m/s is what breaks it: max wind between 0 and 10
    windy = damage_report(1e-3, 1.2e-3, 20e-3, 10.0, 0.0026)
    assert not windy.passed and 0.0 < windy.max_wind_speed_m_s < 10.0
    no_ito = damage_report(3e-3, 1.2e-3, 3e-3, 5.0, 0.0026)
    assert no_ito.ito_strain is None and len(no_ito.checks) == 1


def test_ito_strain_from_curvature():
    # notes 6: kappa_crit = 0.022 / 1e-4 m = 220 1/m
    assert ito_strain_from_curvature(-220.0, 1e-4) == pytest.approx(0.022, rel=1e-12)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: jourawski_shear_stress_pa(-1.0, 3e-3), "shear_force_n"),
        (lambda: jourawski_shear_stress_pa(1.0, 0.0), "d_m"),
        (lambda: breaking_shear_force_n(3e-3, tau_u_pa=float("nan")), "tau_u_pa"),
        (lambda: breaking_added_mass_kg(3e-3, g=0.0), "g"),
        (lambda: safety_factor(0.2, 0.0), "m_leaf_kg"),
        (lambda: safety_factor(-0.2, 1e-3), "m_add_kg"),
        (lambda: drag_force_n(float("nan"), 0.0026), "wind_speed_m_s"),
        (lambda: drag_force_n(10.0, -1.0), "area_m2"),
        (lambda: drag_force_n(10.0, 0.0026, rho_kg_m3=0.0), "rho_kg_m3"),
        (lambda: drag_force_n(10.0, 0.0026, cd=-1.0), "cd"),
        (lambda: max_wind_speed_m_s(-1.0, 0.0026), "capacity_n"),
        (lambda: ito_strain_from_curvature(float("inf"), 1e-4), "curvature_per_m"),
        (lambda: ito_strain_from_curvature(1.0, 0.0), "z_ito_m"),
        (lambda: damage_report(3e-3, -1.0, 3e-3, 5.0, 0.0026), "leaf_mass_kg"),
        (lambda: damage_report(3e-3, 1e-3, -3e-3, 5.0, 0.0026), "device_mass_kg"),
        (lambda: damage_report(3e-3, 1e-3, 3e-3, 5.0, 0.0026, ito_strain=[]), "ito_strain"),
        (
            lambda: damage_report(3e-3, 1e-3, 3e-3, 5.0, 0.0026, ito_strain=float("nan")),
            "ito_strain",
        ),
    ],
)
def test_bad_inputs_name_the_argument(call, name):
    with pytest.raises(ModelError, match=name):
        call()
