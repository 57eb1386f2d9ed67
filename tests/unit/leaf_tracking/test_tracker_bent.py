"""Strongly bent flexible laminae (issue 16): the flexible model's own shapes at 8 m/s,
mu = 0.6 (leaf_sim.flex_solver; the laminae bend by up to 1.2-1.5 rad between their chords and
the base -> centre chord shortens to 0.45-0.7 of its arc), drawn by the rig's camera (leaf_lab
camera_render, reach view, 100 fps) and tracked by the tracker core.

Before the fix the lamina gates were the first frame's distances +-25 % + 3 px and a bend of
0.5 rad (identity.py): these shapes broke them, the tips went invalid and a centre was then
taken on the other lamina's centre blob (45 wrong valid samples in this 1 s, 245 in 3 s).
At 100 fps the tips move up to 82 px per frame here, and the natural tip leaves the reach
view (the natural leaf swings behind the joint): tips are lost for long stretches (invalid,
never wrong), so this run is tracked only in part."""

import numpy as np
import pytest

from leaf_lab.rig.camera_render import (
    DEFAULT_GEOMETRY,
    MARKERS,
    CameraRenderer,
    LeafPose,
    RenderSettings,
    calibration_document,
    reach_view,
)
from leaf_sim.flex_solver import simulate_flexible
from leaf_sim.params import load_pair
from leaf_tracking import frame_kernels as fk
from leaf_tracking.config import config_from_dict
from leaf_tracking.identity import LeafGeometry
from leaf_tracking.tracker import MarkerTracker

FPS = 100.0
WRONG_PX = 3.0


@pytest.fixture(scope="module")
def bent():
    pair = load_pair().replace({"wind.speed_mps": 8.0, "mu": 0.6, "kappa": 1.0})
    r = simulate_flexible(pair, 1.0, output_dt_s=1.0 / FPS)
    assert r.ok, r.message
    s = RenderSettings(width=560, height=560, seed=2)
    cal = reach_view(DEFAULT_GEOMETRY, s.width, s.height)
    cam = CameraRenderer(cal, s)
    poses = [
        {
            leaf: LeafPose(r.phi[k, i], 0.0, r.shape[k, i, :, 0], r.shape[k, i, :, 1])
            for i, leaf in enumerate(("natural", "artificial"))
        }
        for k in range(r.t_s.size)
    ]
    truth = np.array([[cam.markers_px(p)[n] for n in MARKERS] for p in poses])
    doc = calibration_document(cal, s, cam.markers_px(poses[0]), FPS, 40.0)
    return cam, poses, truth, doc


def _shape(truth, base, centre, tip):
    b, c, t = truth[:, base], truth[:, centre], truth[:, tip]
    bc = np.hypot(*(c - b).T)
    a1, a2 = np.arctan2(*(c - b).T[::-1]), np.arctan2(*(t - c).T[::-1])
    return bc / bc[0], (a2 - a1 + np.pi) % (2 * np.pi) - np.pi


def test_the_model_bends_the_laminae_that_far(bent):
    _cam, _poses, truth, _doc = bent
    for base, centre, tip in ((2, 1, 0), (5, 4, 3)):  # MARKERS: tip, centre, base per leaf
        chord, bend = _shape(truth, base, centre, tip)
        assert chord.min() < 0.7 and np.abs(bend).max() > 1.2


def test_bent_shapes_pass_the_lamina_gates(bent):
    """Every true shape of the run is one the gates allow (per frame, the distance gates of the
    kernel; and the joint assignment's cost from the previous frame's shape is finite)."""
    _cam, _poses, truth, doc = bent
    names = config_from_dict(doc).names
    order = [MARKERS.index(n) for n in names]
    pts = truth[:, order]
    ok = np.ones(len(names), bool)
    g = LeafGeometry(names, pts[0, :, 0], pts[0, :, 1], ok, 4.0, FPS)
    bad = np.zeros(len(names), bool)
    for k in range(1, len(pts)):
        x, y = pts[k, :, 0].copy(), pts[k, :, 1].copy()
        fk.lamina_breaks(g.members, g.d_lo, g.d_hi, x, y, ok, ok, bad)
        assert not bad.any(), f"frame {k}: {[names[i] for i in np.flatnonzero(bad)]} refused"
        for gi, la in enumerate(g.laminae):
            here = pts[k, list(la.members)][None]
            assert np.isfinite(g.lamina_cost(la, here, gi)[0]), f"frame {k}, lamina {gi}"
            g.last_x[gi], g.last_y[gi] = here[0, :, 0], here[0, :, 1]


def test_no_marker_valid_on_a_wrong_blob(bent):
    cam, poses, truth, doc = bent
    cfg = config_from_dict(doc)
    order = [MARKERS.index(n) for n in cfg.names]
    tr = MarkerTracker(cfg)
    wrong, valid = 0, 0
    for k, p in enumerate(poses):
        r = tr.step(cam.render(p)[0])
        err = np.hypot(r.x_px - truth[k, order, 0], r.y_px - truth[k, order, 1])
        wrong += int(((err > WRONG_PX) & r.valid).sum())
        valid += int(r.valid.sum())
    assert valid > 0.7 * 6 * len(poses)  # (most of it is tracked: the test is not vacuous)
    assert wrong == 0, f"{wrong} valid samples more than {WRONG_PX} px from their own marker"


def test_the_flexible_prototype_after_random_bursts():
    """The tested prototype (4 m/s, mu = kappa = 1, flexible laminae in contact at the joint):
    after bursts of 5-60 missing frames every marker is valid again and none on a wrong blob.
    Before, the laminae's side rule wanted the other lamina's markers half a radius clear of
    the polyline, which laminae in contact are not: a re-found base stayed invalid (48.7 %)."""
    from test_tracker_drops import _bursts

    pair = load_pair().replace({"wind.speed_mps": 4.0, "mu": 1.0, "kappa": 1.0})
    r = simulate_flexible(pair, 2.5, output_dt_s=1.0 / FPS)
    assert r.ok, r.message
    s = RenderSettings(width=560, height=560, seed=4)
    cal = reach_view(DEFAULT_GEOMETRY, s.width, s.height)
    cam = CameraRenderer(cal, s)
    poses = [
        {
            leaf: LeafPose(r.phi[k, i], 0.0, r.shape[k, i, :, 0], r.shape[k, i, :, 1])
            for i, leaf in enumerate(("natural", "artificial"))
        }
        for k in range(r.t_s.size)
    ]
    cfg = config_from_dict(calibration_document(cal, s, cam.markers_px(poses[0]), FPS, 40.0))
    order = [MARKERS.index(n) for n in cfg.names]
    tr = MarkerTracker(cfg)
    kept = _bursts(len(poses), np.random.default_rng(0))
    prev, all_valid, wrong, gaps = None, 0, 0, []
    for k in kept:
        gaps.append(1 if prev is None else int(k - prev))
        res = tr.step(cam.render(poses[k])[0], gap=gaps[-1])
        prev = k
        truth = np.array([cam.markers_px(poses[k])[n] for n in MARKERS])[order]
        err = np.hypot(res.x_px - truth[:, 0], res.y_px - truth[:, 1])
        wrong += int(((err > WRONG_PX) & res.valid).sum())
        all_valid += int(res.valid.all())
    assert max(gaps) > 20  # a burst beyond reacquire_gap
    assert wrong == 0
    assert all_valid / len(kept) >= 0.99, f"all valid in {100 * all_valid / len(kept):.1f} %"
