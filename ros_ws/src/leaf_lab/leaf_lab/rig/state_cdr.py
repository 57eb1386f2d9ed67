"""What the virtual camera takes from a leaf_interfaces/HybridState, read from its CDR bytes.

The camera renders 100 of the world's 500 states per second; deserializing each into a message
object (a HybridState, two LeafStates, their headers and arrays) was the largest single cost of
the node (cProfile on the running node, docs/rig.md) for the five fields it reads: the stamp,
t_model_s and each leaf's phi, theta_e and lamina points. The layout is XCDR1 little endian as
rmw_fastrtps writes it (leaf_lab/compare/raw_state.py reads other fields of it the same way):
the 4-byte encapsulation header, each primitive aligned to its size counted from the end of
that header, strings and sequences as a uint32 count followed by the elements.
tests/ros/leaf_lab/test_rig_state_cdr.py checks it against rclpy's deserialization.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

from leaf_lab.rig.camera_render import LeafPose
from leaf_lab.rig.errors import RigError

_HEAD = struct.Struct("<iII")  # stamp sec, nanosec, frame_id length
_D1 = struct.Struct("<d")
_U32 = struct.Struct("<I")
_PHI_THETA = struct.Struct("<d8xd")  # LeafState: phi_rad, (phi_dot_rad_s), theta_e_rad
_LEAF_FLOATS = 9  # float64 fields of a LeafState before its lamina arrays


class CameraState(NamedTuple):
    stamp_ns: int
    t_model_s: float
    natural: LeafPose
    artificial: LeafPose


def _align(pos: int, size: int) -> int:
    return pos + (-(pos - 4) % size)


def _array(raw: bytes, pos: int) -> tuple[np.ndarray | tuple, int]:
    pos = _align(pos, 4)
    (count,) = _U32.unpack_from(raw, pos)
    pos += 4
    if not count:
        return (), pos
    pos = _align(pos, 8)
    end = pos + 8 * count
    if end > len(raw):
        raise struct.error(f"a lamina array of {count} points runs past the end")
    return np.frombuffer(raw, "<f8", count, pos), end


def _leaf(raw: bytes, pos: int) -> tuple[LeafPose, int]:
    pos = _align(pos, 8)
    phi, theta_e = _PHI_THETA.unpack_from(raw, pos)
    xs, pos = _array(raw, pos + 8 * _LEAF_FLOATS)
    ys, pos = _array(raw, pos)
    return LeafPose(phi, theta_e, xs, ys), pos


def read_camera_state(raw: bytes) -> CameraState:
    """The stamp, model time and both leaves' poses of one serialized HybridState (lamina
    points as read-only views into raw); RigError for bytes that are not one (truncated, or
    not little-endian CDR: the caller deserializes those)."""
    if len(raw) < 16 or raw[0] != 0 or raw[1] != 1:
        raise RigError(f"a world state of {len(raw)} bytes is not little-endian CDR")
    try:
        sec, nanosec, n_frame = _HEAD.unpack_from(raw, 4)
        pos = _align(16 + n_frame, 8)
        (t_model_s,) = _D1.unpack_from(raw, pos)
        natural, pos = _leaf(raw, pos + 8)
        artificial, _ = _leaf(raw, pos)
    except struct.error as e:
        raise RigError(f"a world state of {len(raw)} bytes is truncated: {e}") from e
    return CameraState(sec * 1_000_000_000 + nanosec, t_model_s, natural, artificial)
