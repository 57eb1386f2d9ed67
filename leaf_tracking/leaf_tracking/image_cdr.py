"""sensor_msgs/Image straight from its serialized CDR bytes (a raw subscription) to a numpy view of
the pixels: no message object, no copy of the pixel data. At 900 fps this saves the
deserialisation and the Python conversion of every frame (~60 us each here).

Layout (XCDR1, as rmw_fastrtps writes it; alignment counted from after the 4-byte header):
encapsulation (0x00 0x01 little / 0x00 0x00 big endian, 2 option bytes), header.stamp int32 sec
+ uint32 nanosec, frame_id string (uint32 length incl. NUL, bytes), height uint32, width uint32,
encoding string, is_bigendian uint8, step uint32, data sequence<uint8> (uint32 length, bytes).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from .errors import TrackingError

_LITTLE, _BIG = b"\x00\x01", b"\x00\x00"


@dataclass(frozen=True)
class ImageView:
    """The fields of a sensor_msgs/Image; data is a read-only uint8 view into the buffer."""

    sec: int
    nanosec: int
    frame_id: str
    height: int
    width: int
    encoding: str
    is_bigendian: int
    step: int
    data: np.ndarray


def parse_image(buf: bytes | memoryview) -> ImageView:
    """Raises TrackingError saying which field does not fit in the buffer."""
    n = len(buf)
    if n < 4 or bytes(buf[:2]) not in (_LITTLE, _BIG):
        raise TrackingError(
            f"serialized image: {n} bytes without a CDR encapsulation header "
            f"(starts {bytes(buf[:4]).hex() or 'empty'})"
        )
    order = "<" if bytes(buf[:2]) == _LITTLE else ">"
    u32 = struct.Struct(order + "I")
    pos = 4

    def take_u32(field: str) -> int:
        nonlocal pos
        pos = 4 + ((pos - 4 + 3) & ~3)
        if pos + 4 > n:
            raise TrackingError(f"serialized image: truncated at {field} ({n} bytes)")
        v = u32.unpack_from(buf, pos)[0]
        pos += 4
        return v

    def take_str(field: str) -> str:
        nonlocal pos
        size = take_u32(field)
        if size == 0:
            return ""
        if pos + size > n:
            raise TrackingError(
                f"serialized image: {field} of {size} bytes does not fit in {n} bytes"
            )
        s = bytes(buf[pos : pos + size - 1]).decode("utf-8", "replace")
        pos += size
        return s

    sec = take_u32("header.stamp.sec")
    sec = sec - (1 << 32) if sec >= 1 << 31 else sec
    nanosec = take_u32("header.stamp.nanosec")
    frame_id = take_str("header.frame_id")
    height = take_u32("height")
    width = take_u32("width")
    encoding = take_str("encoding")
    if pos + 1 > n:
        raise TrackingError(f"serialized image: truncated at is_bigendian ({n} bytes)")
    is_bigendian = buf[pos]
    pos += 1
    step = take_u32("step")
    size = take_u32("data")
    if pos + size > n:
        raise TrackingError(
            f"serialized image {width}x{height} {encoding}: data of {size} bytes "
            f"does not fit in {n} bytes"
        )
    data = np.frombuffer(buf, np.uint8, size, pos)
    return ImageView(sec, nanosec, frame_id, height, width, encoding, is_bigendian, step, data)
