"""sensor_msgs/Image <-> numpy without a ROS graph: padding (step > width), endianness,
unsupported encodings and truncated buffers give TrackingError naming the encoding/size."""

import numpy as np
import pytest
from sensor_msgs.msg import Image

from leaf_tracking.errors import TrackingError
from leaf_tracking.image_msgs import array_to_image, image_to_array


def test_round_trip_and_padding():
    g = np.arange(12 * 10, dtype=np.uint16).reshape(12, 10) * 300
    m = array_to_image(g, Image().header.stamp, "cam")
    assert m.encoding == "mono16" and m.step == 20
    back, order = image_to_array(m)
    assert back.dtype == np.uint16 and np.array_equal(back, g)
    padded = np.zeros((12, 16), np.uint8)  # 10 px rows padded to 16 bytes
    padded[:, :10] = np.arange(120, dtype=np.uint8).reshape(12, 10)
    m = Image(height=12, width=10, encoding="mono8", step=16, data=padded.tobytes())
    back, _ = image_to_array(m)
    assert np.array_equal(back, padded[:, :10])
    big = Image(
        height=12,
        width=10,
        encoding="mono16",
        step=20,
        is_bigendian=1,
        data=g.astype(">u2").tobytes(),
    )
    assert np.array_equal(image_to_array(big)[0], g)
    rgb = Image(height=2, width=2, encoding="rgb8", step=6, data=bytes(range(12)))
    arr, order = image_to_array(rgb)
    assert arr.shape == (2, 2, 3) and order == "rgb"


def test_bad_images_name_the_problem():
    with pytest.raises(TrackingError, match="'yuv422' is not supported"):
        image_to_array(Image(height=2, width=2, encoding="yuv422", step=4, data=bytes(8)))
    with pytest.raises(TrackingError, match="do not hold the frame"):
        image_to_array(Image(height=4, width=4, encoding="mono8", step=4, data=bytes(8)))
    with pytest.raises(TrackingError, match="publishable are"):
        array_to_image(np.zeros((4, 4), np.float32), Image().header.stamp, "cam")


@pytest.mark.parametrize("frame_id", ["", "c", "ca", "cam", "camera", "optical_frame_7"])
def test_parse_image_matches_rclpy_serialization(frame_id):
    """image_cdr.parse_image against rclpy's own CDR for every supported encoding, odd
    frame_id lengths (alignment of what follows) and padded rows."""
    from rclpy.serialization import serialize_message

    from leaf_tracking.image_cdr import parse_image
    from leaf_tracking.image_msgs import _LAYOUT, SUPPORTED

    rng = np.random.default_rng(len(frame_id))
    for enc in SUPPORTED:
        dtype, ch, _ = _LAYOUT[enc]
        for big in (0, 1) if np.dtype(dtype).itemsize > 1 else (0,):
            pix = rng.integers(0, 60000 if dtype == np.uint16 else 255, (5, 7, ch)).astype(dtype)
            row = pix[0].nbytes
            rows = np.zeros((5, row + 3), np.uint8)  # 3 padding bytes per row
            rows[:, :row] = (
                pix.astype(pix.dtype.newbyteorder(">") if big else pix.dtype)
                .view(np.uint8)
                .reshape(5, row)
            )
            msg = Image(
                height=5,
                width=7,
                encoding=enc,
                is_bigendian=big,
                step=row + 3,
                data=rows.tobytes(),
            )
            msg.header.frame_id = frame_id
            msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_123, 987_654_321
            v = parse_image(serialize_message(msg))
            assert (v.frame_id, v.encoding, v.height, v.width, v.step, v.is_bigendian) == (
                frame_id,
                enc,
                5,
                7,
                row + 3,
                big,
            )
            assert (v.sec, v.nanosec) == (1_700_000_123, 987_654_321)
            assert v.data.tobytes() == bytes(msg.data)
            arr, order = image_to_array(v)
            ref, ref_order = image_to_array(msg)
            assert order == ref_order and arr.dtype == ref.dtype
            assert np.array_equal(arr, pix[:, :, 0] if ch == 1 else pix)
            assert np.array_equal(arr, ref)
