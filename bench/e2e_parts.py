"""The rig's per-message paths that issue 15 changed, old way against new way in one process
(serialization only, but for the executor's: one subscription fed by a child process):
bench/e2e.py prints these ratios before the rig run.

* camera publish: an Image message built and serialized per frame (what rclpy's publish of a
  message does before the middleware) vs rig/image_out.py's CDR bytes from a template;
* camera intake: every 500 Hz world state deserialized vs the stamp read from the bytes and only
  the states that become 100 fps frames deserialized;
* compare tick, 30 s into a run (500 Hz model, 100 fps measurement, 20 Hz ticks): the old
  estimators and the contact transitions recomputed over the whole run per tick vs the new
  estimators and the transitions extended by the new rows (bench/compare_parts.py);
* executor: the CPU per message of one subscription (HybridState at 2000 msg/s from a child
  process, deserialized as compare_node and the camera take it, and raw as the recorder takes
  it) served by rclpy's SingleThreadedExecutor vs the EventsExecutor (leaf_common.node's
  default), both in this process, alternated; the CPU is this process's (rclpy, the executor
  and the middleware's receive threads), so the ratio is the whole per-message saving.
"""

from __future__ import annotations

import os
import subprocess
import sys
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


_PUBLISHER = """
import sys, time, rclpy
from rclpy.serialization import serialize_message
from leaf_interfaces.msg import HybridState
rate, burst = float(sys.argv[1]), 20
rclpy.init()
node = rclpy.create_node("executor_bench_pub")
pub = node.create_publisher(HybridState, "executor_bench", 1000)
raw = serialize_message(HybridState())
period, t = burst / rate, time.monotonic()
try:
    while rclpy.ok():
        for _ in range(burst):
            pub.publish(raw)
        t += period
        time.sleep(max(0.0, t - time.monotonic()))
except Exception:  # terminated: rclpy's SIGTERM handler shut the context down
    if rclpy.ok():
        raise
"""


def executor(raw: bool, rate: float = 2000.0, seconds: float = 2.0, rounds: int = 2):
    """(single_threaded, events) CPU seconds per message received; see the module doc."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental.events_executor import EventsExecutor

    from leaf_interfaces.msg import HybridState

    domain = 151 + os.getpid() % 50  # outside the tests' 1..100 and bench/e2e.py's 101..150
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    pub = subprocess.Popen([sys.executable, "-c", _PUBLISHER, str(rate)], env=env)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    per = {"single_threaded": [], "events": []}
    try:
        node = rclpy.create_node("executor_bench_sub", context=ctx)
        got = [0]
        node.create_subscription(
            HybridState,
            "executor_bench",
            lambda m: got.__setitem__(0, got[0] + 1),
            1000,
            raw=raw,
        )
        for kind in ["single_threaded", "events"] * (rounds + 1):
            ex = (SingleThreadedExecutor if kind == "single_threaded" else EventsExecutor)(
                context=ctx
            )
            ex.add_node(node)
            t_end = time.monotonic() + 0.3  # the matching / the new executor settles
            while time.monotonic() < t_end:
                ex.spin_once(timeout_sec=0.05)
            n0, c0, t_end = got[0], time.process_time(), time.monotonic() + seconds
            while time.monotonic() < t_end:
                ex.spin_once(timeout_sec=0.05)
            n, cpu = got[0] - n0, time.process_time() - c0
            ex.remove_node(node)
            ex.shutdown(timeout_sec=1.0)
            if n > rate * seconds / 4:  # the first round only warms up discovery
                per[kind].append(cpu / n)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        pub.terminate()
        pub.wait(10)
    if not per["single_threaded"] or not per["events"]:
        raise RuntimeError("executor bench: the subscription received (almost) nothing")
    return min(per["single_threaded"]), min(per["events"])


def run() -> dict[str, float]:
    out = {}
    for key, fn, unit in (
        ("camera_publish", camera_publish, "per frame"),
        ("camera_intake", camera_intake, "per frame (5 states)"),
        ("compare_tick", compare_tick, "per tick, 30 s into a run"),
        ("executor_msg", lambda: executor(False), "per HybridState taken (deserialized)"),
        ("executor_raw", lambda: executor(True), "per HybridState taken raw"),
    ):
        old, new = fn()
        out[key] = old / new
        print(
            f"{key}: old {old * 1e6:.0f} us, new {new * 1e6:.0f} us {unit}: ratio {old / new:.1f}x"
        )
    return out


if __name__ == "__main__":
    run()
