"""ros_convert.ResultMessages (messages built once, refilled per frame) serializes exactly as
the one-shot markers_msg / leaves_msg / joint_msg, frame after frame (no ROS graph)."""

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from leaf_tracking import ros_convert as rc
from leaf_tracking.calibration import Calibration
from leaf_tracking.config import MarkerSpec, TrackerConfig
from leaf_tracking.session import TrackingSession
from leaf_tracking.synthetic import leaf_scene, render_markers

pytestmark = pytest.mark.ros


def test_refilled_messages_equal_fresh_ones():
    truths = [leaf_scene(k / 900.0, origin_px=(60.0, 120.0), length_px=200.0) for k in range(4)]
    names = tuple(truths[0])
    cfg = TrackerConfig(tuple(MarkerSpec(n, *truths[0][n]) for n in names),
                        Calibration(mm_per_px=0.1, origin_px=(60.0, 120.0)), fps=900.0)
    session = TrackingSession(cfg)
    msgs = rc.ResultMessages(cfg.names)
    rng = np.random.default_rng(0)
    for k, t in enumerate(truths):
        if k == 2:
            t = {n: (x, y) for n, (x, y) in t.items() if n != "natural_tip"}   # one lost
        r = session.process(render_markers((240, 320), t, 4.0, "dark", 3.0, 1.0, 1.0, rng))
        h = Header(frame_id="cam")
        h.stamp.sec, h.stamp.nanosec = 10 + k, 1000 * k
        for fresh, refilled in ((rc.markers_msg(r, h), msgs.fill_markers(r, h)),
                                (rc.leaves_msg(r, h), msgs.fill_leaves(r, h)),
                                (rc.joint_msg(r, h), msgs.fill_joints(r, h))):
            assert serialize_message(refilled) == serialize_message(fresh), (k, type(fresh))
