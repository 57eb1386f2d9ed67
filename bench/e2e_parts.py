"""The rig's per-message paths that issue 15 changed, old way against new way in one process
(no ROS graph; serialization only): bench/e2e.py prints these ratios before the rig run.

* camera publish: an Image message built and serialized per frame (what rclpy's publish of a
  message does before the middleware) vs rig/image_out.py's CDR bytes from a template;
* camera intake: every 500 Hz world state deserialized vs the stamp read from the bytes and only
  the states that become 100 fps frames deserialized;
* compare tick, 30 s into a run (500 Hz model, 100 fps measurement, 20 Hz ticks): the old
  estimators and the contact transitions recomputed over the whole run per tick vs the new
  estimators and the transitions extended by the new rows (bench/compare_parts.py).
"""

from __future__ import annotations

import time

import numpy as np


def _best(fn, repeat: int = 5, number: int = 20) -> float:
    """Seconds per call, the best of `repeat` rounds (the least disturbed on a busy machine)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def camera_publish() -> tuple[float, float]:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Image

    from leaf_lab.rig.image_out import ImageSerializer

    frame = np.random.default_rng(0).integers(0, 256, (560, 560), dtype=np.uint8)
    ser = ImageSerializer(560, 560, "virtual_camera")

    def old():
        img = Image(height=560, width=560, encoding="mono8", is_bigendian=0, step=560)
        img.header.frame_id = "virtual_camera"
        img.data = frame.tobytes()
        serialize_message(img)

    return _best(old), _best(lambda: ser.serialize(1, 2, frame))


def camera_intake() -> tuple[float, float]:
    """Per 5 world states (one frame at 100 fps from 500 Hz)."""
    import struct

    from rclpy.serialization import deserialize_message, serialize_message

    from leaf_interfaces.msg import HybridState

    raws = []
    for k in range(5):
        m = HybridState()
        m.header.stamp.sec, m.header.stamp.nanosec = 100, k * 2_000_000
        raws.append(serialize_message(m))
    stamp = struct.Struct("<iI")

    def old():
        for r in raws:
            deserialize_message(r, HybridState)

    def new():
        for k, r in enumerate(raws):
            sec, ns = stamp.unpack_from(r, 4)
            if k == 0:
                deserialize_message(r, HybridState)

    return _best(old, number=200), _best(new, number=200)


def compare_tick(run_s: float = 30.0) -> tuple[float, float]:
    """compare_node's tick, old estimators and whole-run transitions vs new (CPU time):
    bench/compare_parts.py, where the comparison's own bench keeps it."""
    from compare_parts import compare_tick as tick

    return tick(run_s)


def run() -> dict[str, float]:
    out = {}
    for key, fn, unit in (
        ("camera_publish", camera_publish, "per frame"),
        ("camera_intake", camera_intake, "per frame (5 states)"),
        ("compare_tick", compare_tick, "per tick, 30 s into a run"),
    ):
        old, new = fn()
        out[key] = old / new
        print(
            f"{key}: old {old * 1e6:.0f} us, new {new * 1e6:.0f} us {unit}: ratio {old / new:.1f}x"
        )
    return out


if __name__ == "__main__":
    run()
