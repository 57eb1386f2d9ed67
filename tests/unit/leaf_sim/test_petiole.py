"""NMSA of the petioles: analytic limits, statics, the independent elastica of model_notes 8."""

import math

import numpy as np
import pytest

from leaf_sim.beam import add_link, build_beam, solve_static
from leaf_sim.errors import ModelError
from leaf_sim.petiole import (
    analyse_petiole,
    artificial_petiole,
    effective_frequency_hz,
    natural_petiole,
)
from leaf_sim.sections import artificial_leaf_layers

G = 9.806
M_A, L_A = 3e-3, 0.050
M_N, L_N = 1.2e-3, 0.065


@pytest.fixture(scope="module")
def art45():
    return analyse_petiole(artificial_petiole(e_pa=4.5e9), M_A, L_A)


# model_notes section 8: independent inextensible elastica (fixed-point, continuous), printed to
# 3 significant digits / 0.1 deg. Tolerances: 0.15 deg on angles, 1.5 % on dtheta/dphi and Kt
# (rounding of the table +- the differences between a 6-element FE model and the continuous
# elastica, which the widths' steps make ~0.1 %).
ELASTICA_A = [  # E, phi_eq, thE_eq, dthE/dphi, Kt, f_eff
    (3.5e9, -30.6, -53.2, 1.69, 1.65e-3, 3.51),
    (4.5e9, -26.9, -46.8, 1.71, 2.15e-3, 3.67),
    (5.0e9, -25.3, -44.1, 1.72, 2.39e-3, 3.75),
]


@pytest.mark.parametrize("e_pa, phi_eq, th_eq, slope, kt, f_eff", ELASTICA_A)
def test_artificial_against_elastica(e_pa, phi_eq, th_eq, slope, kt, f_eff):
    r = analyse_petiole(
        artificial_petiole(e_pa=e_pa), M_A, L_A, load_range=(-1.0, 2.0), n_steps=31
    )
    assert math.degrees(r.phi_eq_rad) == pytest.approx(phi_eq, abs=0.15)
    assert math.degrees(r.theta_e_eq_rad) == pytest.approx(th_eq, abs=0.15)
    assert r.dtheta_e_dphi(r.phi_eq_rad) == pytest.approx(slope, rel=0.015)
    assert r.kt_nm_per_rad == pytest.approx(kt, rel=0.015)
    # f_eff printed to 3 digits -> 1 %
    assert effective_frequency_hz(r, M_A, L_A, G) == pytest.approx(f_eff, rel=0.01)


# notes section 8 natural table (d, lP, Kt); the notes' numbers match the symmetric arc. Kt is
# printed to 2-3 digits: 3 % tolerance.
ELASTICA_N = [
    (3.0e-3, 5e-3, 3.7e-3),
    (3.0e-3, 8e-3, 2.1e-3),
    (3.5e-3, 8e-3, 4.05e-3),
    (3.5e-3, 5e-3, 6.8e-3),
]


@pytest.mark.parametrize("d, lp, kt", ELASTICA_N)
def test_natural_against_elastica(d, lp, kt):
    sym = analyse_petiole(
        natural_petiole(d_m=d, chord_m=lp, orientation="symmetric"),
        M_N,
        L_N,
        load_range=(0.0, 1.0),
        n_steps=5,
    )
    assert sym.kt_nm_per_rad == pytest.approx(kt, rel=0.03)


def test_natural_vertical_to_horizontal_default():
    # notes 8: the orientation changes Kt "within 5 %" (of 3.7e-3 for d = 3 mm, lP = 5 mm);
    # notes 10: this orientation gives 4.6-4.9 Hz for d = 3 mm, lP = 5 mm
    r = analyse_petiole(natural_petiole(), M_N, L_N, load_range=(-0.5, 1.5), n_steps=21)
    assert r.kt_nm_per_rad == pytest.approx(3.7e-3, rel=0.05)
    assert 4.6 <= effective_frequency_hz(r, M_N, L_N, G) <= 4.9
    # the leaf hangs below the chord's start angle and the apex turns down
    assert r.phi_eq_rad < r.phi0_rad and r.theta_e_eq_rad < r.theta_e0_rad


def test_natural_mesh_convergence():
    # the arc is a polygon of straight elements: O(h^2) error; 20 elements (the default) are
    # within 3e-4 of 80 (measured), 1e-3 asserted
    kts = [
        analyse_petiole(
            natural_petiole(n_elements=n), M_N, L_N, load_range=(0.0, 1.0), n_steps=5
        ).kt_nm_per_rad
        for n in (20, 80)
    ]
    assert kts[0] == pytest.approx(kts[1], rel=1e-3)


def test_natural_default_frequency():
    r = analyse_petiole(
        natural_petiole(orientation="symmetric"), M_N, L_N, load_range=(-0.5, 1.5), n_steps=21
    )
    # notes: 4.96 Hz for d = 3 mm, lP = 5 mm (3 digits -> 1 %); notes 10: 4.6-4.9 Hz overall
    assert effective_frequency_hz(r, M_N, L_N, G) == pytest.approx(4.96, rel=0.01)


def test_natural_geometry():
    for orient, phi0, th0 in [("vertical_to_horizontal", 45.0, 0.0), ("symmetric", 0.0, -45.0)]:
        geo = natural_petiole(chord_m=0.005, orientation=orient, n_elements=30)
        assert geo.chord_m == pytest.approx(0.005, rel=1e-12)
        assert math.degrees(geo.phi0_rad) == pytest.approx(phi0, abs=1e-9)
        assert math.degrees(geo.theta_e0_rad) == pytest.approx(th0, abs=1e-12)
        # a quarter circle of chord c has arc length (pi/2) c / sqrt 2 = 1.1107 c; the polygon
        # is shorter by (dtheta)^2/24 = 1.4e-4 with 30 elements
        assert geo.arc_length_m == pytest.approx(math.pi / 2 / math.sqrt(2) * 0.005, rel=2e-4)
        last = geo.node_xy[-1] - geo.node_xy[-2]
        first = geo.node_xy[1] - geo.node_xy[0]
        half = math.pi / 4 / 30  # a chord deviates from the tangent by half its angle
        assert math.atan2(last[1], last[0]) == pytest.approx(geo.theta_e0_rad + half, abs=1e-12)
        assert math.atan2(first[1], first[0]) == pytest.approx(
            geo.theta_e0_rad + math.pi / 2 - half, abs=1e-12
        )


def test_small_load_limit_matches_linear_beam():
    # uniform 4 mm petiole, tiny mass: linear cantilever with tip force F and moment F l:
    # v = F L^3/3EI + F l L^2/2EI, theta = F L^2/2EI + F l L/EI, phi = v/L
    # -> Kt = F l / phi and dtheta/dphi = (L/2 + l)/(L/3 + l/2)
    e, b, t, lp, lever, m = 4.5e9, 4e-3, 2e-4, 0.010, 0.05, 1e-7
    ei = e * b * t**3 / 12
    geo = artificial_petiole(e_pa=e, widths_m=(b,) * 6)
    r = analyse_petiole(geo, m, lever, load_range=(-1.0, 1.0), n_steps=5)
    kt = lever * lp / (lp**3 / (3 * ei) + lever * lp**2 / (2 * ei))
    # linear limit, nonlinearity ~ theta ~ 1e-4; cubic elements exact for nodal loads -> 1e-3
    assert r.kt_nm_per_rad == pytest.approx(kt, rel=1e-3)
    assert r.dtheta_e_dphi(r.phi_eq_rad) == pytest.approx(
        (lp / 2 + lever) / (lp / 3 + lever / 2), rel=1e-3
    )


def test_statics_at_the_base(art45):
    # equilibrium of the whole leaf: base moment = m g x_C, so kappa(0) = -m g x_C / EI_base.
    # x_C from the solved configuration of the same model (P and C nodes)
    geo = artificial_petiole(e_pa=4.5e9)
    beam = build_beam(
        geo.node_xy, [s.ea_n for s in geo.sections], [s.ei_nm2 for s in geo.sections]
    )
    model, c = add_link(beam, 6, L_A, 0.0)
    loads = np.zeros((model.n_nodes, 3))
    loads[c, 1] = -M_A * G
    st = solve_static(model, loads, [1.0]).states[-1]
    ei_base = geo.sections[0].ei_nm2
    # dead load, statically determinate: exact up to the Newton tolerance -> 1e-8
    assert st.curvature_per_m[0, 0] == pytest.approx(
        -M_A * G * st.node_xy[c, 0] / ei_base, rel=1e-8
    )
    # the response reports the same state; apex angle and lever geometry agree with x_C
    p = st.node_xy[6]
    assert math.atan2(p[1], p[0]) == pytest.approx(art45.phi_eq_rad, abs=1e-9)
    assert st.node_xy[c, 0] - p[0] == pytest.approx(
        L_A * math.cos(art45.theta_e_eq_rad), rel=1e-5
    )  # link bends ~1e-6
    assert art45.curvature_at_equilibrium_per_m[0] == pytest.approx(
        st.curvature_per_m[0, 0], rel=1e-8
    )
    assert art45.max_curvature(art45.phi_eq_rad) == pytest.approx(
        np.abs(art45.curvature_at_equilibrium_per_m).max(), rel=1e-12
    )
    s = art45.s_at_equilibrium_m
    assert s[0] == 0.0 and s[-1] == pytest.approx(0.010) and np.all(np.diff(s) >= 0)
    assert s.size == art45.curvature_at_equilibrium_per_m.size == 12


def test_table_interpolants_and_symmetry(art45):
    r = art45
    phi, th = r.phi_table_rad, r.theta_e_table_rad
    assert np.all(np.diff(phi) > 0)
    assert phi[0] < r.phi_eq_rad < r.phi0_rad < phi[-1]
    # a straight horizontal petiole under mirrored loads: theta_E(-phi) = -theta_E(phi)
    assert np.allclose(th + th[::-1], 0.0, atol=1e-9)
    assert np.allclose(r.theta_e(phi), th, atol=1e-12)  # spline interpolates the rows
    mid = 0.5 * (phi[1:] + phi[:-1])
    fd = np.diff(th) / np.diff(phi)
    # secant slope vs spline slope at mid-points: O(h^2) with h ~ 1.4 deg -> 1e-3
    assert np.allclose(r.dtheta_e_dphi(mid), fd, rtol=1e-3)
    # linear extrapolation: value continues with the end slope
    out = phi[-1] + 0.2
    assert r.theta_e(out) == pytest.approx(th[-1] + 0.2 * r.dtheta_e_dphi(phi[-1]), rel=1e-12)
    assert r.dtheta_e_dphi(out) == pytest.approx(r.dtheta_e_dphi(phi[-1]), rel=1e-12)
    assert np.shape(r.theta_e(np.zeros((2, 3)))) == (2, 3)
    # cubic polynomial over the table
    c = r.theta_e_poly
    poly = sum(ck * (phi - r.phi0_rad) ** k for k, ck in enumerate(c))
    assert np.abs(poly - th).max() == pytest.approx(r.fit_max_error_rad, rel=1e-12)
    assert r.fit_max_error_rad < 0.01  # the cubic is good to < 0.6 deg over +-3 g
    assert len(c) == 4
    with pytest.raises(ValueError):
        r.phi_table_rad[0] = 0.0  # frozen


def test_ito_strain():
    geo = artificial_petiole(layers=artificial_leaf_layers(4.5e9))
    r = analyse_petiole(geo, M_A, L_A, load_range=(-1.0, 1.0), n_steps=11)
    z = geo.sections[0].distance_from_neutral_axis_m("ITO")[1]
    # strain = kappa z at the fibre: the ITO's z is the same in every element (equal widths of
    # all layers), so it is max|kappa| z exactly
    assert r.ito_strain(r.phi_eq_rad) == pytest.approx(
        r.max_curvature(r.phi_eq_rad) * z, rel=1e-12
    )
    assert 0.0 < r.ito_strain(r.phi_eq_rad) < 0.022
    pet_only = analyse_petiole(artificial_petiole(), M_A, L_A, load_range=(0.0, 1.0), n_steps=5)
    with pytest.raises(ModelError, match="ITO"):
        pet_only.ito_strain(0.0)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(mass_kg=-1e-3), "mass_kg"),
        (dict(lever_m=0.0), "lever_m"),
        (dict(g=float("nan")), "g"),
        (dict(load_range=(0.5, 3.0)), "load_range"),
        (dict(n_steps=2), "n_steps"),
    ],
)
def test_analyse_bad_input(kwargs, name):
    args = dict(geometry=artificial_petiole(), mass_kg=M_A, lever_m=L_A) | kwargs
    with pytest.raises(ModelError, match=name):
        analyse_petiole(**args)


def test_builders_bad_input():
    with pytest.raises(ModelError, match="orientation"):
        natural_petiole(orientation="sideways")
    with pytest.raises(ModelError, match="n_elements"):
        natural_petiole(n_elements=1)
    with pytest.raises(ModelError, match="d_m"):
        natural_petiole(d_m=-3e-3)
    with pytest.raises(ModelError, match=r"widths_m\[2\]"):
        artificial_petiole(widths_m=(4e-3, 4e-3, 0.0))
    with pytest.raises(ModelError, match="e_pa"):
        artificial_petiole(e_pa=0.0)
    with pytest.raises(ModelError, match="geometry"):
        analyse_petiole("petiole", M_A, L_A)
