"""The rig's per-message paths that issue 15 changed, old way against new way in one process
(no ROS graph; serialization only): bench/e2e.py prints these ratios before the rig run.

* camera publish: an Image message built and serialized per frame (what rclpy's publish of a
  message does before the middleware) vs rig/image_out.py's CDR bytes from a template;
* camera intake: every 500 Hz world state deserialized vs the stamp read from the bytes and only
  the states that become 100 fps frames deserialized;
* compare tick, 30 s into a run (500 Hz model, 100 fps measurement, 20 Hz ticks): the contact
  transitions recomputed over the whole run per tick vs extended by the new rows
  (compare/incremental.py); everything else of the tick is the same code in both.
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
    from leaf_lab.compare.config import CompareConfig
    from leaf_lab.compare.data import CompareData
    from leaf_lab.compare.window import compute_window, context, window_end

    cfg = CompareConfig()
    rng = np.random.default_rng(1)

    def fill(data, t0, t1):
        for series, rate, noise in ((data.model, 500, 0.0), (data.measured, 100, 5e-5)):
            t = np.arange(np.ceil(t0 * rate), np.ceil(t1 * rate)) / rate
            y = -0.02 + 0.01 * np.cos(2 * np.pi * 0.5 * t)
            gap = np.maximum(0.0, 3e-3 * np.sin(2 * np.pi * 0.5 * t))  # a contact per 2 s
            gap = gap + rng.normal(0, noise, len(t))
            ang = y / 0.06
            for row in zip(t, ang, ang, y, y, gap, ang, np.maximum(gap, 0.0)):
                series.append(*row)

    def ticks(clear: bool) -> float:
        data, spent, n = CompareData(), 0.0, 0
        for k in range(int(run_s * 20)):
            fill(data, k / 20, (k + 1) / 20)
            if clear:  # the old tick: transitions over the whole run
                data.model.derived.clear()
                data.measured.derived.clear()
            t0 = time.perf_counter()
            end = window_end(data, cfg)
            if np.isfinite(end):
                compute_window(data, end, cfg, ctx=context(data, cfg))
            if k >= int(run_s * 20) - 40:  # the last 2 s of ticks
                spent, n = spent + time.perf_counter() - t0, n + 1
        return spent / n

    return ticks(True), ticks(False)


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
