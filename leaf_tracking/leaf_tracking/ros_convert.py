"""Core results -> leaf_interfaces / sensor_msgs / diagnostic_msgs messages (node side)."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from sensor_msgs.msg import JointState

from leaf_interfaces.msg import LeafPose, Marker, TrackedLeaves, TrackedMarkers

from .session import FrameResult

JOINTS = ("natural_leaf", "artificial_leaf")


def markers_msg(r: FrameResult, header) -> TrackedMarkers:
    msg = TrackedMarkers(header=header, frame_index=int(r.frame_index),
                         dropped_before=int(r.dropped_before))
    msg.markers = [Marker(name=n, x_px=float(r.x_px[i]), y_px=float(r.y_px[i]),
                          x_mm=float(r.x_mm[i]), y_mm=float(r.y_mm[i]),
                          quality=float(r.quality[i]), valid=bool(r.valid[i]))
                   for i, n in enumerate(r.names)]
    return msg


def _pose(p) -> LeafPose:
    return LeafPose(valid=p.valid, lamina_angle_rad=p.lamina_angle_rad,
                    chord_angle_rad=p.chord_angle_rad, x_c_m=p.x_c_m, y_c_m=p.y_c_m,
                    deflection_m=p.deflection_m)


def leaves_msg(r: FrameResult, header) -> TrackedLeaves:
    return TrackedLeaves(header=header, frame_index=int(r.frame_index),
                         natural=_pose(r.leaves["natural"]),
                         artificial=_pose(r.leaves["artificial"]),
                         separation_m=float(r.separation_m),
                         separation_valid=bool(r.separation_valid))


def joint_msg(r: FrameResult, header) -> JointState:
    """position = lamina angle [rad] (NaN while a leaf is invalid), as sim_node's JointState."""
    return JointState(header=header, name=list(JOINTS),
                      position=[float(r.leaves["natural"].lamina_angle_rad),
                                float(r.leaves["artificial"].lamina_angle_rad)])


class ResultMessages:
    """The three per-frame messages of one marker set, built once and refilled for every frame:
    rosidl constructors build a default sub-message for every field, even a given one (four
    Headers per frame with markers_msg/leaves_msg/joint_msg), and rclpy's publish converts the
    message before it returns, so refilling one object is safe. Same content as the functions
    above."""

    def __init__(self, names: tuple[str, ...]) -> None:
        self.markers = TrackedMarkers(markers=[Marker(name=n) for n in names])
        self.leaves = TrackedLeaves()
        self.joints = JointState(name=list(JOINTS))

    def fill_markers(self, r: FrameResult, header) -> TrackedMarkers:
        m = self.markers
        m.header, m.frame_index, m.dropped_before = header, int(r.frame_index), \
            int(r.dropped_before)
        for mk, x, y, xm, ym, q, ok in zip(m.markers, r.x_px.tolist(), r.y_px.tolist(),
                                          r.x_mm.tolist(), r.y_mm.tolist(),
                                          r.quality.tolist(), r.valid.tolist()):
            mk.x_px, mk.y_px, mk.x_mm, mk.y_mm, mk.quality, mk.valid = x, y, xm, ym, q, bool(ok)
        return m

    def fill_leaves(self, r: FrameResult, header) -> TrackedLeaves:
        m = self.leaves
        m.header, m.frame_index = header, int(r.frame_index)
        for pose, p in ((m.natural, r.leaves["natural"]), (m.artificial, r.leaves["artificial"])):
            pose.valid, pose.lamina_angle_rad, pose.chord_angle_rad = \
                bool(p.valid), float(p.lamina_angle_rad), float(p.chord_angle_rad)
            pose.x_c_m, pose.y_c_m, pose.deflection_m = \
                float(p.x_c_m), float(p.y_c_m), float(p.deflection_m)
        m.separation_m, m.separation_valid = float(r.separation_m), bool(r.separation_valid)
        return m

    def fill_joints(self, r: FrameResult, header) -> JointState:
        m = self.joints
        m.header = header
        m.position = [float(r.leaves["natural"].lamina_angle_rad),
                      float(r.leaves["artificial"].lamina_angle_rad)]
        return m


def status(name: str, level: int, message: str, values: dict[str, object]) -> DiagnosticStatus:
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id="camera",
                            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])


LEVEL = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN,
         "error": DiagnosticStatus.ERROR}
