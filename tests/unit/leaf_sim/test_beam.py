"""Corotational beam solver against the classical cantilever solutions."""

import math

import numpy as np
import pytest

from leaf_sim.beam import add_link, build_beam, internal_forces, solve_static
from leaf_sim.errors import ModelError

L, EI = 1.0, 1.0
EA = 1e7  # EA L^2 / EI = 1e7: axial stretch ~1e-7 of the bending deflections (inextensible)


def cantilever(n=20):
    xy = np.column_stack([np.linspace(0.0, L, n + 1), np.zeros(n + 1)])
    return build_beam(xy, [EA] * n, [EI] * n)


def tip_load(model, fx=0.0, fy=0.0, m=0.0, node=-1):
    f = np.zeros((model.n_nodes, 3))
    f[node] = (fx, fy, m)
    return f


def test_tangent_is_derivative_of_internal_force():
    model = cantilever(6)
    u = np.random.default_rng(3).normal(scale=0.1, size=3 * model.n_nodes)
    _, k = internal_forces(model, u)
    h = 1e-7
    k_fd = np.empty_like(k)
    for j in range(u.size):
        e = np.zeros_like(u)
        e[j] = h
        k_fd[:, j] = (
            internal_forces(model, u + e, False)[0] - internal_forces(model, u - e, False)[0]
        ) / (2 * h)
    # central differences with h = 1e-7 on O(1e7) entries: error ~1e-6 relative
    assert np.abs(k - k_fd).max() <= 1e-6 * np.abs(k).max()


def test_small_deflection_tip_force():
    model = cantilever()
    p = 1e-4  # P L^2 / EI = 1e-4: geometric nonlinearity ~1e-8 relative
    st = solve_static(model, tip_load(model, fy=-p), [1.0]).states[-1]
    # PL^3/3EI and PL^2/2EI; the brief asks 1 %, cubic elements are exact for nodal loads and
    # the nonlinearity is ~theta^2 ~ 1e-9 (measured 1.1e-9), so 1e-6 is asserted
    assert -st.node_xy[-1, 1] == pytest.approx(p * L**3 / (3 * EI), rel=1e-6)
    assert -st.rotation_rad[-1] == pytest.approx(p * L**2 / (2 * EI), rel=1e-6)
    # element end forces: shear P everywhere, base moment P L
    assert np.allclose(np.abs(st.shear_force_n), p, rtol=1e-6)
    assert abs(st.end_moments_nm[0, 0]) == pytest.approx(p * L, rel=1e-4)


def test_small_tip_moment_uniform_curvature():
    model = cantilever()
    m = 1e-4
    st = solve_static(model, tip_load(model, m=m), [1.0]).states[-1]
    # circular arc of curvature M/EI: exact for the element in the linear limit
    assert np.allclose(st.curvature_per_m, m / EI, rtol=1e-6)
    assert st.rotation_rad[-1] == pytest.approx(m * L / EI, rel=1e-9)
    assert st.node_xy[-1, 1] == pytest.approx(m * L**2 / (2 * EI), rel=1e-4)


@pytest.mark.parametrize("turns", [0.25, 0.5, 1.0])
def test_tip_moment_bends_into_exact_circle(turns):
    model = cantilever(20)
    kappa = 2 * math.pi * turns / L
    res = solve_static(model, tip_load(model, m=kappa * EI), [1.0])
    assert res.converged, res.message
    st = res.states[-1]
    # rotation and curvature are exact for a uniform moment at any size
    assert st.rotation_rad[-1] == pytest.approx(kappa * L, rel=1e-9)
    assert np.allclose(st.curvature_per_m, kappa, rtol=1e-8)
    exact = np.array([math.sin(kappa * L), 1 - math.cos(kappa * L)]) / kappa
    # the nodes lie on a circle of radius h/(2 sin(kappa h/2)) instead of 1/kappa:
    # error (kappa h)^2/24 of the radius, 0.4 % at one full turn with 20 elements (brief: 1 %)
    assert np.linalg.norm(st.node_xy[-1] - exact) <= 0.01 * L
    # sharper: the nodes are exactly a regular polygon of side h, i.e. on the circle of radius
    # R' = h/(2 sin(kappa h/2)) centred at (0, R') (round-off and 1e-7 axial stretch only)
    h = L / 20
    r_poly = h / (2 * math.sin(kappa * h / 2))
    radii = np.linalg.norm(st.node_xy - np.array([0.0, r_poly]), axis=1)
    assert np.abs(radii - r_poly).max() <= 1e-6 * L


def test_circle_error_converges_quadratically():
    errs = []
    kappa = math.pi / L
    for n in (10, 20):
        model = cantilever(n)
        st = solve_static(model, tip_load(model, m=kappa * EI), [1.0]).states[-1]
        errs.append(abs(st.node_xy[-1, 1] - 2.0 / kappa))
    # O(h^2): halving h divides the error by 4 (+-5 % for higher-order terms)
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.05)


# Bisshopp & Drucker 1945, Q. Appl. Math. 3:272, vertical tip deflection / L
BISSHOPP = [(1.0, 0.30172), (2.0, 0.49346), (5.0, 0.71379), (10.0, 0.81061)]


@pytest.mark.parametrize("load, delta", BISSHOPP)
def test_bisshopp_drucker_large_deflection(load, delta):
    model = cantilever(20)
    res = solve_static(model, tip_load(model, fy=-load * EI / L**2), [1.0])
    assert res.converged, res.message
    # brief: within 1 %; 20 elements give <= 4e-4 (measured), so 1e-3 also guards regressions
    assert -res.states[-1].node_xy[-1, 1] / L == pytest.approx(delta, rel=1e-3)


def test_curved_quarter_circle_small_load():
    # clamped with a vertical tangent at O, ending horizontal at P = (R, R); Castigliano:
    # dy = -P R^3 pi/(4EI), dx = +P R^3/(2EI) (the tip swings outward), rotation -P R^2/EI
    r, n, p = 1.0, 40, 1e-5
    t = np.linspace(0.0, math.pi / 2, n + 1)
    xy = np.column_stack([r - r * np.cos(t), r * np.sin(t)])
    model = build_beam(xy, [EA] * n, [EI] * n)
    st = solve_static(model, tip_load(model, fy=-p), [1.0]).states[-1]
    d = st.node_xy[-1] - xy[-1]
    # polygonal axis: O(h^2) with h = pi/80 rad of arc, (pi/80)^2/4 ~ 4e-4 (measured <= 3.1e-4);
    # brief: 1 %, 2e-3 asserted
    assert d[1] == pytest.approx(-p * r**3 * math.pi / (4 * EI), rel=2e-3)
    assert d[0] == pytest.approx(p * r**3 / (2 * EI), rel=2e-3)
    assert st.rotation_rad[-1] == pytest.approx(-p * r**2 / EI, rel=2e-3)


def test_stiff_link_transmits_force_and_moment():
    model, c = add_link(cantilever(), 20, 0.5, 0.0)
    p = 1e-5
    st = solve_static(model, tip_load(model, fy=-p, node=c), [1.0]).states[-1]
    # the beam tip sees P and M = P a: theta = P L^2/2EI + P a L/EI (linear, link ~rigid)
    expected = p * L**2 / (2 * EI) + p * 0.5 * L / EI
    assert -st.rotation_rad[20] == pytest.approx(expected, rel=1e-4)
    assert st.rotation_rad[c] == pytest.approx(st.rotation_rad[20], rel=1e-5)


def test_nonconvergence_is_a_status():
    model = cantilever(20)
    res = solve_static(
        model, tip_load(model, fy=-10.0), [0.5, 1.0], max_iterations=2, min_increment=0.3
    )
    assert not res.converged
    assert "did not converge" in res.message and "lambda" in res.message
    assert len(res.states) < 2


def test_bad_inputs():
    with pytest.raises(ModelError, match="ei_nm2"):
        build_beam([[0, 0], [1, 0]], [1.0], [-1.0])
    with pytest.raises(ModelError, match="zero length"):
        build_beam([[0, 0], [0, 0]], [1.0], [1.0])
    with pytest.raises(ModelError, match="one EA and one EI"):
        build_beam([[0, 0], [1, 0], [2, 0]], [1.0], [1.0])
    with pytest.raises(ModelError, match="fixed node"):
        build_beam([[0, 0], [1, 0]], [1.0], [1.0], fixed_nodes=(5,))
    model = cantilever(2)
    with pytest.raises(ModelError, match="reference_loads"):
        solve_static(model, np.zeros((2, 3)), [1.0])
    with pytest.raises(ModelError, match="load_factors"):
        solve_static(model, np.zeros((3, 3)), [float("nan")])
