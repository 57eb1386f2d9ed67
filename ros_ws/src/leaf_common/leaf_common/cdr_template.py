"""Serialized (CDR) messages filled from a template by byte offset, without message objects.

rclpy's ``Publisher.publish(msg)`` converts a Python message object field by field into its C
struct and serializes it (~50 us for a small message, more for the sequences of a
TrackedMarkers); ``publish(bytes)`` sends the bytes as they are. A template is one message
serialized once with a distinct sentinel in every field that changes, so the offset of each
field is found in the bytes rather than computed: the layout follows the message definition
and the serializer (Fast CDR's alignment), and a field whose value changes the message's
length (a string, a sequence's size) is part of the template's key, not a filled field.

Used by leaf_sim (the sims' HybridState / JointState, many per batch: ``fill``) and
leaf_tracking (the tracker's three messages per frame: ``one``). No rclpy here: ``serialize``
is rclpy.serialization.serialize_message, passed in.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence

import numpy as np

_SEC, _NSEC = 0x7A5C3E11, 0x3B6D2F13  # stamp sentinels (distinct 4-byte patterns)


def _sentinel(k: int) -> float:
    return -1.2345678901234e300 * (1.0 + 1e-3 * (k + 1))


def _sentinel_f4(k: int) -> float:
    # exactly representable in float32, so the serialized bytes are those of struct.pack('<f')
    return float(np.float32(-1.2345678e37 * (1.0 + 1e-2 * (k + 1))))


def _sentinel_u4(k: int) -> int:
    return 0x5E3A7C00 + 0x01010101 * (k + 1)


def _sentinel_u8(k: int) -> int:
    return 0x6B2D4F1A3C5E7091 + 0x0101010101010101 * (k + 1)


def _set(msg, path: str, value) -> None:
    """Set a field by a dotted path; a number is an array/sequence element (markers.2.x_px)."""
    *head, last = path.split(".")
    obj = msg
    for part in head:
        obj = obj[int(part)] if part.isdigit() else getattr(obj, part)
    if last.isdigit():  # an array element: position.0
        obj[int(last)] = value
    else:
        setattr(obj, last, value)


def _byte_index(offsets: np.ndarray, width: int) -> np.ndarray:
    return (np.asarray(offsets, dtype=np.int64)[:, None] + np.arange(width)).reshape(-1)


class CdrTemplate:
    """One serialized message with the byte offset of each field to fill.

    floats: float64 fields; bools: bool fields; f4 / u4 / u8: float32, uint32, uint64 fields
    (dotted paths, in the order their values are given). The header stamp is always filled.
    """

    def __init__(
        self,
        serialize: Callable,
        msg,
        floats: Sequence[str] = (),
        bools: Sequence[str] = (),
        *,
        f4: Sequence[str] = (),
        u4: Sequence[str] = (),
        u8: Sequence[str] = (),
    ) -> None:
        for k, path in enumerate(floats):
            _set(msg, path, _sentinel(k))
        for k, path in enumerate(f4):
            _set(msg, path, _sentinel_f4(k))
        for k, path in enumerate(u4):
            _set(msg, path, _sentinel_u4(k))
        for k, path in enumerate(u8):
            _set(msg, path, _sentinel_u8(k))
        msg.header.stamp.sec, msg.header.stamp.nanosec = _SEC, _NSEC
        for path in bools:
            _set(msg, path, False)
        base = bytes(serialize(msg))
        if base[:2] != b"\x00\x01":  # CDR little endian: the fill below writes '<' values
            raise ValueError(f"unexpected CDR encapsulation {base[:4]!r}")

        def find(pattern: bytes, what: str) -> int:
            if base.count(pattern) != 1:
                raise ValueError(f"template: field {what} not found exactly once")
            return base.find(pattern)

        def offsets(paths, fmt, sentinel) -> np.ndarray:
            return np.array(
                [find(struct.pack(fmt, sentinel(k)), p) for k, p in enumerate(paths)],
                dtype=np.int64,
            )

        self.float_off = offsets(floats, "<d", _sentinel)
        self.f4_off = offsets(f4, "<f", _sentinel_f4)
        self.u4_off = offsets(u4, "<I", _sentinel_u4)
        self.u8_off = offsets(u8, "<Q", _sentinel_u8)
        self.sec_off = find(struct.pack("<i", _SEC), "stamp.sec")
        self.nsec_off = find(struct.pack("<I", _NSEC), "stamp.nanosec")
        self.bool_off = []
        for path in bools:
            # Fast CDR leaves alignment padding uninitialised, so two serialisations may differ
            # in padding bytes too: the field is the one byte that is 0 with False and 1 with
            # True in every one of a few independent pairs.
            cands: set[int] | None = None
            for _ in range(4):
                _set(msg, path, False)
                off = bytes(serialize(msg))
                _set(msg, path, True)
                on = bytes(serialize(msg))
                _set(msg, path, False)
                if len(on) != len(off) or len(off) != len(base):
                    raise ValueError(f"template: bool field {path} changes the message length")
                hits = {i for i, (a, b) in enumerate(zip(off, on)) if a == 0 and b == 1}
                cands = hits if cands is None else cands & hits
            diff = sorted(cands or ())
            if len(diff) != 1:
                raise ValueError(f"template: bool field {path} not located")
            self.bool_off.append(diff[0])
        self.base = np.frombuffer(base, dtype=np.uint8)
        # every byte of every field of a kind as one index: a message (or a batch) is filled
        # by one assignment per kind, not one per field (issue 15)
        self._float_idx = _byte_index(self.float_off, 8)
        self._f4_idx = _byte_index(self.f4_off, 4)
        self._u4_idx = _byte_index(self.u4_off, 4)
        self._u8_idx = _byte_index(self.u8_off, 8)
        self._stamp_idx = np.concatenate(
            [
                np.arange(self.sec_off, self.sec_off + 4),
                np.arange(self.nsec_off, self.nsec_off + 4),
            ]
        )
        self._bool_idx = np.array(self.bool_off, dtype=np.int64)

    def fill(self, stamps_ns: np.ndarray, floats: np.ndarray, bools: np.ndarray) -> list[bytes]:
        """A batch: floats (N, len(floats)) and bools (N, len(bools)) in template order."""
        n, size = stamps_ns.size, self.base.size
        buf = np.tile(self.base, (n, 1))
        sec, nsec = np.divmod(stamps_ns, 1_000_000_000)
        st = np.empty((n, 2), dtype="<u4")
        st[:, 0] = sec.astype("<i4").view("<u4")
        st[:, 1] = nsec
        buf[:, self._stamp_idx] = st.view(np.uint8)
        buf[:, self._float_idx] = np.ascontiguousarray(floats, dtype="<f8").view(np.uint8)
        if self._bool_idx.size:
            buf[:, self._bool_idx] = bools
        raw = buf.tobytes()
        return [raw[i * size : (i + 1) * size] for i in range(n)]

    def one(self, sec: int, nanosec: int, floats=(), bools=(), f4=(), u4=(), u8=()) -> bytes:
        """One message: each argument a sequence (or 1-D array) in template order."""
        buf = self.base.copy()
        buf[self._stamp_idx] = np.array([sec & 0xFFFFFFFF, nanosec], dtype="<u4").view(np.uint8)
        if self._float_idx.size:
            buf[self._float_idx] = np.asarray(floats, dtype="<f8").view(np.uint8)
        if self._f4_idx.size:
            buf[self._f4_idx] = np.asarray(f4, dtype="<f4").view(np.uint8)
        if self._u4_idx.size:
            buf[self._u4_idx] = np.asarray(u4, dtype="<u4").view(np.uint8)
        if self._u8_idx.size:
            buf[self._u8_idx] = np.asarray(u8, dtype="<u8").view(np.uint8)
        if self._bool_idx.size:
            buf[self._bool_idx] = np.asarray(bools, dtype=bool)
        return buf.tobytes()
