"""tracker_node under overload, in process: a tracker injected 3.5x slower than the 100 fps
camera (its cost clock advanced by 35 ms per tracked frame, no real waiting) skips frames evenly
and says so on /diagnostics; with pacing:=false it tracks every frame it is given (and falls
behind in a real queue: tests/unit/leaf_tracking/test_pacing.py). No timing assertions: the
runs of skipped frames are counted."""

import numpy as np
import pytest
import yaml

from leaf_tracking.synthetic import leaf_scene, render_markers

pytestmark = pytest.mark.ros
SHAPE = (240, 320)
TRUTH = leaf_scene(0.0, origin_px=(60.0, 120.0), length_px=200.0)
PERIOD_NS = 10_000_000  # 100 fps
COST_S = 0.035


@pytest.fixture
def tracker(tmp_path, domain_id):
    """A factory of in-process TrackerNodes on a private domain (default context)."""
    import rclpy

    cfg = tmp_path / "markers.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "fps": 100.0,
                "markers": {n: [round(x), round(y)] for n, (x, y) in TRUTH.items()},
                "calibration": {"mm_per_px": 0.1, "origin_px": [60.0, 120.0]},
            }
        )
    )
    nodes = []

    def make(*params):
        from leaf_tracking.tracker_node import TrackerNode

        args = ["--ros-args", "-p", f"config:={cfg}"]
        for p in params:
            args += ["-p", p]
        rclpy.init(args=args, domain_id=domain_id)
        node = TrackerNode()
        nodes.append(node)
        return node

    yield make
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown()


def feed_slow(node, n_frames):
    """Offer n frames 10 ms apart to the node's raw intake; every tracked one costs COST_S on the
    node's cost clock. Returns the indices of the frames tracked."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Image

    img = render_markers(
        SHAPE, TRUTH, 4.0, "dark", 3.0, 1.0, 1.0, np.random.default_rng(0), dtype=np.uint8
    )
    msg = Image(height=SHAPE[0], width=SHAPE[1], encoding="mono8", step=SHAPE[1])
    msg.data = img.tobytes()
    clock = [0.0]
    node._wall_s = lambda: clock[0]
    tracked = []
    process = node._process

    def slow(frame, order, header, counter, t_s):
        process(frame, order, header, counter, t_s)
        tracked.append(round(t_s * 1e9 / PERIOD_NS) - 100)
        clock[0] += COST_S

    node._process = slow
    for k in range(n_frames):
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod((100 + k) * PERIOD_NS, 10**9)
        node._on_image(serialize_message(msg))
    return tracked


def diagnostics(node):
    got = {}
    node._diag.publish = lambda level, text, values, **kw: got.update(values, level=level)
    node._diagnose()
    return got


def test_a_slow_tracker_skips_evenly_and_reports_it(tracker):
    node = tracker()
    tracked = feed_slow(node, 600)
    runs = [b - a - 1 for a, b in zip(tracked, tracked[1:])]
    steady = runs[len(runs) // 4 :]
    # keep ratio 0.8 * 10 ms / 35 ms = 0.23: runs of 3-4 skipped frames, never a burst
    assert max(runs) <= 4 and min(steady) >= 3
    assert len(tracked) == pytest.approx(600 * 0.8 / 3.5, rel=0.1)
    d = diagnostics(node)
    assert d["level"] == "warn" and d["skipped_frames"] == 600 - len(tracked)
    # every skip is also a drop (a gap in the stamps), but for those after the last tracked frame
    assert d["dropped_frames"] == d["skipped_frames"] - (599 - tracked[-1])
    assert d["longest_skip_run"] == max(runs)
    assert float(d["keep_ratio"]) == pytest.approx(0.8 / 3.5, rel=0.05)


def test_pacing_off_tracks_every_frame_it_is_given(tracker):
    node = tracker("pacing:=false")
    tracked = feed_slow(node, 100)
    assert tracked == list(range(100))
    d = diagnostics(node)
    assert d["skipped_frames"] == 0 and d["longest_skip_run"] == 0
