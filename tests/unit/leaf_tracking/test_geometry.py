"""Calibration and derived leaf quantities against hand-computed geometry (exact up to float
rounding: tolerance 1e-9)."""

import math

import numpy as np
import pytest

from leaf_tracking.calibration import Calibration
from leaf_tracking.errors import TrackingError
from leaf_tracking.kinematics import LeafKinematics, point_to_polyline

NAMES = (
    "natural_tip",
    "natural_center",
    "natural_base",
    "artificial_tip",
    "artificial_center",
    "artificial_base",
)


def test_scale_origin_axis():
    cal = Calibration(0.5, (100.0, 200.0), math.radians(90))
    # world +x points up the screen (image -y): a point 10 px above the origin is x = 5 mm
    x, y = cal.to_mm(np.array([100.0]), np.array([190.0]))
    assert x[0] == pytest.approx(5.0) and y[0] == pytest.approx(0.0, abs=1e-12)
    # world +y is then image -x
    x, y = cal.to_mm(np.array([90.0]), np.array([200.0]))
    assert x[0] == pytest.approx(0.0, abs=1e-12) and y[0] == pytest.approx(5.0)
    px, py = cal.to_px(*cal.to_mm(np.array([12.3, 400.0]), np.array([45.6, 3.0])))
    assert np.allclose(px, [12.3, 400.0]) and np.allclose(py, [45.6, 3.0])


def test_stick_and_missing_calibration():
    cal = Calibration.from_stick((10.0, 10.0), (40.0, 50.0), 25.0, (0.0, 0.0))
    assert cal.mm_per_px == pytest.approx(0.5)
    x, _ = Calibration().to_mm(np.array([1.0]), np.array([1.0]))
    assert math.isnan(x[0])
    with pytest.raises(TrackingError, match="coincide"):
        Calibration.from_stick((1.0, 1.0), (1.0, 1.0), 10.0)
    with pytest.raises(TrackingError, match="mm_per_px=-1"):
        Calibration(-1.0)


def _frame(pts):
    x = np.array([pts[n][0] for n in NAMES], float)
    y = np.array([pts[n][1] for n in NAMES], float)
    return x, y


def test_leaf_quantities_and_separation():
    cal = Calibration(0.1, (100.0, 300.0), 0.0)  # 0.1 mm/px, O at (100, 300)
    kin = LeafKinematics(NAMES, cal)
    pts = {
        "natural_base": (120, 280),
        "natural_center": (200, 260),
        "natural_tip": (300, 250),
        "artificial_base": (120, 300),
        "artificial_center": (200, 310),
        "artificial_tip": (300, 262),
    }
    x, y = _frame(pts)
    poses, sep, ok = kin.compute(x, y, np.ones(6, bool))
    n = poses["natural"]
    assert n.valid
    assert n.lamina_angle_rad == pytest.approx(math.atan2(30, 180), abs=1e-9)  # y up
    assert n.x_c_m == pytest.approx(100 * 0.1e-3) and n.y_c_m == pytest.approx(40 * 0.1e-3)
    assert n.chord_angle_rad == pytest.approx(math.atan2(40, 100), abs=1e-9)
    assert n.deflection_m == 0.0
    a = poses["artificial"]
    assert a.y_c_m == pytest.approx(-10 * 0.1e-3)
    # artificial tip (300, 262) -> natural segment centre->tip from (200,260) to (300,250)
    d = point_to_polyline((300, 262), [(120, 280), (200, 260), (300, 250)])
    assert ok and sep == pytest.approx(d * 0.1e-3, abs=1e-12)
    assert d == pytest.approx(12.0 * 100 / math.hypot(100, 10), rel=1e-9)
    # next frame: the natural centre 5 px higher -> deflection +0.5 mm
    pts["natural_center"] = (200, 255)
    poses, _, _ = kin.compute(*_frame(pts), np.ones(6, bool))
    assert poses["natural"].deflection_m == pytest.approx(0.5e-3)


def test_invalid_marker_invalidates_its_leaf_and_separation():
    kin = LeafKinematics(NAMES, Calibration(0.1, (0.0, 0.0)))
    valid = np.ones(6, bool)
    valid[NAMES.index("natural_center")] = False
    poses, sep, ok = kin.compute(np.arange(6.0), np.arange(6.0), valid)
    assert not poses["natural"].valid and poses["artificial"].valid and not ok
    assert math.isnan(sep)


def test_without_origin_only_lamina_angle():
    kin = LeafKinematics(NAMES, Calibration(None, None, 0.0))
    x, y = _frame({n: (10.0 * i, 5.0 * i) for i, n in enumerate(NAMES)})
    poses, _, ok = kin.compute(x, y, np.ones(6, bool))
    p = poses["natural"]
    assert p.valid and math.isfinite(p.lamina_angle_rad)
    assert math.isnan(p.chord_angle_rad) and math.isnan(p.y_c_m) and not ok


@pytest.mark.parametrize("cal", [Calibration(0.1, (50.0, 200.0), 0.3), Calibration(0.2, None)])
def test_given_mm_equal_computed_mm(cal):
    """The session passes the markers' mm (computed once per frame): the same poses, to the
    bit, as computing them here; lost markers included."""
    rng = np.random.default_rng(5)
    a, b = LeafKinematics(NAMES, cal), LeafKinematics(NAMES, cal)
    for _ in range(50):
        x, y = rng.uniform(0, 600, 6), rng.uniform(0, 600, 6)
        valid = rng.uniform(0, 1, 6) > 0.2
        pa, sa, oka = a.compute(x, y, valid)
        pb, sb, okb = b.compute(x, y, valid, cal.to_mm(x, y))
        assert oka == okb and (sa == sb or (math.isnan(sa) and math.isnan(sb)))
        for leaf in pa:
            for f in ("lamina_angle_rad", "chord_angle_rad", "x_c_m", "y_c_m", "deflection_m"):
                va, vb = getattr(pa[leaf], f), getattr(pb[leaf], f)
                assert va == vb or (math.isnan(va) and math.isnan(vb)), (leaf, f)
            assert pa[leaf].valid == pb[leaf].valid
