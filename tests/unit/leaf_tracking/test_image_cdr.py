"""image_cdr.parse_image on hand-built CDR (no ROS): every frame_id / encoding length (the
alignment of the fields after them), both byte orders, and truncated buffers, which give a
TrackingError naming the field."""

import struct

import numpy as np
import pytest

from leaf_tracking.errors import TrackingError
from leaf_tracking.image_cdr import parse_image


def cdr_string(s: str, e: str) -> bytes:
    b = s.encode() + b"\0"
    return struct.pack(e + "I", len(b)) + b


def build(frame_id, encoding, h, w, step, data, big=False, sec=12, nanosec=345):
    """CDR of a sensor_msgs/Image written field by field (alignment from after the header)."""
    e = ">" if big else "<"
    out = bytearray(b"\x00\x00\x00\x00" if big else b"\x00\x01\x00\x00")

    def pad():
        out.extend(b"\0" * (-(len(out) - 4) % 4))

    out += struct.pack(e + "iI", sec, nanosec)
    out += cdr_string(frame_id, e)
    pad()
    out += struct.pack(e + "II", h, w)
    out += cdr_string(encoding, e)
    out += bytes([1 if big else 0])
    pad()
    out += struct.pack(e + "I", step)
    out += struct.pack(e + "I", len(data)) + data
    return bytes(out)


@pytest.mark.parametrize("frame_id", ["", "c", "ca", "cam", "came", "camera_link"])
@pytest.mark.parametrize("encoding", ["mono8", "16UC1", "bgra8"])
def test_fields_after_every_alignment(frame_id, encoding):
    data = bytes(range(7 * 3 * 2))
    v = parse_image(build(frame_id, encoding, 3, 7, 14, data, sec=-5, nanosec=999_999_999))
    assert (v.frame_id, v.encoding, v.height, v.width, v.step) == (frame_id, encoding, 3, 7, 14)
    assert (v.sec, v.nanosec, v.is_bigendian) == (-5, 999_999_999, 0)
    assert v.data.dtype == np.uint8 and v.data.tobytes() == data
    assert not v.data.flags.writeable  # a view into the buffer, not a copy


def test_big_endian_encapsulation():
    v = parse_image(build("cam", "mono16", 2, 2, 4, bytes(8), big=True, sec=7, nanosec=8))
    assert (v.sec, v.nanosec, v.width, v.step, v.is_bigendian) == (7, 8, 2, 4, 1)


def test_truncated_and_foreign_buffers_name_the_field():
    good = build("cam", "mono8", 4, 4, 4, bytes(16))
    with pytest.raises(TrackingError, match="data of 16 bytes does not fit"):
        parse_image(good[:-1])
    with pytest.raises(TrackingError, match="truncated at height"):
        parse_image(good[:20])
    with pytest.raises(TrackingError, match="encapsulation header"):
        parse_image(b"\x07\x07" + good[2:])
    with pytest.raises(TrackingError, match="encapsulation header"):
        parse_image(b"")
