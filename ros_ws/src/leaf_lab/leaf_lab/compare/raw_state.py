"""The fields of a leaf_interfaces/HybridState (and of a TrackedLeaves) the comparison uses,
read from their CDR bytes.

compare_node takes /model/state at 500 Hz; deserializing each into a message object (two
LeafStates, their lamina arrays, strings) cost ~170 us on a loaded machine, 8 % of a core for
fields it reads ten of. The layout is plain XCDR1 as rmw_fastrtps writes it (the virtual camera
reads the stamp the same way): a 4-byte encapsulation header, then each primitive aligned to its
size counted from the end of that header, strings and sequences as a uint32 length followed by
the elements. analyze reads the bag's bytes with this same function, so live and offline take
identical numbers; tests/unit/leaf_lab/compare/test_compare_raw_state.py checks every field
against rclpy's deserialization of real messages (flexible laminae, frame ids of every length
modulo 8, invalid states).
"""

from __future__ import annotations

import struct
from typing import NamedTuple

from leaf_lab.compare.errors import CompareError

_ENCAPSULATION_LE = (0x00, 0x01)  # CDR_LE; big endian is not produced by the middlewares used
_STAMP = struct.Struct("<iII")  # sec, nanosec, frame_id length
_D1 = struct.Struct("<d")
_U32 = struct.Struct("<I")
_LEAF = struct.Struct("<9d")  # LeafState's nine float64 before its lamina arrays
_AFTER_LEAVES = struct.Struct("<3d?")  # gap_m, penetration_rad, contact_force_n, in_contact
_WIND = struct.Struct("<6d3?")  # wind speed/direction, mu, kappa, lamina gaps, 3 bools


class StateFields(NamedTuple):
    """What compare/ingest.py takes from a HybridState (names as in the message)."""

    stamp_ns: int
    frame_id: str
    t_model_s: float
    natural_theta_e_rad: float
    natural_y_c_m: float
    artificial_theta_e_rad: float
    artificial_y_c_m: float
    artificial_phi_rad: float
    gap_m: float
    in_contact: bool
    valid: bool
    invalid_reason: str


def _align(pos: int, size: int) -> int:
    # alignment counts from the byte after the 4-byte encapsulation header
    return pos + (-(pos - 4) % size)


def _leaf(raw: bytes, pos: int) -> tuple[tuple[float, ...], int]:
    pos = _align(pos, 8)
    values = _LEAF.unpack_from(raw, pos)
    pos += _LEAF.size
    for _ in range(2):  # lamina_x_m, lamina_y_m: skipped, not compared
        pos = _align(pos, 4)
        (count,) = _U32.unpack_from(raw, pos)
        pos += 4
        if count:
            pos = _align(pos, 8) + 8 * count
    return values, pos


def read_hybrid_state(raw: bytes) -> StateFields:
    """StateFields of one serialized HybridState; CompareError for bytes that are not one
    (truncated, or not little-endian CDR)."""
    if len(raw) < 16 or (raw[0], raw[1]) != _ENCAPSULATION_LE:
        raise CompareError(
            f"a /model/state message of {len(raw)} bytes is not little-endian CDR "
            f"(encapsulation {raw[:2].hex() if len(raw) >= 2 else 'missing'}, expected 0001)"
        )
    try:
        sec, nanosec, n_frame = _STAMP.unpack_from(raw, 4)
        pos = 16
        frame_id = raw[pos : pos + n_frame - 1].decode() if n_frame else ""
        pos += n_frame
        pos = _align(pos, 8)
        (t_model_s,) = _D1.unpack_from(raw, pos)
        natural, pos = _leaf(raw, pos + 8)
        artificial, pos = _leaf(raw, pos)
        pos = _align(pos, 8)
        gap_m, _, _, in_contact = _AFTER_LEAVES.unpack_from(raw, pos)
        pos = _align(pos + _AFTER_LEAVES.size, 8)
        *_, valid = _WIND.unpack_from(raw, pos)
        pos = _align(pos + _WIND.size, 4)
        (n_reason,) = _U32.unpack_from(raw, pos)
        reason = raw[pos + 4 : pos + 4 + n_reason - 1].decode() if n_reason else ""
        if pos + 4 + n_reason > len(raw):
            raise struct.error("invalid_reason runs past the end")
    except (struct.error, UnicodeDecodeError) as e:
        raise CompareError(f"a /model/state message of {len(raw)} bytes is truncated: {e}") from e
    return StateFields(
        sec * 1_000_000_000 + nanosec,
        frame_id,
        t_model_s,
        natural[2],
        natural[4],
        artificial[2],
        artificial[4],
        artificial[0],
        gap_m,
        in_contact,
        valid,
        reason,
    )


class PoseFields(NamedTuple):
    """A leaf_interfaces/LeafPose (names as in the message)."""

    valid: bool
    lamina_angle_rad: float
    chord_angle_rad: float
    x_c_m: float
    y_c_m: float
    deflection_m: float


class LeavesFields(NamedTuple):
    """A leaf_interfaces/TrackedLeaves (names as in the message; the stamp in nanoseconds)."""

    stamp_ns: int
    frame_index: int
    natural: PoseFields
    artificial: PoseFields
    separation_m: float
    separation_valid: bool


_U64 = struct.Struct("<Q")
_POSE = struct.Struct("<5d")


def _pose(raw: bytes, pos: int) -> tuple[PoseFields, int]:
    valid = raw[pos] != 0
    pos = _align(pos + 1, 8)
    return PoseFields(valid, *_POSE.unpack_from(raw, pos)), pos + _POSE.size


def read_tracked_leaves(raw: bytes) -> LeavesFields:
    """LeavesFields of one serialized TrackedLeaves (/tracking/leaves, 100-900 per second:
    deserializing each cost ~55 us for the eleven numbers taken); CompareError for bytes that
    are not one."""
    if len(raw) < 16 or (raw[0], raw[1]) != _ENCAPSULATION_LE:
        raise CompareError(
            f"a /tracking/leaves message of {len(raw)} bytes is not little-endian CDR "
            f"(encapsulation {raw[:2].hex() if len(raw) >= 2 else 'missing'}, expected 0001)"
        )
    try:
        sec, nanosec, n_frame = _STAMP.unpack_from(raw, 4)
        pos = _align(16 + n_frame, 8)
        (frame_index,) = _U64.unpack_from(raw, pos)
        natural, pos = _pose(raw, pos + 8)
        artificial, pos = _pose(raw, pos)
        pos = _align(pos, 8)
        (separation_m,) = _D1.unpack_from(raw, pos)
        if pos + 9 > len(raw):
            raise struct.error("separation_valid runs past the end")
        separation_valid = raw[pos + 8] != 0
    except (struct.error, IndexError) as e:
        raise CompareError(
            f"a /tracking/leaves message of {len(raw)} bytes is truncated: {e}"
        ) from e
    return LeavesFields(
        sec * 1_000_000_000 + nanosec,
        frame_index,
        natural,
        artificial,
        separation_m,
        separation_valid,
    )


def fields_of(msg) -> StateFields:
    """The same fields from a deserialized HybridState (tests, and callers holding messages)."""
    n, a = msg.natural, msg.artificial
    return StateFields(
        msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec,
        getattr(msg.header, "frame_id", ""),
        msg.t_model_s,
        n.theta_e_rad,
        n.y_c_m,
        a.theta_e_rad,
        a.y_c_m,
        a.phi_rad,
        msg.gap_m,
        bool(msg.in_contact),
        bool(getattr(msg, "valid", True)),
        getattr(msg, "invalid_reason", ""),
    )
