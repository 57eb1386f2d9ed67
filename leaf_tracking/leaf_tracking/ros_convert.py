"""Core results -> leaf_interfaces / sensor_msgs / diagnostic_msgs messages (node side)."""

from __future__ import annotations

from sensor_msgs.msg import JointState

from leaf_interfaces.msg import Marker, TrackedLeaves, TrackedMarkers

from .session import FrameResult

JOINTS = ("natural_leaf", "artificial_leaf")


class ResultMessages:
    """The three per-frame messages of one marker set, built once and refilled for every frame:
    rosidl constructors build a default sub-message for every field, even a given one (four
    Headers per frame when built anew), and rclpy's publish converts the message before it
    returns, so refilling one object is safe. JointState.position = lamina angle [rad] (NaN
    while a leaf is invalid), as sim_node's JointState."""

    def __init__(self, names: tuple[str, ...]) -> None:
        self.markers = TrackedMarkers(markers=[Marker(name=n) for n in names])
        self.leaves = TrackedLeaves()
        self.joints = JointState(name=list(JOINTS))

    def fill_markers(self, r: FrameResult, header) -> TrackedMarkers:
        m = self.markers
        m.header, m.frame_index, m.dropped_before = (
            header,
            int(r.frame_index),
            int(r.dropped_before),
        )
        for mk, x, y, xm, ym, q, ok in zip(
            m.markers,
            r.x_px.tolist(),
            r.y_px.tolist(),
            r.x_mm.tolist(),
            r.y_mm.tolist(),
            r.quality.tolist(),
            r.valid.tolist(),
        ):
            mk.x_px, mk.y_px, mk.x_mm, mk.y_mm, mk.quality, mk.valid = x, y, xm, ym, q, bool(ok)
        return m

    def fill_leaves(self, r: FrameResult, header) -> TrackedLeaves:
        m = self.leaves
        m.header, m.frame_index = header, int(r.frame_index)
        for pose, p in ((m.natural, r.leaves["natural"]), (m.artificial, r.leaves["artificial"])):
            pose.valid, pose.lamina_angle_rad, pose.chord_angle_rad = (
                bool(p.valid),
                float(p.lamina_angle_rad),
                float(p.chord_angle_rad),
            )
            pose.x_c_m, pose.y_c_m, pose.deflection_m = (
                float(p.x_c_m),
                float(p.y_c_m),
                float(p.deflection_m),
            )
        m.separation_m, m.separation_valid = float(r.separation_m), bool(r.separation_valid)
        return m

    def fill_joints(self, r: FrameResult, header) -> JointState:
        m = self.joints
        m.header = header
        m.position = [
            float(r.leaves["natural"].lamina_angle_rad),
            float(r.leaves["artificial"].lamina_angle_rad),
        ]
        return m
