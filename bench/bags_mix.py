"""The rig's message mix for the recorder, and the recorder's CPU per message under it.

Used by bench/bags.py (``--intake``): a child process publishes what the rig's nodes send
(pre-serialized, in the nodes' bursts: the sims' 50 Hz ticks of 10 states, the tracker's
100 Hz frames), and the recorder runs in the bench process, so its CPU time (all threads:
rclpy, the middleware's, the writer's) per recorded message is measured with
``time.process_time`` and compared path against path in one process on the same load.

    python bench/bags_mix.py --profile out.prof [--executor-path]   # cProfile one recorder
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# (topic, type, messages per burst, bursts per second, phase in the burst period [s]): the
# rig's steady rates (issue 15, session 7: the bags of `python bench/e2e.py` at 100 fps,
# ~1100 msg/s: the model's 500 Hz states in 50 Hz ticks, the world's at the camera's 100 fps
# (state_rate_hz), the sims' electrical blocks every 60 ms,
# /model/joint_states at 50 Hz, the tracker's markers + leaves per frame and its joint states
# at 50 Hz, 50 ms electrometer blocks, compare_node's 20 Hz metrics and intake reports)
MIX = (
    ("/rig/world/state", "leaf_interfaces/msg/HybridState", 1, 100, 0.000),
    ("/rig/world/electrical", "leaf_interfaces/msg/SampleBlock", 4, 15, 0.001),
    ("/model/state", "leaf_interfaces/msg/HybridState", 10, 50, 0.007),
    ("/model/joint_states", "sensor_msgs/msg/JointState", 1, 50, 0.007),
    ("/model/electrical", "leaf_interfaces/msg/SampleBlock", 3, 15, 0.008),
    ("/tracking/leaves", "leaf_interfaces/msg/TrackedLeaves", 1, 100, 0.003),
    ("/tracking/markers", "leaf_interfaces/msg/TrackedMarkers", 1, 100, 0.003),
    ("/tracking/joint_states", "sensor_msgs/msg/JointState", 1, 50, 0.003),
    ("/electrometer/samples", "leaf_interfaces/msg/SampleBlock", 1, 20, 0.005),
    ("/compare/metrics", "leaf_interfaces/msg/ComparisonMetrics", 1, 20, 0.004),
    ("/compare/intake", "std_msgs/msg/String", 1, 20, 0.004),
    ("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", 1, 20, 0.002),
)
TOPICS = [m[0] for m in MIX]
RATE = sum(n * hz for _, _, n, hz, _ in MIX)  # messages per second offered
RECORDER_COALESCE_S = 0.01  # leaf_bag.intake.RECORDER_COALESCE_S (not imported: no rclpy here)


def _payloads() -> dict[str, bytes]:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from leaf_interfaces.msg import (
        ComparisonMetrics,
        HybridState,
        Marker,
        SampleBlock,
        TrackedLeaves,
        TrackedMarkers,
    )

    js = JointState(name=["natural", "artificial"], position=[0.1, 0.2], velocity=[0.0, 0.0])
    small = SampleBlock(source="model", quantity="voltage", unit="V", values=[0.0] * 30)
    block = SampleBlock(source="6517B", quantity="current", unit="A", values=[0.0] * 25)
    status = DiagnosticStatus(
        name="tracker_node: camera",
        message="tracking at 100 fps",
        values=[KeyValue(key=f"key_{k}", value="0.000") for k in range(10)],
    )
    return {
        "/rig/world/state": serialize_message(HybridState()),
        "/rig/world/electrical": serialize_message(small),
        "/model/state": serialize_message(HybridState()),
        "/model/joint_states": serialize_message(js),
        "/model/electrical": serialize_message(small),
        "/tracking/leaves": serialize_message(TrackedLeaves()),
        "/tracking/markers": serialize_message(
            TrackedMarkers(markers=[Marker(name=f"m{i}") for i in range(6)])
        ),
        "/tracking/joint_states": serialize_message(js),
        "/electrometer/samples": serialize_message(block),
        "/compare/metrics": serialize_message(ComparisonMetrics()),
        "/compare/intake": serialize_message(String(data="{" + '"intake": 0, ' * 20 + "}")),
        "/diagnostics": serialize_message(DiagnosticArray(status=[status])),
    }


def publish_mix(duration: float) -> None:
    """Publish the mix for ``duration`` s once a subscriber is there; prints the count."""
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile

    from leaf_bag.bag_ros import message_class

    rclpy.init()
    node = Node("bench_mix")
    data = _payloads()
    pubs = {
        topic: node.create_publisher(message_class(kind), topic, QoSProfile(depth=1000))
        for topic, kind, _, _, _ in MIX
    }
    # one schedule of (time in the second, topic, count), repeated every second
    events = sorted(
        (k / hz + phase, topic, n) for topic, _, n, hz, phase in MIX for k in range(hz)
    )
    deadline = time.monotonic() + 30
    while pubs[TOPICS[0]].get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    t0, sent = time.monotonic(), 0
    second = 0
    while time.monotonic() - t0 < duration:
        for at, topic, n in events:
            now = time.monotonic()
            target = t0 + second + at
            if target > now:
                time.sleep(target - now)
            pub, payload = pubs[topic], data[topic]
            for _ in range(n):
                pub.publish(payload)
            sent += n
        second += 1
    print(json.dumps({"published": sent, "seconds": time.monotonic() - t0}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def start_publisher(duration: float, env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, __file__, "--publish", str(duration)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def thread_cpu() -> dict[str, float]:
    """CPU seconds per thread name of this process (Linux /proc; empty elsewhere)."""
    import threading

    out: dict[str, float] = {}
    tick = os.sysconf("SC_CLK_TCK")
    names = {t.native_id: t.name for t in threading.enumerate()}
    for task in Path("/proc/self/task").glob("*"):
        try:
            stat = (task / "stat").read_text()
        except OSError:
            continue
        name = names.get(int(task.name)) or stat[stat.index("(") + 1 : stat.rindex(")")]
        fields = stat[stat.rindex(")") + 2 :].split()
        out[name] = out.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / tick
    return out


def run_phase(work: Path, name: str, seconds: float, warm: float, **recorder_kw) -> dict:
    """One in-process recorder on the running mix: CPU time per recorded message over
    ``seconds`` after ``warm`` s (discovery, matching)."""
    import rclpy.logging
    from rclpy.executors import SingleThreadedExecutor

    from leaf_bag.options import RecordOptions
    from leaf_bag.recorder_node import Recorder

    opts = RecordOptions(output=str(work / name), topics=list(TOPICS), node_name=f"bench_{name}")
    # its subscription and close lines, 20 per phase, are not the bench's output
    rclpy.logging.set_logger_level(opts.node_name, rclpy.logging.LoggingSeverity.WARN)
    rec = Recorder(opts, **recorder_kw)
    ex = SingleThreadedExecutor()
    ex.add_node(rec)
    start, subscribed = time.monotonic(), None
    while subscribed is None or time.monotonic() - subscribed < warm:
        ex.spin_once(timeout_sec=0.1)
        if subscribed is None and len(rec.writer.topics) == len(TOPICS):
            subscribed = time.monotonic()  # matching follows within the warm-up
        if time.monotonic() - start > 30:
            raise RuntimeError(f"the recorder found {sorted(rec.writer.topics)} in 30 s")
    turns = lambda: rec._intake.turns if rec._intake is not None else 0  # noqa: E731
    n0, c0, t0, w0 = rec.writer.meta.message_count, time.process_time(), time.monotonic(), turns()
    th0 = thread_cpu()
    while time.monotonic() - t0 < seconds:
        ex.spin_once(timeout_sec=0.1)
    n1, c1, t1, w1 = rec.writer.meta.message_count, time.process_time(), time.monotonic(), turns()
    th1 = thread_cpu()
    counts = {t: i.message_count for t, i in rec.writer.topics.items()}
    rec.on_shutdown()
    gaps = sum(t.sequence_gaps + t.middleware_lost for t in rec.losses.values())
    ex.shutdown(timeout_sec=1.0)
    rec.destroy_node()
    shutil.rmtree(work / name, ignore_errors=True)
    n = n1 - n0
    return {
        "messages": n,
        "rate": n / (t1 - t0),
        "us_per_msg": (c1 - c0) / n * 1e6 if n else float("nan"),
        "cpu_percent": 100 * (c1 - c0) / (t1 - t0),
        "turns_per_s": (w1 - w0) / (t1 - t0),
        "lost": gaps,
        "counts": counts,
        "threads": {
            k: round((v - th0.get(k, 0.0)) / (n or 1) * 1e6, 1)
            for k, v in sorted(th1.items(), key=lambda kv: -(kv[1] - th0.get(kv[0], 0.0)))
            if v - th0.get(k, 0.0) > 0
        },
    }


def old_discover(rec) -> None:
    """The discovery poll before the publisher counts (the baseline): every recorded topic's
    publishers' QoS fetched and compared at every poll."""
    for name, _types in rec.get_topic_names_and_types():
        if name in rec._skipped or not rec._filter(name):
            continue
        infos = rec.get_publishers_info_by_topic(name)
        if name in rec._subs:
            rec._pub_counts[name] = max(1, len(infos))
            rec._readapt(name, infos)
    rec._retire()


def discover_cost(env: dict[str, str], polls: int = 200) -> dict[str, float]:
    """CPU per discovery poll on the mix's 9 topics, old and new, alternating in blocks."""
    import rclpy
    import rclpy.logging

    from leaf_bag.options import RecordOptions
    from leaf_bag.recorder_node import Recorder

    work = Path(tempfile.mkdtemp(prefix="bench_disc_"))
    os.environ.update(env)
    pub = start_publisher(60, env)
    rclpy.init()
    try:
        name = "bench_discover"
        rclpy.logging.set_logger_level(name, rclpy.logging.LoggingSeverity.WARN)
        rec = Recorder(RecordOptions(output=str(work / "d"), topics=list(TOPICS), node_name=name))
        deadline = time.monotonic() + 30
        while len(rec.writer.topics) < len(TOPICS) and time.monotonic() < deadline:
            rec._discover()
            time.sleep(0.1)
        cost = {"old": 0.0, "new": 0.0}
        for _ in range(4):
            for key, poll in (("old", lambda: old_discover(rec)), ("new", rec._discover)):
                t0 = time.thread_time()
                for _ in range(polls // 4):
                    poll()
                cost[key] += time.thread_time() - t0
        rec.close()
        rec.destroy_node()
        return {k: v / polls * 1e6 for k, v in cost.items()}
    finally:
        rclpy.try_shutdown()
        pub.kill()
        pub.communicate()
        shutil.rmtree(work, ignore_errors=True)


PATHS = {
    "executor": {"intake_thread": False},  # callbacks of rclpy's executor (session 5's)
    "thread0": {"coalesce_s": 0.0},  # the intake thread, a turn per wake-up (session 6's)
    "thread": {},  # the intake thread as the recorder runs it (coalescing, session 7)
}


def compare_paths(env: dict[str, str], rounds: int = 2, seconds: float = 6.0) -> dict:
    """The recorder's intake paths (PATHS), alternating, same publisher."""
    import rclpy

    warm = 2.0
    work = Path(tempfile.mkdtemp(prefix="bench_mix_"))
    os.environ.update(env)
    pub = start_publisher(rounds * len(PATHS) * (seconds + warm + 1.5) + 5, env)
    rclpy.init()
    try:
        out: dict[str, list[dict]] = {path: [] for path in PATHS}
        for r in range(rounds):
            for path, kw in PATHS.items():
                res = run_phase(work, f"{path}{r}", seconds, warm, **kw)
                out[path].append(res)
                threads = ", ".join(f"{k} {v:.1f}" for k, v in list(res["threads"].items())[:4])
                print(
                    f"intake {path:8s} round {r}: {res['messages']} messages "
                    f"({res['rate']:.0f}/s), {res['us_per_msg']:.1f} us CPU per message "
                    f"({threads}), {res['cpu_percent']:.0f} % of a core, "
                    f"{res['turns_per_s']:.0f} intake turns/s, lost {res['lost']}",
                    flush=True,
                )
        return out
    finally:
        rclpy.try_shutdown()
        pub.kill()
        pub.communicate()
        shutil.rmtree(work, ignore_errors=True)


def _profile_intake(path: str) -> None:
    """cProfile the intake thread too (CPU time of that thread) into ``path``."""
    from leaf_bag import intake

    loop = intake.Intake._loop

    def profiled(self) -> None:
        prof = cProfile.Profile(time.thread_time)
        prof.enable()
        try:
            loop(self)
        finally:
            prof.disable()
            prof.dump_stats(path)

    intake.Intake._loop = profiled


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--publish", type=float)
    p.add_argument("--profile", help="cProfile one recorder on the mix into this file")
    p.add_argument("--executor-path", action="store_true", help="profile the old path")
    p.add_argument("--seconds", type=float, default=10.0)
    ns = p.parse_args()
    if ns.publish:
        publish_mix(ns.publish)
        return
    import rclpy

    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(150 + os.getpid() % 50),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    os.environ.update(env)
    work = Path(tempfile.mkdtemp(prefix="bench_mix_"))
    pub = start_publisher(ns.seconds + 10, env)
    rclpy.init()
    try:
        kw = {} if not ns.executor_path else {"intake_thread": False}
        if ns.profile:
            _profile_intake(ns.profile + ".intake")
            prof = cProfile.Profile(time.thread_time)  # this thread's CPU, not wall time
            prof.enable()
        res = run_phase(work, "profiled", ns.seconds, 2.0, **kw)
        if ns.profile:
            prof.disable()
            prof.dump_stats(ns.profile)
        print(json.dumps(res))
    finally:
        rclpy.try_shutdown()
        pub.kill()
        pub.communicate()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
