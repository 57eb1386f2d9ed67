"""sensor_msgs/Image serialized without a message object: the virtual camera's publish path.

Building an Image message per frame costs the Python conversion of its 300 kB data field and a
serialization pass in rclpy; publishing the CDR bytes (rclpy's publish accepts them) costs one
copy of the pixels into the output. The fields before the pixels are fixed for a given size,
encoding and frame_id, so they are a template whose stamp is patched per frame.

Layout (XCDR1 little endian, as rmw_fastrtps writes it and leaf_tracking.image_cdr reads it;
alignment counted from after the 4-byte encapsulation header): header.stamp int32 sec + uint32
nanosec, frame_id string (uint32 length incl. NUL, bytes), height, width uint32, encoding
string, is_bigendian uint8, step uint32, data sequence<uint8> (uint32 length, bytes).
"""

from __future__ import annotations

import struct

import numpy as np

from leaf_lab.rig.errors import RigError

_STAMP = struct.Struct("<iI")


def _string(text: str, pos: int) -> tuple[bytes, int]:
    raw = text.encode("utf-8") + b"\0"
    return struct.pack("<I", len(raw)) + raw, pos + 4 + len(raw)


def _pad(pos: int) -> bytes:
    return b"\0" * ((-(pos - 4)) % 4)


class ImageSerializer:
    """serialize(sec, nanosec, frame) -> the CDR bytes of a mono8 (or other 1-byte) Image."""

    def __init__(self, width: int, height: int, frame_id: str, encoding: str = "mono8") -> None:
        if width < 1 or height < 1:
            raise RigError(f"image {width}x{height}: width and height must be >= 1")
        self.shape = (height, width)
        head = bytearray(b"\x00\x01\x00\x00") + _STAMP.pack(0, 0)
        s, pos = _string(frame_id, len(head))
        head += s
        head += _pad(pos)
        head += struct.pack("<II", height, width)
        s, pos = _string(encoding, len(head))
        head += s + b"\0"  # is_bigendian
        pos += 1
        head += _pad(pos)
        head += struct.pack("<II", width, width * height)  # step, data length
        self._head = head

    def serialize(self, sec: int, nanosec: int, frame: np.ndarray) -> bytes:
        if frame.shape != self.shape or frame.dtype != np.uint8:
            raise RigError(
                f"frame {frame.shape} {frame.dtype}: expected {self.shape} uint8 for this image"
            )
        _STAMP.pack_into(self._head, 4, sec, nanosec)
        return b"".join((self._head, np.ascontiguousarray(frame).data))
