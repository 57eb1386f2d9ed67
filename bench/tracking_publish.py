"""Benchmark of tracker_node's per-frame publishing (issue 15: the tracker's CPU in the rig).

In one process, on a private ROS_DOMAIN_ID, with a subscriber process on the three result
topics (as the rig's recorder and compare_node are): the CPU time (this thread's,
``time.thread_time``: rclpy's conversion, the DDS write, the Python around it) per tracked frame
of what tracker_node does after tracking a frame, old against new, alternating in rounds:

* old (main before issue 15's session 7): a std_msgs Header built per frame, the three result
  messages refilled as Python objects (``ResultMessages`` below, as it was) and published,
  /tracking/joint_states with every frame (``joint_states_every_n`` 1);
* templates: the same three messages per frame as CDR bytes filled from templates
  (leaf_tracking.ros_convert.ResultSerializer);
* new: templates, and /tracking/joint_states at ``joint_states_rate_hz`` 50 of 100 fps.

The FrameResults are real (a TrackingSession on synthetic frames with six markers).

    python bench/tracking_publish.py [--frames 3000] [--rounds 3]

Last line: BENCH tracking_publish old_us=... templates_us=... new_us=... ratio_templates=...
ratio=... (ratios old / that, medians of the rounds' ratios).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import machine  # bench/machine.py: states the CPU and the load before the run

ROOT = Path(__file__).resolve().parent.parent
TOPICS = ("/tracking/markers", "/tracking/leaves", "/tracking/joint_states")


def subscriber() -> None:
    """A raw subscriber to the three topics until killed (the other side of the DDS writes)."""
    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from leaf_common.node import qos
    from leaf_interfaces.msg import TrackedLeaves, TrackedMarkers

    rclpy.init()
    node = Node("bench_tracking_sub")
    for topic, cls in zip(TOPICS, (TrackedMarkers, TrackedLeaves, JointState)):
        node.create_subscription(cls, topic, lambda _m: None, qos.STATE, raw=True)
    print("ready", flush=True)
    rclpy.spin(node)


class OldMessages:
    """leaf_tracking.ros_convert.ResultMessages as it was before the templates: the messages
    built once and refilled for every frame, published as objects."""

    def __init__(self, names) -> None:
        from sensor_msgs.msg import JointState

        from leaf_interfaces.msg import Marker, TrackedLeaves, TrackedMarkers

        self.markers = TrackedMarkers(markers=[Marker(name=n) for n in names])
        self.leaves = TrackedLeaves()
        self.joints = JointState(name=["natural_leaf", "artificial_leaf"])

    def fill_markers(self, r, header):
        m = self.markers
        m.header, m.frame_index, m.dropped_before = (
            header,
            int(r.frame_index),
            int(r.dropped_before),
        )
        for mk, x, y, xm, ym, q, ok in zip(
            m.markers,
            r.x_px.tolist(),
            r.y_px.tolist(),
            r.x_mm.tolist(),
            r.y_mm.tolist(),
            r.quality.tolist(),
            r.valid.tolist(),
        ):
            mk.x_px, mk.y_px, mk.x_mm, mk.y_mm, mk.quality, mk.valid = x, y, xm, ym, q, bool(ok)
        return m

    def fill_leaves(self, r, header):
        m = self.leaves
        m.header, m.frame_index = header, int(r.frame_index)
        for pose, p in ((m.natural, r.leaves["natural"]), (m.artificial, r.leaves["artificial"])):
            pose.valid, pose.lamina_angle_rad, pose.chord_angle_rad = (
                bool(p.valid),
                float(p.lamina_angle_rad),
                float(p.chord_angle_rad),
            )
            pose.x_c_m, pose.y_c_m, pose.deflection_m = (
                float(p.x_c_m),
                float(p.y_c_m),
                float(p.deflection_m),
            )
        m.separation_m, m.separation_valid = float(r.separation_m), bool(r.separation_valid)
        return m

    def fill_joints(self, r, header):
        m = self.joints
        m.header = header
        m.position = [
            float(r.leaves["natural"].lamina_angle_rad),
            float(r.leaves["artificial"].lamina_angle_rad),
        ]
        return m


def results(n: int):
    """n FrameResults of a session tracking six moving markers (synthetic frames)."""
    import numpy as np

    from leaf_tracking.calibration import Calibration
    from leaf_tracking.config import MarkerSpec, TrackerConfig
    from leaf_tracking.session import TrackingSession
    from leaf_tracking.synthetic import leaf_scene, render_markers

    truths = [leaf_scene(k / 100.0, origin_px=(60.0, 120.0), length_px=200.0) for k in range(n)]
    names = tuple(truths[0])
    cfg = TrackerConfig(
        tuple(MarkerSpec(nm, *truths[0][nm]) for nm in names),
        Calibration(mm_per_px=0.1, origin_px=(60.0, 120.0)),
        fps=100.0,
    )
    session, rng = TrackingSession(cfg), np.random.default_rng(0)
    out = [
        session.process(render_markers((240, 320), t, 4.0, "dark", 3.0, 1.0, 1.0, rng))
        for t in truths
    ]
    return cfg.names, out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--subscriber", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--frames", type=int, default=3000, help="frames per path and round")
    p.add_argument("--rounds", type=int, default=3)
    ns = p.parse_args()
    if ns.subscriber:
        subscriber()
        return
    machine.announce()
    os.environ["ROS_DOMAIN_ID"] = str(100 + os.getpid() % 50)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    sub = subprocess.Popen(
        [sys.executable, __file__, "--subscriber"], stdout=subprocess.PIPE, text=True
    )
    import rclpy
    from builtin_interfaces.msg import Time
    from rclpy.node import Node
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header

    from leaf_common.node import qos
    from leaf_interfaces.msg import TrackedLeaves, TrackedMarkers
    from leaf_tracking.ros_convert import ResultSerializer

    try:
        assert sub.stdout.readline().strip() == "ready"
        rclpy.init()
        node = Node("bench_tracking_publish")
        pubs = [
            node.create_publisher(cls, topic, qos.STATE)
            for topic, cls in zip(TOPICS, (TrackedMarkers, TrackedLeaves, JointState))
        ]
        deadline = time.monotonic() + 30
        while any(pb.get_subscription_count() == 0 for pb in pubs):
            if time.monotonic() > deadline:
                raise RuntimeError("the subscriber process was not discovered in 30 s")
            time.sleep(0.05)
        time.sleep(1.0)  # both directions of discovery
        names, rs = results(50)
        old_msgs, ser = OldMessages(names), ResultSerializer(names, serialize_message)
        pub_m, pub_l, pub_j = pubs
        every = round(100.0 / 50.0)  # joint_states_rate_hz 50 at 100 fps

        def old(k: int, r) -> None:
            header = Header(stamp=Time(sec=k, nanosec=k), frame_id="camera")
            pub_m.publish(old_msgs.fill_markers(r, header))
            pub_l.publish(old_msgs.fill_leaves(r, header))
            pub_j.publish(old_msgs.fill_joints(r, header))

        def templates(k: int, r) -> None:
            pub_m.publish(ser.markers(r, k, k, "camera"))
            pub_l.publish(ser.leaves(r, k, k, "camera"))
            pub_j.publish(ser.joints(r, k, k, "camera"))

        def new(k: int, r) -> None:
            pub_m.publish(ser.markers(r, k, k, "camera"))
            pub_l.publish(ser.leaves(r, k, k, "camera"))
            if k % every == 0:
                pub_j.publish(ser.joints(r, k, k, "camera"))

        def per_frame(fn) -> float:
            # paced at ~1 kHz (not a flood: the subscriber keeps up, as in the rig)
            cpu, t_next = 0.0, time.monotonic()
            for k in range(ns.frames):
                r = rs[k % len(rs)]
                t0 = time.thread_time()
                fn(k, r)
                cpu += time.thread_time() - t0
                t_next += 0.001
                delay = t_next - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
            return cpu / ns.frames * 1e6

        runs: dict[str, list[float]] = {"old": [], "templates": [], "new": []}
        for rnd in range(ns.rounds):
            for name, fn in (("old", old), ("templates", templates), ("new", new)):
                runs[name].append(per_frame(fn))
            print(
                f"round {rnd}: old {runs['old'][-1]:.1f} us, templates "
                f"{runs['templates'][-1]:.1f} us, new {runs['new'][-1]:.1f} us CPU per frame",
                flush=True,
            )
        med = lambda v: sorted(v)[len(v) // 2]  # noqa: E731
        r_t = med([a / b for a, b in zip(runs["old"], runs["templates"])])
        r_n = med([a / b for a, b in zip(runs["old"], runs["new"])])
        o, t, n = (med(runs[k]) for k in ("old", "templates", "new"))
        print(f"publish_templates: old {o:.1f} us, new {t:.1f} us per frame: ratio {r_t:.2f}x")
        print(
            f"publish (templates + joint states at 50 of 100 fps): old {o:.1f} us, new "
            f"{n:.1f} us per frame: ratio {r_n:.2f}x; at 100 fps {o / 100:.2f} % -> "
            f"{n / 100:.2f} % of a core (this process's side of the DDS writes only)"
        )
        print(
            f"BENCH tracking_publish old_us={o:.1f} templates_us={t:.1f} new_us={n:.1f} "
            f"ratio_templates={r_t:.2f} ratio={r_n:.2f}"
        )
        node.destroy_node()
        rclpy.shutdown()
    finally:
        sub.kill()
        sub.wait()


if __name__ == "__main__":
    main()
