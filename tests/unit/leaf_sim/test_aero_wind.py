"""CN(psi) symmetry and limits; wind laws (Eq. 8, measured series)."""

import math

import numpy as np
import pytest

from leaf_sim.aero import cn_array, helmbold_kp
from leaf_sim.errors import ModelError
from leaf_sim.wind import MODE_GUST, MODE_SERIES, WindSeries, speed_at

PSI = np.radians(np.linspace(-179, 179, 73))


@pytest.mark.parametrize("model", ["sine", "kpkv"])
def test_cn_is_odd_and_symmetric_about_90_deg(model):
    kp = helmbold_kp(0.3)
    a = cn_array(PSI, model, cn90=1.45, kp=kp)
    assert np.allclose(cn_array(-PSI, model, cn90=1.45, kp=kp), -a, atol=1e-12)
    assert np.allclose(cn_array(math.pi - PSI, model, cn90=1.45, kp=kp), a, atol=1e-12)
    assert cn_array([math.pi / 2], model, cn90=1.45, kp=kp)[0] == pytest.approx(1.45, abs=1e-12)


def test_kpkv_small_angle_slope_is_kp_and_blend_is_continuous():
    kp = helmbold_kp(0.3)
    small = 1e-4
    assert cn_array([small], "kpkv", kp=kp)[0] / small == pytest.approx(kp, rel=1e-3)
    # continuity across the blend: the largest step between neighbours shrinks with the grid
    # (a jump would not); unblended, the mismatch at 40 deg is ~0.74
    coarse = np.max(
        np.abs(np.diff(cn_array(np.radians(np.linspace(30, 60, 301)), "kpkv", cn90=1.17, kp=kp)))
    )
    fine = np.max(
        np.abs(np.diff(cn_array(np.radians(np.linspace(30, 60, 3001)), "kpkv", cn90=1.17, kp=kp)))
    )
    assert coarse < 0.05
    assert fine < coarse / 5


def test_helmbold_limits_and_error():
    # Helmbold: Kp -> pi AR / 2 for AR -> 0 (slender-wing theory) and -> 2 pi for AR -> inf
    # (2-D thin aerofoil), 1e-3 relative
    assert helmbold_kp(1e-4) == pytest.approx(math.pi * 1e-4 / 2, rel=1e-3)
    assert helmbold_kp(1e5) == pytest.approx(2 * math.pi, rel=1e-3)
    with pytest.raises(ValueError, match="aspect_ratio"):
        helmbold_kp(0.0)


def test_gust_is_eq8():
    t = np.array([0.0, 0.5, 1.0, 1.5])
    u = speed_at(t, MODE_GUST, 6.0, 0.2, 2.0)
    assert np.allclose(u, 6.0 * (1 + 0.2 * np.sin(2 * np.pi * t / 2.0)), atol=1e-12)


def test_series_interpolates_and_holds_ends():
    s = WindSeries(np.array([0.0, 1.0, 2.0]), np.array([2.0, 4.0, 3.0]))
    u = speed_at([-1.0, 0.5, 1.5, 5.0], MODE_SERIES, 0.0, 0.0, 1.0, s)
    assert np.allclose(u, [2.0, 3.0, 3.5, 3.0])


@pytest.mark.parametrize(
    "t,u,fragment",
    [
        ([0.0, 1.0], [1.0, float("nan")], "not finite"),
        ([0.0, 0.0], [1.0, 1.0], "strictly increasing"),
        ([0.0, 1.0], [1.0, -2.0], "out of range"),
        ([0.0, 1.0], [1.0], "equal length"),
    ],
)
def test_bad_series(t, u, fragment):
    with pytest.raises(ModelError, match=fragment):
        WindSeries(np.array(t), np.array(u))
