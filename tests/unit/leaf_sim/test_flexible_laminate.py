"""leaf_sim.laminate: the lamina's bending stiffness, mass distribution and bar-chain."""

import math

import numpy as np
import pytest

from leaf_sim.errors import ModelError
from leaf_sim.laminate import Blade, Layer, discretise, laminate_ei
from leaf_sim.params import load_pair


def test_single_layer_is_the_rectangle_formula():
    ei, zna = laminate_ei([Layer("PET", 200e-6, 4.0e9, 1390.0)], 0.03)
    assert ei == pytest.approx(4.0e9 * 0.03 * (200e-6) ** 3 / 12, rel=1e-12)
    assert zna == pytest.approx(100e-6, rel=1e-12)


def test_two_equal_layers_are_one_of_double_thickness():
    one = laminate_ei([Layer("a", 2e-4, 3e9, 1.0)], 0.02)[0]
    two = laminate_ei([Layer("a", 1e-4, 3e9, 1.0), Layer("b", 1e-4, 3e9, 1.0)], 0.02)[0]
    assert two == pytest.approx(one, rel=1e-12)


def test_artificial_stack_matches_the_issue_estimate():
    """Issue 16: EI ~ 8.1e-5..1.0e-4 N m^2 for PET 3.5-4.5 GPa (ITO ~ +3 %, silicone ~ +8 %)."""
    art = load_pair().artificial
    from leaf_sim.laminate import blade, lamina_ei

    ei = lamina_ei(art)
    assert 8.1e-5 <= ei <= 1.0e-4
    pet_only = 3.75e9 * 0.03 * (200e-6) ** 3 / 12
    assert 1.05 <= ei / pet_only <= 1.20  # ITO + silicone add 5-20 %
    # first clamped-free mode with the whole 3 g on the blade; the issue's 2.9-3.3 Hz is with
    # the blade's own 2.6 g (notes sect. 6): f scales with 1/sqrt(m)
    f = blade(art).first_mode_hz()
    assert 2.9 <= f * math.sqrt(3.0 / 2.6) <= 3.3


def test_distributed_inertia_of_a_rectangle_is_four_thirds_m_l2():
    b = Blade(0.13, 0.02, 0.0, 1.2e-3, 2.5e-4)
    assert b.centroid_m() == pytest.approx(0.065, rel=1e-12)
    assert b.inertia_about_base() == pytest.approx(4 / 3 * 1.2e-3 * 0.065**2, rel=1e-10)


def test_artificial_blade_centroid_is_the_papers_50_mm():
    b = Blade(0.105, 0.03, 0.010, 3e-3, 1e-4)
    assert b.area_m2 == pytest.approx(3.0e-3, rel=1e-12)  # notes sect. 6: ~3000 mm^2
    assert b.centroid_m() == pytest.approx(0.0500, abs=1e-4)


@pytest.mark.parametrize("n", [2, 3, 5, 8])
def test_chain_conserves_mass_centroid_and_inertia(n):
    b = Blade(0.105, 0.03, 0.010, 3e-3, 1e-4)
    c = discretise(b, n, 0.05)
    x_c = c.start_m + c.com
    assert c.mass.sum() == pytest.approx(3e-3, rel=1e-12)
    assert (c.mass * x_c).sum() / 3e-3 == pytest.approx(b.centroid_m(), rel=1e-12)
    j = (c.inertia + c.mass * x_c**2).sum()
    assert j == pytest.approx(b.inertia_about_base(), rel=1e-12)
    assert c.seg_len.sum() == pytest.approx(0.105, rel=1e-12)
    # midpoint rule: tip deflection under a tip load, PL^3/EI (1/3 - 1/(12 n^2))
    hinge_x = c.start_m[1:]
    defl = np.sum((0.105 - hinge_x) ** 2 / c.k_hinge)
    assert defl == pytest.approx(0.105**3 / 1e-4 * (1 / 3 - 1 / (12 * n * n)), rel=1e-12)


def test_segments_out_of_range_is_one_clear_error():
    b = Blade(0.1, 0.02, 0.0, 1e-3, 1e-4)
    with pytest.raises(ModelError, match="lamina_segments = 1"):
        discretise(b, 1, 0.05)
    with pytest.raises(ModelError, match="lamina_segments"):
        load_pair(overrides={"lamina_segments": 40})
    with pytest.raises(ModelError, match="lamina_model"):
        load_pair(overrides={"lamina_model": "bendy"})


def test_rigid_default_inertia_is_still_eq1_point_mass():
    pair = load_pair()
    for leaf in (pair.natural, pair.artificial):
        assert leaf.inertia_kgm2 is None
        assert leaf.jt_kgm2 == leaf.mass_kg * leaf.lever_m**2


def test_rigid_model_takes_the_distributed_inertia():
    """inertia_kgm2 = J_P scales the drop frequency by sqrt(m l^2 / J_P) (Eq. 1 with Jt = J_P;
    gravity and Kt unchanged). Tolerance 1 %: the drop is large-amplitude, the zero-crossing
    frequency is not exactly the linear one, but the same in both runs up to the scaling."""
    import dataclasses

    from leaf_sim.assemble import effective_leaves
    from leaf_sim.identify import natural_frequency_hz, simulate_drop
    from leaf_sim.laminate import with_distributed_inertia

    pair = load_pair()
    art = effective_leaves(pair)[1]
    dist = with_distributed_inertia(art)
    t = np.arange(0.0, 3.0, 1e-3)
    f_point = natural_frequency_hz(t, simulate_drop(art, t, quantity="phi"))
    f_dist = natural_frequency_hz(
        t,
        simulate_drop(
            dataclasses.replace(dist, damping_nms_per_rad=art.damping_nms_per_rad),
            t,
            quantity="phi",
        ),
    )
    ratio = math.sqrt(art.jt_kgm2 / dist.jt_kgm2)
    assert 0.85 < ratio < 0.87  # issue 16: J_P ~ 1.33 m l^2
    assert f_dist / f_point == pytest.approx(ratio, rel=0.01)


def test_rigid_solver_refuses_a_flexible_pair():
    """lamina_model: flexible must not run the rigid model silently (sim_node, sweep)."""
    from leaf_sim.solver import Stepper, simulate

    pair = load_pair(overrides={"lamina_model": "flexible"})
    with pytest.raises(ModelError, match="lamina_model = 'flexible'"):
        simulate(pair, 0.1)
    with pytest.raises(ModelError, match="simulate_flexible"):
        Stepper(pair)
