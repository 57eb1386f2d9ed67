"""sensor_msgs/Image <-> numpy for the nodes (not core: it touches message types)."""

from __future__ import annotations

import numpy as np
from sensor_msgs.msg import Image

from .errors import TrackingError
from .image_cdr import ImageView

SUPPORTED = ("mono8", "8UC1", "mono16", "16UC1", "rgb8", "bgr8", "rgba8", "bgra8")
_LAYOUT = {
    "mono8": (np.uint8, 1, "bgr"),
    "8UC1": (np.uint8, 1, "bgr"),
    "mono16": (np.uint16, 1, "bgr"),
    "16UC1": (np.uint16, 1, "bgr"),
    "rgb8": (np.uint8, 3, "rgb"),
    "bgr8": (np.uint8, 3, "bgr"),
    "rgba8": (np.uint8, 4, "rgb"),
    "bgra8": (np.uint8, 4, "bgr"),
}


def image_to_array(msg: Image | ImageView) -> tuple[np.ndarray, str]:
    """(frame, channel order). Raises TrackingError naming the encoding when unsupported or
    when the buffer does not match width/height/step. A view of msg.data where the layout allows
    (8-bit, or 16-bit in native byte order)."""
    lay = _LAYOUT.get(msg.encoding)
    if lay is None:
        raise TrackingError(
            f"image encoding {msg.encoding!r} is not supported; supported are "
            f"{', '.join(SUPPORTED)}"
        )
    dtype, ch, order = lay
    item = np.dtype(dtype).itemsize
    row = msg.width * ch * item
    if msg.width < 1 or msg.height < 1 or msg.step < row or len(msg.data) < msg.step * msg.height:
        raise TrackingError(
            f"image {msg.width}x{msg.height} {msg.encoding}: step {msg.step} and "
            f"{len(msg.data)} data bytes do not hold the frame"
        )
    buf = np.frombuffer(msg.data, np.uint8, msg.step * msg.height).reshape(msg.height, msg.step)
    buf = buf[:, :row]
    dt = np.dtype(dtype).newbyteorder(">" if msg.is_bigendian else "<") if item > 1 else dtype
    arr = np.ascontiguousarray(buf).view(dt).reshape(msg.height, msg.width, ch)
    if item > 1 and arr.dtype.byteorder not in ("=", "|") and not arr.dtype.isnative:
        arr = arr.astype(arr.dtype.newbyteorder("="))
    return (arr[:, :, 0] if ch == 1 else arr), order


def array_to_image(frame: np.ndarray, stamp, frame_id: str) -> Image:
    """mono8 / mono16 for 2-D uint8 / uint16 frames, bgr8 for 3-channel uint8 frames."""
    if frame.ndim == 2 and frame.dtype == np.uint8:
        enc, ch = "mono8", 1
    elif frame.ndim == 2 and frame.dtype == np.uint16:
        enc, ch = "mono16", 1
    elif frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8:
        enc, ch = "bgr8", 3
    else:
        raise TrackingError(
            f"frame {frame.shape} {frame.dtype}: publishable are 2-D uint8, "
            "2-D uint16 and 3-channel uint8 (BGR)"
        )
    frame = np.ascontiguousarray(frame)
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(frame.shape[0]), int(frame.shape[1])
    msg.encoding = enc
    msg.is_bigendian = 0
    msg.step = msg.width * ch * frame.dtype.itemsize
    msg.data = frame.tobytes()
    return msg
