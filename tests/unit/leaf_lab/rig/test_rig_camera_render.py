"""Virtual camera renderer: markers where the geometry says (within 0.5 px), calibration."""

import math

import numpy as np
import pytest
import yaml

from leaf_lab.rig.camera_render import (
    DEFAULT_GEOMETRY,
    MARKERS,
    Calibration,
    CameraRenderer,
    LeafGeometry,
    RenderSettings,
    calibration_document,
    leaf_points,
)
from leaf_lab.rig.errors import RigError

CAL = Calibration(mm_per_px=0.25, origin_u_px=64.0, origin_v_px=160.0)
ANGLES = {"natural": (-0.45, -0.52), "artificial": (-0.20, -0.31)}


def centroid(img, u, v, r, bright=True):
    """Intensity centroid of the blob near (u, v): weights above the midpoint leaf..marker."""
    x = img.astype(float) if bright else 255.0 - img.astype(float)
    n = int(r + 3)
    u0, v0 = int(round(u)) - n, int(round(v)) - n
    patch = x[v0 : v0 + 2 * n + 1, u0 : u0 + 2 * n + 1]
    wgt = np.clip(patch - 155.0, 0, None)
    yy, xx = np.mgrid[v0 : v0 + 2 * n + 1, u0 : u0 + 2 * n + 1]
    return (wgt * xx).sum() / wgt.sum(), (wgt * yy).sum() / wgt.sum()


def test_geometry_formulas():
    g = DEFAULT_GEOMETRY["artificial"]
    pts = leaf_points(0.3, -0.2, g)
    assert pts["base"] == pytest.approx((0.010 * math.cos(0.3), 0.010 * math.sin(0.3)))
    assert pts["center"][1] == pytest.approx(0.010 * math.sin(0.3) + 0.050 * math.sin(-0.2))
    assert pts["tip"][0] == pytest.approx(0.010 * math.cos(0.3) + 0.105 * math.cos(-0.2))


def test_calibration_round_trip_and_y_up():
    u, v = CAL.to_px(0.010, 0.005)
    assert (u, v) == pytest.approx((64 + 40, 160 - 20))  # 0.25 mm/px, rows grow downwards
    assert CAL.to_m(u, v) == pytest.approx((0.010, 0.005))


@pytest.mark.parametrize("polarity", ["bright", "dark"])
def test_markers_are_where_the_geometry_says(polarity):
    s = RenderSettings(polarity=polarity, noise_std=2.0, flicker=0.03, seed=1)
    r = CameraRenderer(CAL, s)
    img, hidden = r.render(ANGLES)
    assert img.dtype == np.uint8 and img.shape == (480, 640) and not hidden
    for name, (u, v) in r.markers_px(ANGLES).items():
        cu, cv = centroid(img, u, v, s.marker_radius_px, polarity == "bright")
        # Tolerance 0.5 px (brief); the symmetric anti-aliased disk gives ~0.05 px here.
        assert math.hypot(cu - u, cv - v) < 0.5, (name, cu - u, cv - v)


def test_moving_leaf_moves_its_markers():
    r = CameraRenderer(CAL, RenderSettings(noise_std=0, flicker=0))
    a = r.markers_px(ANGLES)
    b = r.markers_px({"natural": ANGLES["natural"], "artificial": (-0.20, -0.11)})
    assert a["artificial_base"] == b["artificial_base"]
    assert b["artificial_tip"][1] < a["artificial_tip"][1] - 50  # lifted = fewer rows
    assert a["natural_tip"] == b["natural_tip"]


def test_occlusion_hides_markers_and_is_deterministic():
    s = RenderSettings(occlusion_prob=1.0, noise_std=0, flicker=0, seed=7)
    img1, h1 = CameraRenderer(CAL, s).render(ANGLES)
    img2, h2 = CameraRenderer(CAL, s).render(ANGLES)
    assert h1 == h2 and len(h1) == 1 and h1[0] in MARKERS
    assert np.array_equal(img1, img2)
    u, v = CameraRenderer(CAL, s).markers_px(ANGLES)[h1[0]]
    assert img1[int(round(v)), int(round(u))] < 155  # no marker there


def test_calibration_document_is_a_tracker_config():
    """The written YAML loads in leaf_tracking's own config parser with the same calibration."""
    config = pytest.importorskip("leaf_tracking.config")
    r = CameraRenderer(CAL, RenderSettings(polarity="bright", marker_radius_px=5.0))
    doc = calibration_document(CAL, r.s, r.markers_px(ANGLES), fps=200.0)
    cfg = config.config_from_dict(yaml.safe_load(yaml.safe_dump(doc)))
    assert set(cfg.names) == set(MARKERS) and cfg.fps == 200.0
    assert cfg.calibration.mm_per_px == 0.25 and cfg.calibration.origin_px == (64.0, 160.0)
    m = {s.name: s for s in cfg.markers}["artificial_tip"]
    assert (m.x_px, m.y_px) == pytest.approx(r.markers_px(ANGLES)["artificial_tip"], abs=1e-3)
    assert m.polarity == "bright" and m.radius_px == 5.0
    # and the tracker maps the marker pixels back to the world points of the geometry [mm]
    x_mm, y_mm = cfg.calibration.to_mm(m.x_px, m.y_px)
    assert (float(x_mm), float(y_mm)) == pytest.approx(
        tuple(
            1e3 * c
            for c in leaf_points(*ANGLES["artificial"], DEFAULT_GEOMETRY["artificial"])["tip"]
        ),
        abs=1e-3,
    )


def test_bad_settings_are_rejected():
    with pytest.raises(RigError, match="polarity"):
        RenderSettings(polarity="grey")
    with pytest.raises(RigError, match="lever_m"):
        LeafGeometry(0.01, 0.2, 0.1)
    with pytest.raises(RigError, match="mm_per_px"):
        Calibration(0.0, 0, 0)
