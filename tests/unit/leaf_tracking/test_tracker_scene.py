"""The tracker on videos of an independent renderer (tests/leaf_video_scene.py: bright leaf strips
under the markers, paint discs with a soft rim, defocus blur, shot + read noise + row banding,
100 Hz flicker, bending laminae; exact truth) and on the project's own synthetic recording:
identity after long gaps, the first-frame check on a bright strip, markers leaving the frame.

"Wrong marker" = a valid sample more than 15 px from its own truth (issue 12's measure; the
markers of one lamina are >= 70 px apart, the two tips >= 13 px)."""

import numpy as np
import pytest
from leaf_video_scene import LeafVideo, names

from leaf_tracking.config import MarkerSpec, TrackerConfig, TrackingParams
from leaf_tracking.errors import TrackingError
from leaf_tracking.synthetic import leaf_scene, render_markers
from leaf_tracking.tracker import MarkerTracker

NAMES = names()


def tracker(video, params=None, offset=(0.8, -0.6), radius=4.6):
    t0 = video.truth(0)
    cfg = TrackerConfig(
        tuple(MarkerSpec(n, t0[n][0] + offset[0], t0[n][1] + offset[1], radius) for n in NAMES),
        params=params or TrackingParams(),
    )
    return MarkerTracker(cfg)


def errors(r, truth):
    ref = np.array([truth[n] for n in NAMES])
    return np.hypot(r.x_px - ref[:, 0], r.y_px - ref[:, 1])


def test_renderer_truth_is_exact():
    """The paint disc's coverage centroid is the requested centre (the truth the tests use)."""
    v = LeafVideo(psf_radius=0.0)
    img = np.zeros((40, 40), np.float32)
    v._paint(img, 20.37, 18.81, 1.0)
    yy, xx = np.mgrid[0:40, 0:40]
    assert (img * xx).sum() / img.sum() == pytest.approx(20.37, abs=1e-3)
    assert (img * yy).sum() / img.sum() == pytest.approx(18.81, abs=1e-3)


@pytest.mark.parametrize("start, gap", [(23, 60), (23, 128), (23, 200), (80, 128)])
def test_gap_leaves_no_valid_sample_on_another_marker(gap, start):
    """Frames start..start+gap-1 never reach the tracker (a camera burst, a loaded live
    tracker); afterwards no marker is valid on another's blob, and all are back within 10
    frames (this scene always shows all six)."""
    v = LeafVideo(noise=6.0, contrast=55.0, seed=gap + start)
    tr = tracker(v, TrackingParams(min_snr=1.0))  # (so that this fails on identity alone)
    frames = [k for k in range(start + gap + 20) if not start <= k < start + gap]
    prev, wrong, back = None, 0, None
    for k in frames:
        r = tr.step(v.frame(k), gap=1 if prev is None else k - prev)
        prev = k
        e = errors(r, v.truth(k))
        wrong += int(((e > 15) & r.valid).sum())
        if k >= start + gap and back is None and r.valid.all():
            back = k - (start + gap)
    assert wrong == 0, f"{wrong} valid samples on the wrong marker"
    assert back is not None and back <= 10, f"all markers valid only after {back} frames"


def test_gap_in_the_projects_synthetic_recording():
    """The issue's case: synth_video's scene with frames 23-82 removed."""
    rng = np.random.default_rng(1)
    shape = (480, 640)
    truths = {k: leaf_scene(k / 900.0) for k in range(200)}
    names_ = tuple(truths[0])
    tr = MarkerTracker(
        TrackerConfig(
            tuple(
                MarkerSpec(n, round(truths[0][n][0], 1), round(truths[0][n][1], 1)) for n in names_
            )
        )
    )
    prev, wrong = None, 0
    for k in [k for k in range(200) if not 23 <= k <= 82]:
        r = tr.step(
            render_markers(shape, truths[k], 4.0, "dark", 4.0, 1.0, 1.0, rng),
            gap=1 if prev is None else k - prev,
        )
        prev = k
        ref = np.array([truths[k][n] for n in names_])
        e = np.hypot(r.x_px - ref[:, 0], r.y_px - ref[:, 1])
        wrong += int(((e > 15) & r.valid).sum())
        if k >= 90:
            assert r.valid.all(), f"frame {k}: {r.valid}"
    assert wrong == 0


def test_first_frame_accepts_markers_on_a_bright_strip_at_snr_2_5():
    """Contrast / noise 2.5 (paint 37.5 below the background, noise 15), markers on a strip
    42 grey levels brighter: the default check takes all six at their true positions."""
    v = LeafVideo(noise=15.0, contrast=37.5, seed=3)
    for seed_offset in range(3):
        v = LeafVideo(noise=15.0, contrast=37.5, seed=3 + seed_offset)
        tr = tracker(v)
        r = tr.step(v.frame(0))
        assert r.valid.all(), tr.init_failures
        assert errors(r, v.truth(0)).max() < 1.5


def test_first_frame_refuses_empty_background_and_says_why():
    v = LeafVideo(noise=15.0, contrast=37.5, seed=4)
    t0 = v.truth(0)
    # 45 px below the artificial lamina (empty background), and just above the natural strip
    # (5.5 px half-width) midway between two markers: a dark spot beside a bright strip
    (bx, by), (cx, cy) = t0["natural_base"], t0["natural_center"]
    spots = {
        "empty": (t0["artificial_center"][0], t0["artificial_center"][1] + 45.0),
        "beside": ((bx + cx) / 2, (by + cy) / 2 - 10.0),
    }
    for what, (x, y) in spots.items():
        cfg = TrackerConfig(
            (MarkerSpec("natural_center", x, y, 4.6),), params=TrackingParams(init_search_px=4.0)
        )
        with pytest.raises(TrackingError) as e:
            MarkerTracker(cfg).step(v.frame(0))
        msg = str(e.value)
        assert "natural_center at" in msg, what
        assert "min_snr" in msg or "nothing dark" in msg, msg


def test_min_snr_message_names_the_cure():
    """A marker fainter than min_snr: the message says so and names the flag, not the
    position or the polarity."""
    v = LeafVideo(noise=15.0, contrast=37.5, seed=5)
    tr = tracker(v, TrackingParams(min_snr=20.0))
    with pytest.raises(TrackingError) as e:
        tr.step(v.frame(0))
    msg = str(e.value)
    assert "below min_snr=20" in msg and "--min-snr" in msg
    assert "polarity" not in msg


def test_marker_leaving_the_frame_is_invalid():
    """The frame cut at row 156: the artificial tip (y 102..160, r 4.6) leaves it part of each
    cycle; a disc not wholly inside is invalid; one whose blurred rim (defocus 1.2 px + rim) is
    1 px clear of the border is valid again within reacquire_every frames."""
    v = LeafVideo(noise=4.0, contrast=60.0, seed=6)
    tr = tracker(v)
    h, r_m = 156, 4.6
    checked_out = checked_in = 0
    since_in = np.zeros(len(NAMES))
    for k in range(170):
        r = tr.step(v.frame(k)[:h].copy())
        t = v.truth(k)
        for i, n in enumerate(NAMES):
            y = t[n][1]
            clear = y + r_m + 2.0 < h - 1.5
            since_in[i] = since_in[i] + 1 if clear else 0
            if y + r_m > h - 0.5:
                checked_out += 1
                assert not r.valid[i], f"frame {k}: {n} valid with its disc cut (y={y:.2f})"
            elif clear and since_in[i] > 5:
                checked_in += 1
                assert r.valid[i], f"frame {k}: {n} invalid although inside (y={y:.2f})"
    assert checked_out > 20 and checked_in > 600, (checked_out, checked_in)


@pytest.mark.parametrize("radius_cfg", [4.6, 4.0])
def test_accuracy_at_contrast_to_noise_3_on_the_independent_scene(radius_cfg):
    """<= 0.2 px RMS (the lab's requirement, issue 12) at contrast/noise 3 (paint 45 below the
    background, noise 15), markers on the bright strips; also with the config's radius 0.6 px
    off (the profile's radius is fitted on the first frame). The thresholded centroid alone
    gave 0.34 px here (bench/tracking.py prints both)."""
    v = LeafVideo(noise=15.0, contrast=45.0, seed=12)
    tr = tracker(v, radius=radius_cfg)
    err = []
    for k in range(90):
        r = tr.step(v.frame(k))
        assert r.valid.all(), f"frame {k}: {r.valid}"
        err += list(errors(r, v.truth(k)))
    rms = float(np.sqrt(np.mean(np.square(err))))
    assert rms <= 0.2, f"RMS {rms:.3f} px"
