"""Virtual camera renderer: markers where the geometry says (within 0.5 px), calibration;
flexible laminae drawn bent with their markers at their arc length (issue 16)."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from leaf_lab.rig.camera_render import (
    DEFAULT_GEOMETRY,
    MARKERS,
    Calibration,
    CameraRenderer,
    LeafGeometry,
    LeafPose,
    RenderSettings,
    calibration_document,
    leaf_points,
    reach_view,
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


# --- flexible laminae (issue 16): the bent shape and the markers on it ---------------------

VIEW = reach_view(DEFAULT_GEOMETRY, 560, 560)  # the virtual camera's default view


def arc_leaf(phi, theta0, curvature, leaf, n_points=21):
    """A lamina bent into a circular arc from P (clamped at theta0, curvature [1/m], + = up):
    (its points P ... tip, the true base/centre/tip at their arc lengths). Written from the
    arc's own formula, not from the renderer's polyline walk."""
    g = DEFAULT_GEOMETRY[leaf]
    p = (g.petiole_chord_m * math.cos(phi), g.petiole_chord_m * math.sin(phi))

    def at(s):
        if curvature == 0:
            return p[0] + s * math.cos(theta0), p[1] + s * math.sin(theta0)
        k = curvature
        return (
            p[0] + (math.sin(theta0 + k * s) - math.sin(theta0)) / k,
            p[1] - (math.cos(theta0 + k * s) - math.cos(theta0)) / k,
        )

    pts = [at(s) for s in np.linspace(0.0, g.lamina_length_m, n_points)]
    truth = {"base": p, "center": at(g.lever_m), "tip": at(g.lamina_length_m)}
    xs, ys = (tuple(c) for c in zip(*pts))
    return LeafPose(phi, theta0, xs, ys), truth


def test_bent_laminae_are_tracked_with_the_markers_on_the_shape():
    """Both laminae bend progressively (artificial tip up to 10 1/m, natural down to -6 1/m:
    the centre markers end 26 and 16 px off the straight lamina); the tracker core, configured
    from the camera's own calibration document, follows every marker within 0.5 px of the arc
    truth (tolerance: the camera's 0.5 px of the rigid case; measured ~0.1 px)."""
    from leaf_tracking import config, tracker  # leaf_lab depends on it: no skip

    r = CameraRenderer(VIEW, RenderSettings(width=560, height=560, seed=3))
    frames, truths = [], []
    for k in range(40):
        f = k / 39
        poses, truth = {}, {}
        for leaf, phi, th, kmax in (
            ("natural", -0.45, -0.52, -6.0),
            ("artificial", -0.20, -0.31, 10.0),
        ):
            poses[leaf], t = arc_leaf(phi, th, kmax * f, leaf)
            truth.update({f"{leaf}_{part}": VIEW.to_px(*xy) for part, xy in t.items()})
        frames.append(r.render(poses)[0])
        truths.append(truth)
        if k == 0:
            doc = calibration_document(VIEW, r.s, r.markers_px(poses), 100.0, 40.0)
    # the test can fail: at the end a rigid lamina would put the centres far from the truth
    rigid = r.markers_px({"natural": (-0.45, -0.52), "artificial": (-0.20, -0.31)})
    for name, off_px in (("artificial_center", 20), ("natural_center", 12)):
        assert math.dist(rigid[name], truths[-1][name]) > off_px
    trk = tracker.MarkerTracker(config.config_from_dict(doc))
    worst = 0.0
    for img, truth in zip(frames, truths):
        res = trk.step(img)
        assert res.valid.all()
        for i, name in enumerate(trk.names):
            worst = max(worst, math.dist((res.x_px[i], res.y_px[i]), truth[name]))
    assert worst < 0.5, f"worst marker error {worst:.3f} px"


def test_markers_sit_at_their_arc_length_on_a_coarse_chain():
    """The model's chain (P, hinges, tip): the centre at arc length l falls on the second
    piece; a chain twice as long (another lamina length than the camera's) keeps the paint's
    fraction l / L_lamina."""
    g = DEFAULT_GEOMETRY["artificial"]  # l = 50 mm, L = 105 mm: pieces of 35 mm
    a = (-0.3, -0.1, 0.25)
    for scale in (1.0, 2.0):
        seg = scale * g.lamina_length_m / 3
        pts = [(0.004, -0.009)]
        for ang in a:
            pts.append((pts[-1][0] + seg * math.cos(ang), pts[-1][1] + seg * math.sin(ang)))
        xs, ys = zip(*pts)
        got = leaf_points(0.1, -0.3, g, xs, ys)
        s_c = scale * g.lever_m - seg  # into the second piece
        want_c = (pts[1][0] + s_c * math.cos(a[1]), pts[1][1] + s_c * math.sin(a[1]))
        assert got["base"] == pytest.approx(pts[0], abs=1e-12)
        assert got["tip"] == pytest.approx(pts[-1], abs=1e-12)
        assert got["center"] == pytest.approx(want_c, abs=1e-12)


def test_a_rigid_leaf_state_renders_as_before():
    """A LeafState with empty lamina arrays takes the rigid path: the very frame (same seed) and
    marker pixels as the (phi, theta_e) angles, the markers where Eq. geometry puts them; and a
    straight two-point 'flexible' lamina along theta_e is the same picture."""
    s = RenderSettings(width=560, height=560, seed=5)
    states = {
        leaf: SimpleNamespace(
            phi_rad=ANGLES[leaf][0], theta_e_rad=ANGLES[leaf][1], lamina_x_m=[], lamina_y_m=[]
        )
        for leaf in ANGLES
    }
    poses = {leaf: LeafPose.of(st, leaf) for leaf, st in states.items()}
    img_a, _ = CameraRenderer(VIEW, s).render(ANGLES)
    img_b, _ = CameraRenderer(VIEW, s).render(poses)
    assert np.array_equal(img_a, img_b)
    straight = {}
    for leaf, (phi, th) in ANGLES.items():
        pts = leaf_points(phi, th, DEFAULT_GEOMETRY[leaf])
        straight[leaf] = LeafPose(phi, th, *zip(pts["base"], pts["tip"]))
    r = CameraRenderer(VIEW, s)
    want = r.markers_px(ANGLES)
    for name, uv in r.markers_px(straight).items():
        assert uv == pytest.approx(want[name], abs=1e-9)
    img_c, _ = r.render(straight)
    assert np.abs(img_c.astype(int) - img_a.astype(int)).max() <= 1
    for name, (u, v) in CameraRenderer(VIEW, s).markers_px(poses).items():
        leaf, part = name.split("_")
        x, y = leaf_points(*ANGLES[leaf], DEFAULT_GEOMETRY[leaf])[part]
        assert (u, v) == pytest.approx(VIEW.to_px(x, y), abs=1e-9)
        cu, cv = centroid(img_b, u, v, s.marker_radius_px)
        assert math.hypot(cu - u, cv - v) < 0.5


def test_unusable_lamina_shapes_are_refused_in_one_line():
    bad = SimpleNamespace(phi_rad=0.0, theta_e_rad=0.0, lamina_x_m=[0.0, 0.1], lamina_y_m=[0.0])
    with pytest.raises(RigError, match="artificial lamina shape: 2 x and 1 y points"):
        LeafPose.of(bad, "artificial")
    bad.lamina_y_m = [0.0, float("nan")]
    with pytest.raises(RigError, match="natural lamina shape has non-finite"):
        LeafPose.of(bad, "natural")
