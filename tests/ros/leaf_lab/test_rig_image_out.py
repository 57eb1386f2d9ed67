"""The virtual camera's serialized images are the bytes rclpy writes for the same Image, and
leaf_tracking's raw intake reads them back."""

import numpy as np
import pytest

from leaf_lab.rig.errors import RigError
from leaf_lab.rig.image_out import ImageSerializer

pytestmark = pytest.mark.ros


@pytest.mark.parametrize(
    ("width", "height", "frame_id"), [(560, 560, "virtual_camera"), (7, 3, ""), (5, 2, "abc")]
)
def test_bytes_equal_rclpy_serialization(width, height, frame_id):
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import Image

    from leaf_tracking.image_cdr import parse_image

    frame = np.random.default_rng(1).integers(0, 256, (height, width), dtype=np.uint8)
    ser = ImageSerializer(width, height, frame_id)
    for sec, nanosec in ((1_765_000_000, 123_456_789), (-3, 999_999_999)):
        raw = ser.serialize(sec, nanosec, frame)
        msg = Image(height=height, width=width, encoding="mono8", step=width)
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        msg.header.frame_id = frame_id
        msg.data = frame.tobytes()
        ref = serialize_message(msg)
        # the same layout: equal length (rclpy may pad the end) and equal bytes but for the
        # alignment padding (after frame_id and after is_bigendian), which Fast CDR leaves
        # uninitialised
        assert len(raw) <= len(ref) < len(raw) + 4
        a, b = bytearray(raw), bytearray(ref[: len(raw)])
        at = 16 + len(frame_id) + 1
        at2 = at + (-(at - 4)) % 4 + 8 + 4 + len("mono8") + 1 + 1
        for lo, hi in ((at, at + (-(at - 4)) % 4), (at2, at2 + (-(at2 - 4)) % 4)):
            a[lo:hi] = b[lo:hi] = bytes(hi - lo)
        assert a == b
        back = deserialize_message(raw, Image)
        assert (back.header.stamp.sec, back.header.stamp.nanosec) == (sec, nanosec)
        assert back.header.frame_id == frame_id and back.encoding == "mono8"
        assert bytes(back.data) == frame.tobytes()
        view = parse_image(raw)
        assert (view.sec, view.nanosec, view.width, view.height) == (sec, nanosec, width, height)
        assert np.array_equal(view.data.reshape(height, width), frame)


def test_a_frame_of_another_size_is_refused():
    ser = ImageSerializer(4, 3, "cam")
    with pytest.raises(RigError, match=r"expected \(3, 4\) uint8"):
        ser.serialize(0, 0, np.zeros((4, 3), np.uint8))
    with pytest.raises(RigError, match="must be >= 1"):
        ImageSerializer(0, 3, "cam")


def test_the_trackers_intake_reads_the_camera_frame_in_place():
    """tracker_node's path (parse_image, image_to_array, to_gray) on the camera's bytes: the
    grey frame it tracks is a view of the bytes rclpy handed over, no copy of the pixels."""
    from leaf_tracking.frames import to_gray
    from leaf_tracking.image_cdr import parse_image
    from leaf_tracking.image_msgs import image_to_array

    frame = np.random.default_rng(2).integers(0, 256, (560, 560), dtype=np.uint8)
    raw = ImageSerializer(560, 560, "virtual_camera").serialize(1, 2, frame)
    gray = to_gray(*image_to_array(parse_image(raw)))
    assert np.array_equal(gray, frame) and gray.flags["C_CONTIGUOUS"]
    assert np.shares_memory(gray, np.frombuffer(raw, np.uint8))
