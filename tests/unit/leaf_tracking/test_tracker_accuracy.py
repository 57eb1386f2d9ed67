"""Tracker accuracy on synthetic frames with known sub-pixel marker centres.

Tolerances: RMS <= 0.2 px on visible markers is the requirement of issue 5 (Tracker's own
autotracker reaches ~0.1 px; instruments_tracking_notes.md 5.2 measured 0.08-0.12 px for ROI
centroids at noise 4). Frames are 320x240 to keep the suite fast; the tracker works on windows,
so the frame size does not change the accuracy.
"""

import numpy as np
import pytest

from leaf_tracking.config import MarkerSpec, TrackerConfig
from leaf_tracking.errors import TrackingError
from leaf_tracking.synthetic import leaf_scene, render_markers
from leaf_tracking.tracker import MarkerTracker

FPS = 900.0
SHAPE = (240, 320)
R = 4.0


def scene(k):
    return leaf_scene(k / FPS, origin_px=(60.0, 120.0), length_px=200.0, min_gap_px=10.0)


def run(truths, render, radius=R, polarity="dark"):
    """Track rendered frames; returns (positions [n, m, 2], valid [n, m], names)."""
    names = tuple(truths[0])
    first = {n: p for n, p in truths[0].items() if p is not None}
    cfg = TrackerConfig(
        tuple(MarkerSpec(n, first[n][0] + 1.5, first[n][1] - 1.0, radius, polarity) for n in names)
    )
    tr = MarkerTracker(cfg)
    pos, val = [], []
    for k, t in enumerate(truths):
        r = tr.step(render(k, t))
        pos.append(np.column_stack([r.x_px, r.y_px]))
        val.append(r.valid.copy())
    return np.array(pos), np.array(val), names


def truth_array(truths, names):
    return np.array(
        [[t[n] if t[n] is not None else (np.nan, np.nan) for n in names] for t in truths]
    )


def rms(err):
    return float(np.sqrt(np.nanmean(np.sum(err**2, axis=-1))))


@pytest.mark.parametrize("variant", ["dark8", "bright16", "colour"])
def test_rms_with_noise_blur_flicker(variant):
    rng = np.random.default_rng(7)
    truths = [scene(k) for k in range(300)]
    flicker = 1.0 + 0.15 * np.sin(np.arange(300) * 2.1) + 0.03 * rng.standard_normal(300)

    def render(k, t):
        if variant == "bright16":
            return render_markers(
                SHAPE, t, R, "bright", 4.0, 1.0, flicker[k], rng, dtype=np.uint16
            )
        img = render_markers(SHAPE, t, R, "dark", 4.0, 1.0, flicker[k], rng)
        if variant == "colour":
            return np.dstack([img, img, img]) // np.array([1, 2, 1], np.uint8)[None, None]
        return img

    pos, val, names = run(truths, render, polarity="bright" if variant == "bright16" else "dark")
    assert val.all(), f"invalid frames: {np.argwhere(~val)[:5]}"
    e = rms(pos - truth_array(truths, names))
    assert e <= 0.2, f"RMS {e:.3f} px > 0.2 px"


def test_occluded_marker_flagged_and_recovered_without_swap():
    rng = np.random.default_rng(11)
    hidden = range(60, 110)
    truths = []
    for k in range(220):
        t = scene(k)
        if k in hidden:
            t["artificial_tip"] = None  # occluded: not drawn at all
        truths.append(t)
    pos, val, names = run(
        truths, lambda k, t: render_markers(SHAPE, t, R, "dark", 4.0, 0.8, 1.0, rng)
    )
    j = names.index("artificial_tip")
    assert not val[list(hidden), j].any(), "an occluded marker was reported valid"
    others = [i for i in range(len(names)) if i != j]
    assert val[:, others].all()
    after = np.flatnonzero(val[110:, j])
    assert after.size and after[0] <= 3, f"recovered only {after[:1]} frames after reappearing"
    assert val[113:, j].all()
    tru = truth_array(truths, names)
    err = np.where(val[..., None], pos - tru, np.nan)
    assert rms(err) <= 0.2
    # no valid sample of any marker ever sits on another marker (identity swap)
    assert np.nanmax(np.linalg.norm(err, axis=-1)) < R


def test_two_markers_passing_within_three_radii_keep_identity():
    rng = np.random.default_rng(3)
    # two markers cross paths: closest approach 2.5 radii (10 px) at frame 100
    n = 200
    t = np.arange(n)
    a = np.column_stack([100 + 0.6 * t, 100 + 0 * t + 5.0])
    b = np.column_stack([220 - 0.6 * t, 100 + 0 * t - 5.0])
    truths = [{"m_a": tuple(a[k]), "m_b": tuple(b[k]), "m_c": (50.0, 200.0)} for k in range(n)]
    gap = np.linalg.norm(a - b, axis=1)
    assert gap.min() <= 3 * R  # the scenario really comes within 3 radii
    pos, val, names = run(
        truths, lambda k, tr: render_markers(SHAPE, tr, R, "dark", 4.0, 1.0, 1.0, rng)
    )
    assert val.all()
    err = pos - truth_array(truths, names)
    assert np.max(np.linalg.norm(err, axis=-1)) < 1.0, "a marker jumped (identity swap)"
    assert rms(err) <= 0.2


def test_leaf_tips_flapping_close_keep_identity():
    """The leaf_scene tips come within 10 px (2.5 radii) of each other once per cycle."""
    rng = np.random.default_rng(5)
    truths = [scene(k) for k in range(160)]
    pos, val, names = run(
        truths, lambda k, t: render_markers(SHAPE, t, R, "dark", 4.0, 1.0, 1.0, rng)
    )
    assert val.all()
    err = np.linalg.norm(pos - truth_array(truths, names), axis=-1)
    assert err.max() < 1.0


def test_occluded_marker_beside_a_passing_one_is_not_taken_over():
    rng = np.random.default_rng(9)
    n = 160
    t = np.arange(n)
    a = np.column_stack([100 + 0 * t, 100 + 0 * t])  # still, occluded 40..119
    b = np.column_stack([60 + 0.6 * t, 100 + 0 * t + 9.0])  # passes 9 px beside a at ~k=67
    truths = [
        {"m_a": None if 40 <= k < 120 else tuple(a[k]), "m_b": tuple(b[k])} for k in range(n)
    ]
    truths[0]["m_a"] = tuple(a[0])
    pos, val, names = run(
        truths, lambda k, tr: render_markers(SHAPE, tr, R, "dark", 3.0, 1.0, 1.0, rng)
    )
    assert not val[40:120, 0].any()
    assert val[:, 1].all()
    assert val[125:, 0].all()
    err = np.linalg.norm(pos - truth_array(truths, names), axis=-1)
    assert np.nanmax(np.where(val, err, np.nan)) < 1.0


def test_reacquires_a_marker_that_reappears_far_away():
    rng = np.random.default_rng(2)
    truths = [{"m_a": (100.0, 100.0), "m_b": (200.0, 60.0)} for _ in range(20)]
    truths += [{"m_a": None, "m_b": (200.0, 60.0)} for _ in range(30)]
    truths += [{"m_a": (160.0, 190.0), "m_b": (200.0, 60.0)} for _ in range(60)]  # 108 px off
    pos, val, names = run(
        truths, lambda k, tr: render_markers(SHAPE, tr, R, "dark", 3.0, 0.8, 1.0, rng)
    )
    assert not val[20:50, 0].any()
    assert val[-10:, 0].all(), "lost marker was never re-acquired"
    assert np.allclose(pos[-1, 0], (160.0, 190.0), atol=0.2)
    assert val[:, 1].all()


def test_first_frame_errors_name_the_marker():
    img = render_markers(SHAPE, {"m": (100.0, 100.0)}, R, "dark")
    tr = MarkerTracker(TrackerConfig((MarkerSpec("natural_tip", 200.0, 50.0),)))
    with pytest.raises(TrackingError, match="natural_tip at \\(200.0, 50.0\\)"):
        tr.step(img)
    tr = MarkerTracker(
        TrackerConfig((MarkerSpec("natural_tip", 100.0, 100.0, polarity="bright"),))
    )
    with pytest.raises(TrackingError, match="polarity"):
        tr.step(img)


def test_frame_size_change_and_bad_dtype_are_errors():
    tr = MarkerTracker(TrackerConfig((MarkerSpec("m", 100.0, 100.0),)))
    tr.step(render_markers(SHAPE, {"m": (100.0, 100.0)}, R))
    with pytest.raises(TrackingError, match="differs from the first frame"):
        tr.step(render_markers((200, 320), {"m": (100.0, 100.0)}, R))
    with pytest.raises(TrackingError, match="dtype int32"):
        tr.step(np.zeros(SHAPE, np.int32))


def test_dropped_frames_widen_the_prediction():
    """Markers moving 2.5 px/frame; 7 frames missing at once = a 20 px jump, beyond the 8 px
    search box: with gap = 8 the prediction follows, so no marker is lost."""
    rng = np.random.default_rng(4)
    ks = list(range(0, 30)) + list(range(37, 60))
    truths = {
        k: {"m_a": (60 + 2.5 * k, 100.0), "m_b": (60 + 2.5 * k, 160.0 - 0.5 * k)}
        for k in range(60)
    }
    tr = MarkerTracker(
        TrackerConfig((MarkerSpec("m_a", 60.0, 100.0), MarkerSpec("m_b", 60.0, 160.0)))
    )
    prev = None
    for k in ks:
        r = tr.step(
            render_markers(SHAPE, truths[k], R, "dark", 3.0, 1.0, 1.0, rng),
            gap=1 if prev is None else k - prev,
        )
        prev = k
        assert r.valid.all(), f"frame {k}: {r.valid}"
        assert np.hypot(r.x_px[0] - truths[k]["m_a"][0], r.y_px[0] - 100.0) < 0.2
    with pytest.raises(TrackingError, match="gap=0"):
        tr.step(render_markers(SHAPE, truths[59], R), gap=0)
