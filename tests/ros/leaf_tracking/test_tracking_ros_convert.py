"""ros_convert.ResultSerializer (CDR bytes filled from templates) deserializes to exactly the
messages built anew, field by field, for every frame (below), frame after frame: lost markers,
an uncalibrated config (NaN mm), two frame ids (no ROS graph)."""

import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from leaf_interfaces.msg import LeafPose, Marker, TrackedLeaves, TrackedMarkers
from leaf_tracking import ros_convert as rc
from leaf_tracking.calibration import Calibration
from leaf_tracking.config import MarkerSpec, TrackerConfig
from leaf_tracking.session import FrameResult, TrackingSession
from leaf_tracking.synthetic import leaf_scene, render_markers

pytestmark = pytest.mark.ros


# the messages built anew, field by field (what tracker_node published before the templates)
def markers_msg(r: FrameResult, header) -> TrackedMarkers:
    msg = TrackedMarkers(
        header=header, frame_index=int(r.frame_index), dropped_before=int(r.dropped_before)
    )
    msg.markers = [
        Marker(
            name=n,
            x_px=float(r.x_px[i]),
            y_px=float(r.y_px[i]),
            x_mm=float(r.x_mm[i]),
            y_mm=float(r.y_mm[i]),
            quality=float(r.quality[i]),
            valid=bool(r.valid[i]),
        )
        for i, n in enumerate(r.names)
    ]
    return msg


def _pose(p) -> LeafPose:
    return LeafPose(
        valid=p.valid,
        lamina_angle_rad=p.lamina_angle_rad,
        chord_angle_rad=p.chord_angle_rad,
        x_c_m=p.x_c_m,
        y_c_m=p.y_c_m,
        deflection_m=p.deflection_m,
    )


def leaves_msg(r: FrameResult, header) -> TrackedLeaves:
    return TrackedLeaves(
        header=header,
        frame_index=int(r.frame_index),
        natural=_pose(r.leaves["natural"]),
        artificial=_pose(r.leaves["artificial"]),
        separation_m=float(r.separation_m),
        separation_valid=bool(r.separation_valid),
    )


def joint_msg(r: FrameResult, header) -> JointState:
    """position = lamina angle [rad] (NaN while a leaf is invalid), as sim_node's JointState."""
    return JointState(
        header=header,
        name=list(rc.JOINTS),
        position=[
            float(r.leaves["natural"].lamina_angle_rad),
            float(r.leaves["artificial"].lamina_angle_rad),
        ],
    )


def same(a, b) -> bool:
    """Equal values, field by field and recursively; NaN equals NaN (an invalid leaf)."""
    if hasattr(a, "get_fields_and_field_types"):
        return type(a) is type(b) and all(
            same(getattr(a, f), getattr(b, f)) for f in a.get_fields_and_field_types()
        )
    if isinstance(a, (list, tuple)) or hasattr(a, "tolist"):
        a, b = list(a), list(b)
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b


@pytest.mark.parametrize("calibrated", [True, False])
def test_serialized_messages_equal_fresh_ones(calibrated):
    truths = [leaf_scene(k / 900.0, origin_px=(60.0, 120.0), length_px=200.0) for k in range(5)]
    names = tuple(truths[0])
    cal = Calibration(mm_per_px=0.1, origin_px=(60.0, 120.0)) if calibrated else Calibration()
    cfg = TrackerConfig(tuple(MarkerSpec(n, *truths[0][n]) for n in names), cal, fps=900.0)
    session = TrackingSession(cfg)
    ser = rc.ResultSerializer(cfg.names, serialize_message)
    rng = np.random.default_rng(0)
    for k, t in enumerate(truths):
        if k >= 2:
            t = {n: (x, y) for n, (x, y) in t.items() if n != "natural_tip"}  # one lost
        r = session.process(
            render_markers((240, 320), t, 4.0, "dark", 3.0, 1.0, 1.0, rng),
            counter=k + (7 if k == 4 else 0),  # a gap: dropped_before > 0
        )
        frame_id = "cam" if k % 2 else "a_longer_camera_frame"
        h = Header(frame_id=frame_id)
        h.stamp.sec, h.stamp.nanosec = 10 + k, 999_999_000 + k
        stamp = (h.stamp.sec, h.stamp.nanosec, frame_id)
        for fresh, raw in (
            (markers_msg(r, h), ser.markers(r, *stamp)),
            (leaves_msg(r, h), ser.leaves(r, *stamp)),
            (joint_msg(r, h), ser.joints(r, *stamp)),
        ):
            # through CDR both: quality is a float32 on the wire
            got = deserialize_message(raw, type(fresh))
            want = deserialize_message(serialize_message(fresh), type(fresh))
            assert same(got, want), (k, got, want)
        if k == 4:
            assert r.dropped_before == 7 and not r.valid.all(), "precondition"
