"""Marker config parsing, frame normalisation, dropped frames, synthetic ground truth."""

import numpy as np
import pytest

from leaf_tracking.config import config_from_dict, load_config, parse_marker_arg
from leaf_tracking.errors import TrackingError
from leaf_tracking.frames import DroppedFrameDetector, to_gray
from leaf_tracking.synthetic import render_markers

GOOD = {
    "fps": 900,
    "defaults": {"radius_px": 5, "polarity": "bright"},
    "markers": {"natural_tip": [10, 20], "natural_center": {"x": 30, "y": 40, "polarity": "dark"}},
    "calibration": {
        "stick": {"p1": [0, 0], "p2": [0, 100], "length_mm": 50},
        "origin_px": [5, 6],
        "axis_angle_deg": 90,
    },
    "tracking": {"min_contrast": 0.5},
}


def test_config_round_trip(tmp_path):
    import yaml

    p = tmp_path / "m.yaml"
    p.write_text(yaml.safe_dump(GOOD, sort_keys=False))
    cfg = load_config(p)
    assert cfg.names == ("natural_tip", "natural_center") and cfg.fps == 900
    assert cfg.markers[0].radius_px == 5 and cfg.markers[0].polarity == "bright"
    assert cfg.markers[1].polarity == "dark" and cfg.markers[1].x_px == 30
    assert cfg.calibration.mm_per_px == pytest.approx(0.5)
    assert cfg.calibration.axis_angle_rad == pytest.approx(np.pi / 2)
    assert cfg.params.min_contrast == 0.5


@pytest.mark.parametrize(
    "patch, match",
    [
        ({"markers": {"natural_tip": [1]}}, r"natural_tip=\[1\]: expected \[x, y\]"),
        ({"markers": {"a": {"x": 1, "y": 2, "polarity": "grey"}}}, "polarity='grey'"),
        ({"markers": {"a": {"x": 1, "y": 2, "radius_px": 0.2}}}, "radius_px=0.2 is outside"),
        ({"colour": 1}, r"unknown keys \['colour'\]"),
        ({"tracking": {"min_contrast": 3}}, "min_contrast=3 is outside"),
        ({"calibration": {"mm_per_px": 0.1, "stick": {}}}, "either mm_per_px or stick"),
        ({"fps": -1}, "fps=-1"),
    ],
)
def test_config_errors_say_what(patch, match):
    with pytest.raises(TrackingError, match=match):
        config_from_dict({**GOOD, **patch})


def test_marker_arg_and_missing_file(tmp_path):
    m = parse_marker_arg("natural_tip=412.5,180", 3.0, "bright")
    assert (m.name, m.x_px, m.y_px, m.radius_px, m.polarity) == (
        "natural_tip",
        412.5,
        180.0,
        3.0,
        "bright",
    )
    with pytest.raises(TrackingError, match="expected NAME=X,Y"):
        parse_marker_arg("natural_tip:1,2")
    with pytest.raises(TrackingError, match="cannot read"):
        load_config(tmp_path / "nope.yaml")


def test_to_gray_keeps_depth_and_converts_colour():
    g16 = np.arange(64 * 64, dtype=np.uint16).reshape(64, 64)
    assert to_gray(g16).dtype == np.uint16
    bgr = np.zeros((16, 16, 3), np.uint8)
    bgr[..., 2] = 255  # pure red in BGR
    assert to_gray(bgr, "bgr")[0, 0] == 76  # 0.299 * 255
    assert to_gray(bgr, "rgb")[0, 0] == 29  # read as blue: 0.114 * 255
    with pytest.raises(TrackingError, match="3 or 4 channels"):
        to_gray(np.zeros((16, 16, 2), np.uint8))


def test_dropped_frames_from_counters_and_stamps():
    d = DroppedFrameDetector(900.0)
    assert [d.update(counter=c) for c in (10, 11, 14, 15)] == [0, 0, 2, 0]
    with pytest.raises(TrackingError, match="must increase"):
        d.update(counter=15)
    s = DroppedFrameDetector(100.0)
    assert [s.update(t_s=t) for t in (0.0, 0.0101, 0.0399, 0.05)] == [0, 0, 2, 0]
    assert s.total == 2


def test_render_markers_centroid_is_the_truth():
    """The ground truth itself: the background-subtracted centroid of a rendered blob equals the
    requested centre within 0.01 px (supersampled edge, symmetric blur)."""
    for x, y, blur in ((50.3, 40.71, 0.0), (50.5, 40.25, 1.2)):
        img = render_markers(
            (100, 100),
            {"m": (x, y)},
            4.0,
            "bright",
            blur=blur,
            background=0.0,
            contrast=200.0,
            dtype=np.uint16,
        ).astype(float)
        yy, xx = np.mgrid[:100, :100]
        assert (img * xx).sum() / img.sum() == pytest.approx(x, abs=0.01)
        assert (img * yy).sum() / img.sum() == pytest.approx(y, abs=0.01)
    with pytest.raises(TrackingError, match="needs rng"):
        render_markers((10, 10), {}, noise_std=1.0)
    with pytest.raises(TrackingError, match="polarity='grey'"):
        render_markers((10, 10), {}, polarity="grey")


def test_prefetch_keeps_order_reraises_and_stops_early():
    import threading

    from leaf_tracking.sources import SourceFrame, prefetch

    def frames(n, fail_at=None):
        for k in range(n):
            if k == fail_at:
                raise TrackingError(f"image {k}: OpenCV cannot decode it")
            yield SourceFrame(k, None, np.zeros((8, 8), np.uint8))

    assert [f.index for f in prefetch(frames(50), depth=4)] == list(range(50))
    with pytest.raises(TrackingError, match="image 7"):
        for _ in prefetch(frames(50, fail_at=7)):
            pass
    it = prefetch(frames(10_000), depth=4)
    next(it)
    it.close()  # leaving the loop early
    assert not any(t.name == "frame-prefetch" for t in threading.enumerate())
