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


def status(name: str, level: int, message: str, values: dict[str, object]) -> DiagnosticStatus:
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id="camera",
                            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])


LEVEL = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN,
         "error": DiagnosticStatus.ERROR}
