"""Core results -> the tracker's per-frame messages as CDR bytes (node side).

tracker_node publishes three messages per frame (/tracking/markers, /tracking/leaves and, at
joint_states_rate_hz, /tracking/joint_states). rclpy's ``publish(msg)`` converts a message
object field by field before the DDS write (~50-70 us per message at 100 fps, profiled in the
rig, issue 15); ``publish(bytes)`` does not. So each message is a CDR template (leaf_common.
cdr_template, the sims' StateSerializer's) whose fields are filled by byte offset: a few us a
message. The bytes deserialize to exactly the messages built field by field
(tests/ros/leaf_tracking/test_tracking_ros_convert.py). JointState.position = lamina angle
[rad] (NaN while a leaf is invalid), as sim_node's JointState. The serializer
(rclpy.serialization.serialize_message) is passed in, as to leaf_sim's StateSerializer: no
rclpy here.
"""

from __future__ import annotations

import numpy as np
from sensor_msgs.msg import JointState

from leaf_common.cdr_template import CdrTemplate
from leaf_interfaces.msg import Marker, TrackedLeaves, TrackedMarkers

from .session import FrameResult

JOINTS = ("natural_leaf", "artificial_leaf")
_POSE = ("lamina_angle_rad", "chord_angle_rad", "x_c_m", "y_c_m", "deflection_m")
_MARKER_FLOATS = ("x_px", "y_px", "x_mm", "y_mm")
_MAX_FRAME_IDS = 8  # templates kept per frame_id (a camera sends one)


class _Templates:
    """The three templates of one frame_id."""

    def __init__(self, serialize, names: tuple[str, ...], frame_id: str) -> None:
        n = len(names)
        m = TrackedMarkers(markers=[Marker(name=nm) for nm in names])
        m.header.frame_id = frame_id
        self.markers = CdrTemplate(
            serialize,
            m,
            [f"markers.{i}.{f}" for f in _MARKER_FLOATS for i in range(n)],
            [f"markers.{i}.valid" for i in range(n)],
            f4=[f"markers.{i}.quality" for i in range(n)],
            u4=["dropped_before"],
            u8=["frame_index"],
        )
        leaves = TrackedLeaves()
        leaves.header.frame_id = frame_id
        self.leaves = CdrTemplate(
            serialize,
            leaves,
            [f"{leaf}.{f}" for leaf in ("natural", "artificial") for f in _POSE]
            + ["separation_m"],
            ["natural.valid", "artificial.valid", "separation_valid"],
            u8=["frame_index"],
        )
        js = JointState(name=list(JOINTS), position=[0.0, 0.0])
        js.header.frame_id = frame_id
        self.joints = CdrTemplate(serialize, js, ["position.0", "position.1"])


class ResultSerializer:
    """The per-frame messages of one marker set as bytes for ``Publisher.publish``; serialize
    is rclpy.serialization.serialize_message (the templates' layout comes from it)."""

    def __init__(self, names: tuple[str, ...], serialize) -> None:
        self._names = tuple(names)
        self._serialize = serialize
        self._by_frame: dict[str, _Templates] = {}

    def _get(self, frame_id: str) -> _Templates:
        t = self._by_frame.get(frame_id)
        if t is None:
            if len(self._by_frame) >= _MAX_FRAME_IDS:
                self._by_frame.clear()
            t = self._by_frame[frame_id] = _Templates(self._serialize, self._names, frame_id)
        return t

    def markers(self, r: FrameResult, sec: int, nanosec: int, frame_id: str) -> bytes:
        floats = np.concatenate((r.x_px, r.y_px, r.x_mm, r.y_mm))
        return self._get(frame_id).markers.one(
            sec, nanosec, floats, r.valid, r.quality, (r.dropped_before,), (r.frame_index,)
        )

    def leaves(self, r: FrameResult, sec: int, nanosec: int, frame_id: str) -> bytes:
        nat, art = r.leaves["natural"], r.leaves["artificial"]
        floats = (
            nat.lamina_angle_rad,
            nat.chord_angle_rad,
            nat.x_c_m,
            nat.y_c_m,
            nat.deflection_m,
            art.lamina_angle_rad,
            art.chord_angle_rad,
            art.x_c_m,
            art.y_c_m,
            art.deflection_m,
            r.separation_m,
        )
        bools = (bool(nat.valid), bool(art.valid), bool(r.separation_valid))
        return self._get(frame_id).leaves.one(sec, nanosec, floats, bools, u8=(r.frame_index,))

    def joints(self, r: FrameResult, sec: int, nanosec: int, frame_id: str) -> bytes:
        angles = (r.leaves["natural"].lamina_angle_rad, r.leaves["artificial"].lamina_angle_rad)
        return self._get(frame_id).joints.one(sec, nanosec, angles)
