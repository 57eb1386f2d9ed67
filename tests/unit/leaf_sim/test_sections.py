"""Cross-section stiffnesses against closed forms and independent quadrature."""

import math

import pytest
from scipy.integrate import quad

from leaf_sim.errors import ModelError
from leaf_sim.sections import (
    LayerSpec,
    artificial_leaf_layers,
    composite,
    layered,
    rectangle,
    rectangle_part,
    semicircle,
    semicircle_geometry,
)


def test_rectangle_closed_form():
    s = rectangle(4e-3, 2e-4, 4.5e9)
    # EA = E b t, EI = E b t^3/12; tolerance: float round-off only
    assert s.ea_n == pytest.approx(4.5e9 * 4e-3 * 2e-4, rel=1e-12)
    assert s.ei_nm2 == pytest.approx(4.5e9 * 4e-3 * (2e-4) ** 3 / 12.0, rel=1e-12)
    assert s.y_neutral_m == pytest.approx(1e-4, rel=1e-12)


def test_semicircle_against_quadrature():
    d = 3e-3
    r = d / 2
    g = semicircle_geometry(d)

    def width(y):
        return 2.0 * math.sqrt(max(r * r - y * y, 0.0))

    def integral(f):
        # y = r sin t removes the square-root singularity of the width at y = r
        return quad(
            lambda t: f(r * math.sin(t)) * width(r * math.sin(t)) * r * math.cos(t),
            0.0,
            math.pi / 2,
            epsabs=0.0,
            epsrel=1e-13,
        )[0]

    area = integral(lambda y: 1.0)
    y_g = integral(lambda y: y) / area
    i_c = integral(lambda y: (y - y_g) ** 2)
    # quadrature of the smooth integrands is accurate to ~1e-12 relative
    assert g.area_m2 == pytest.approx(area, rel=1e-9)
    assert g.y_g_m == pytest.approx(y_g, rel=1e-9)
    assert g.i_centroid_m4 == pytest.approx(i_c, rel=1e-9)
    # textbook value I = (pi/8 - 8/(9 pi)) R^4 = 0.10976 R^4 (5 digits)
    assert g.i_centroid_m4 / r**4 == pytest.approx(0.10976, abs=1e-5)
    assert g.width_at_centroid_m == pytest.approx(width(y_g), rel=1e-12)
    s = semicircle(d, 20e6)
    assert s.ei_nm2 == pytest.approx(20e6 * i_c, rel=1e-9)
    assert s.ea_n == pytest.approx(20e6 * area, rel=1e-9)


def test_two_equal_layers_equal_one_thick_rectangle():
    s = layered(4e-3, [LayerSpec("a", 1e-4, 3e9), LayerSpec("b", 1e-4, 3e9)])
    ref = rectangle(4e-3, 2e-4, 3e9)
    assert s.ei_nm2 == pytest.approx(ref.ei_nm2, rel=1e-12)
    assert s.ea_n == pytest.approx(ref.ea_n, rel=1e-12)
    assert s.distance_from_neutral_axis_m("b") == pytest.approx((5e-5, 1e-4), rel=1e-12)


def test_neutral_axis_minimises_ei():
    # parallel-axis theorem: EI about an axis shifted by e is EI_n + EA e^2, so the neutral axis
    # is where EI is smallest. Evaluate EI about shifted axes directly from the parts.
    s = layered(5e-3, artificial_leaf_layers(4.5e9))

    def ei_about(y):
        return sum(p.e_pa * (p.i_own_m4 + p.area_m2 * (p.y_centroid_m - y) ** 2) for p in s.parts)

    e = 1e-5
    assert ei_about(s.y_neutral_m) == pytest.approx(s.ei_nm2, rel=1e-12)
    assert ei_about(s.y_neutral_m + e) == pytest.approx(s.ei_nm2 + s.ea_n * e * e, rel=1e-12)
    assert ei_about(s.y_neutral_m - e) > s.ei_nm2


def test_artificial_laminate_matches_notes():
    # model_notes section 6 [INFERRED]: silicone adds ~8.6 % to the PET's EI (that is
    # EI_sil / EI_PET; as a share of the total it is 7.9 %) and shifts the neutral axis by
    # < 1 um (PET + silicone only); the notes give 2 digits -> +-0.1 %-pt
    pet_sil = layered(
        4e-3, [LayerSpec("PET", 200e-6, 4.5e9), LayerSpec("silicone", 500e-6, 3.6e6)]
    )
    ratio = pet_sil.ei_share("silicone") / pet_sil.ei_share("PET")
    assert 100 * ratio == pytest.approx(8.6, abs=0.1)
    assert abs(pet_sil.y_neutral_m - 100e-6) < 1e-6
    full = layered(4e-3, artificial_leaf_layers(4.5e9))
    z_c, z_far = full.distance_from_neutral_axis_m("ITO")
    # ITO sits on top of the 200 um PET: ~100 um from its mid-plane; ITO and silicone shift the
    # axis by ~1-2 um (ITO EA is ~1.1 % of PET's)
    assert 98e-6 < z_c < z_far < 101e-6
    assert z_far - z_c == pytest.approx(50e-9, rel=1e-6)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(width_m=-1e-3, thickness_m=2e-4, e_pa=4.5e9), "width_m"),
        (dict(width_m=4e-3, thickness_m=0.0, e_pa=4.5e9), "thickness_m"),
        (dict(width_m=4e-3, thickness_m=2e-4, e_pa=float("nan")), "e_pa"),
    ],
)
def test_rectangle_bad_input(kwargs, name):
    with pytest.raises(ModelError, match=name):
        rectangle(**kwargs)


def test_semicircle_and_composite_bad_input():
    with pytest.raises(ModelError, match="d_m"):
        semicircle(0.0, 20e6)
    with pytest.raises(ModelError, match="e_pa"):
        semicircle(3e-3, -1.0)
    with pytest.raises(ModelError, match="at least one"):
        composite([])
    with pytest.raises(ModelError, match="unique"):
        layered(4e-3, [LayerSpec("a", 1e-4, 3e9), LayerSpec("a", 1e-4, 3e9)])
    with pytest.raises(ModelError, match="LayerSpec"):
        layered(4e-3, [("a", 1e-4, 3e9)])
    s = composite([rectangle_part("PET", 4e-3, 2e-4, 4.5e9)])
    with pytest.raises(ModelError, match="ITO.*PET"):
        s.part("ITO")
