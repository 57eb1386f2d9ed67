"""The tracker on the virtual rig's frames with frames missing as on a loaded rig (issue 14:
every marker tracked in >= 99 % of the frames): the model's own motion (leaf_sim.solver) in the
demo's repeated-impact configuration (6 m/s, mu = 0.6, kappa = 1; the model's leaves and the
rig's different world), drawn by the rig's camera (leaf_lab camera_render, reach view, 100 fps,
the camera's tracker config), with random bursts of 5-60 missing frames between random runs of
frames -- not the even skips of the tracker's own pacing (runs <= 3).

Before this test's fix (identity.py: the lamina's direction was gated at 0.9 rad from the first
frame's, and the artificial lamina swings by up to 1.25 rad at mu = 0.6) the equal leaves were
all valid in 80.6 % of the frames after bursts (seed 0) and the different world's two bases,
16 px apart, were re-acquired swapped and stayed valid there (432 wrong samples, seed 1)."""

from pathlib import Path

import numpy as np
import pytest

from leaf_lab.rig.camera_render import (
    DEFAULT_GEOMETRY,
    MARKERS,
    CameraRenderer,
    RenderSettings,
    calibration_document,
    reach_view,
)
from leaf_sim.params import load_pair
from leaf_sim.solver import simulate
from leaf_tracking.config import config_from_dict
from leaf_tracking.tracker import MarkerTracker

WORLD = Path(__file__).resolve().parents[3] / "ros_ws/src/leaf_lab/config"
FPS = 100.0
WRONG_PX = 3.0  # the tracker's error here is ~0.1 px; the closest markers are 16 px apart


def _world(name):
    if name == "model":
        return None, None
    return WORLD / "world_natural.yaml", WORLD / "world_artificial.yaml"


def _rig_frames(leaves, seconds):
    pair = load_pair(*_world(leaves)).replace({"wind.speed_mps": 6.0, "mu": 0.6, "kappa": 1.0})
    r = simulate(pair, seconds, output_dt_s=1.0 / FPS)
    assert r.ok, r.message
    s = RenderSettings(width=560, height=560, seed=3)
    cal = reach_view(DEFAULT_GEOMETRY, s.width, s.height)
    cam = CameraRenderer(cal, s)
    angles = [
        {"natural": (r.phi[k, 0], r.theta_e[k, 0]), "artificial": (r.phi[k, 1], r.theta_e[k, 1])}
        for k in range(r.t_s.size)
    ]
    frames = [cam.render(a)[0] for a in angles]
    truth = np.array([[cam.markers_px(a)[n] for n in MARKERS] for a in angles])
    doc = calibration_document(cal, s, cam.markers_px(angles[0]), FPS, 40.0)
    return frames, truth, doc


def _bursts(n, rng):
    """Frame indices kept: runs of 20-120 frames, then 5-60 missing, from frame 10 on."""
    keep = np.ones(n, bool)
    k = 10
    while k < n:
        k += int(rng.integers(20, 120))
        length = int(rng.integers(5, 61))
        keep[k : k + length] = False
        k += length
    return np.flatnonzero(keep)


@pytest.mark.parametrize("leaves, seed", [("model", 0), ("different", 1)])
def test_every_marker_valid_after_random_bursts(leaves, seed):
    frames, truth, doc = _rig_frames(leaves, 12.0)
    kept = _bursts(len(frames), np.random.default_rng(seed))
    assert len(kept) < 0.8 * len(frames)  # the pattern does drop frames
    cfg = config_from_dict(doc)
    order = [MARKERS.index(n) for n in cfg.names]
    tr = MarkerTracker(cfg)
    prev, all_valid, wrong, gaps = None, 0, 0, []
    for k in kept:
        gap = 1 if prev is None else int(k - prev)
        gaps.append(gap)
        r = tr.step(frames[k], gap=gap)
        prev = k
        err = np.hypot(r.x_px - truth[k, order, 0], r.y_px - truth[k, order, 1])
        wrong += int(((err > WRONG_PX) & r.valid).sum())
        all_valid += int(r.valid.all())
    assert max(gaps) > 40  # bursts beyond reacquire_gap (20) are in the pattern
    assert wrong == 0, f"{wrong} valid samples more than {WRONG_PX} px from their own marker"
    frac = all_valid / len(kept)
    assert frac >= 0.99, f"every marker valid in only {100 * frac:.1f} % of the tracked frames"
