"""Benchmark of tracker_node alone at the virtual rig's frame rate (issue 15: its CPU budget).

This process publishes the rig's frames (560x560 mono8, six bright markers of radius 4 on a
dark scene, the leaves moving; 200 distinct frames rendered up front, sent as serialized bytes
with their stamps at 1/fps) on /camera/image_raw; two subscriber processes take the results as
the rig's recorder (markers, leaves, joint states) and compare_node (leaves) do. tracker_node
runs as its own process; its CPU per thread (/proc, user + system) is measured over --seconds
after a warm-up, with its /diagnostics (frames tracked, dropped). ``--tree`` picks the source
tree whose tracker_node runs (default: this one; its ros_ws/setup.bash is sourced for it), so
two versions can be measured in one run, alternating (``--tree A --tree B``): the ratio of
their CPU per frame.

    python bench/tracking_node.py [--fps 100] [--seconds 15] [--rounds 1] [--tree DIR ...]

Last line: BENCH tracking_node fps=... tracked_fps=... dropped=... cpu_percent=...
us_per_frame=... [cpu_percent_<k>=... ratio_<k>=... for each further --tree: first tree's us
per frame / tree k's]
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import machine  # bench/machine.py: states the CPU and the load before the run

ROOT = Path(__file__).resolve().parent.parent
EXE = Path("ros_ws") / "install" / "leaf_tracking" / "lib" / "leaf_tracking" / "tracker_node"
SIZE = 560
ORIGIN = (120.0, 300.0)


def subscriber(topics: list[str]) -> None:
    """Raw subscriptions until SIGINT (the other side of the tracker's DDS writes)."""
    import rclpy
    from rclpy.node import Node

    from leaf_bag.bag_ros import message_class
    from leaf_common.node import qos

    kinds = {
        "/tracking/markers": "leaf_interfaces/msg/TrackedMarkers",
        "/tracking/leaves": "leaf_interfaces/msg/TrackedLeaves",
        "/tracking/joint_states": "sensor_msgs/msg/JointState",
    }
    rclpy.init()
    node = Node(f"bench_sub_{len(topics)}")
    for t in topics:
        node.create_subscription(message_class(kinds[t]), t, lambda _m: None, qos.STATE, raw=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


def frames(n: int, fps: float) -> tuple[list[bytearray], dict]:
    """n serialized Images and the tracker config (markers where the first frame has them)."""
    import numpy as np
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Image

    from leaf_tracking.synthetic import leaf_scene, render_markers

    rng = np.random.default_rng(0)
    out = []
    first = None
    for k in range(n):
        truth = leaf_scene(k / fps, origin_px=ORIGIN, length_px=300.0)
        first = first or truth
        img = render_markers((SIZE, SIZE), truth, 4.0, "bright", 3.0, 1.0, 1.0, rng)
        msg = Image(height=SIZE, width=SIZE, encoding="mono8", step=SIZE)
        msg.header.frame_id = "camera"
        msg.data = img.astype(np.uint8).tobytes()
        out.append(bytearray(serialize_message(msg)))
    config = {
        "fps": fps,
        "markers": {nm: [round(x), round(y)] for nm, (x, y) in first.items()},
        "calibration": {"mm_per_px": 0.2, "origin_px": list(ORIGIN)},
        "defaults": {"radius_px": 4.0, "polarity": "bright"},
    }
    return out, config


def task_cpu(pid: int) -> dict[str, float]:
    """CPU seconds per thread (comm + tid) of pid."""
    out = {}
    tick = os.sysconf("SC_CLK_TCK")
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            st = (task / "stat").read_text()
        except OSError:
            continue
        comm = st[st.index("(") + 1 : st.rindex(")")]
        f = st[st.rindex(")") + 2 :].split()
        out[f"{comm}:{task.name}"] = (int(f[11]) + int(f[12])) / tick
    return out


def run_one(tree: str, data, config_path: Path, fps: float, seconds: float, env) -> dict:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.node import Node
    from sensor_msgs.msg import Image

    from leaf_common.node import qos

    exe = Path(tree) / EXE
    setup = Path(tree) / "ros_ws" / "setup.bash"
    args = f"--ros-args -p config:={config_path} -p diagnostics_period_s:=0.5"
    proc = subprocess.Popen(
        ["bash", "-c", f"source {setup} && exec {exe} {args}"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    node = Node("bench_camera")
    diag: dict[str, str] = {}

    def on_diag(msg) -> None:
        for s in msg.status:
            if "tracker_node" in s.name:
                diag.update({kv.key: kv.value for kv in s.values})

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    pub = node.create_publisher(Image, "/camera/image_raw", qos.sensor_input(5))
    try:
        deadline = time.monotonic() + 60
        while pub.get_subscription_count() == 0:
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError(f"{exe}: no subscriber to /camera/image_raw")
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(1.0)
        warm, k, t0 = 3.0, 0, time.monotonic()
        stamp0 = time.time_ns()
        mark = None
        while True:
            now = time.monotonic()
            if mark is None and now - t0 >= warm:
                rclpy.spin_once(node, timeout_sec=0)
                mark = (now, task_cpu(proc.pid), int(diag.get("frames", 0)), k)
                d0 = int(diag.get("dropped_frames", 0))
            if mark is not None and now - mark[0] >= seconds:
                break
            target = t0 + k / fps
            if target > now:
                rclpy.spin_once(node, timeout_sec=target - now)
                continue
            raw = data[k % len(data)]
            sec, nsec = divmod(stamp0 + round(k * 1e9 / fps), 1_000_000_000)
            raw[4:8] = sec.to_bytes(4, "little", signed=True)
            raw[8:12] = nsec.to_bytes(4, "little")
            pub.publish(bytes(raw))
            k += 1
        t1, cpu1 = time.monotonic(), task_cpu(proc.pid)
        time.sleep(0.8)
        rclpy.spin_once(node, timeout_sec=0.1)
        end_diag = dict(diag)
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        node.destroy_node()
    t0m, cpu0, f0, k0 = mark
    span = t1 - t0m
    threads = {name: 100 * (v - cpu0.get(name, 0.0)) / span for name, v in cpu1.items()}
    total = sum(threads.values())
    tracked = int(end_diag.get("frames", 0)) - f0
    return {
        "cpu_percent": total,
        "threads": sorted(((v, n) for n, v in threads.items() if v >= 0.3), reverse=True),
        "sent_fps": (k - k0) / span,
        "tracked_fps": tracked / span,
        "dropped": int(end_diag.get("dropped_frames", 0)) - d0,
        "us_per_frame": total / 100 / max(tracked / span, 1e-9) * 1e6,
    }


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--subscriber", nargs="+", help=argparse.SUPPRESS)
    p.add_argument("--fps", type=float, default=100.0)
    p.add_argument("--seconds", type=float, default=15.0)
    p.add_argument("--rounds", type=int, default=1)
    p.add_argument("--tree", action="append", help="source tree of tracker_node (repeatable)")
    ns = p.parse_args()
    if ns.subscriber:
        subscriber(ns.subscriber)
        return
    machine.announce()
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(100 + os.getpid() % 60),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    os.environ.update(env)
    import rclpy
    import yaml

    exes = ns.tree or [str(ROOT)]
    work = Path(tempfile.mkdtemp(prefix="bench_tracking_node_"))
    data, config = frames(200, ns.fps)
    cfg = work / "markers.yaml"
    cfg.write_text(yaml.safe_dump(config, sort_keys=False))
    subs = [
        subprocess.Popen(
            [sys.executable, __file__, "--subscriber", *topics], env=env, start_new_session=True
        )
        for topics in (
            ["/tracking/markers", "/tracking/leaves", "/tracking/joint_states"],
            ["/tracking/leaves"],
        )
    ]
    rclpy.init()
    results: dict[str, list[dict]] = {e: [] for e in exes}
    try:
        for rnd in range(ns.rounds):
            for i, exe in enumerate(exes):
                r = run_one(exe, data, cfg, ns.fps, ns.seconds, env)
                results[exe].append(r)
                top = ", ".join(f"{n.split(':')[0]} {v:.1f}" for v, n in r["threads"][:4])
                print(
                    f"round {rnd} tree {i} ({exe}): sent {r['sent_fps']:.1f} fps, tracked "
                    f"{r['tracked_fps']:.1f} fps, dropped {r['dropped']}; tracker_node "
                    f"{r['cpu_percent']:.1f} % of a core ({top}), "
                    f"{r['us_per_frame']:.0f} us CPU per frame; load {os.getloadavg()[0]:.2f}",
                    flush=True,
                )
    finally:
        rclpy.try_shutdown()
        for s in subs:
            os.killpg(s.pid, signal.SIGINT)
            try:
                s.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(s.pid, signal.SIGKILL)
    med = lambda v: sorted(v)[len(v) // 2]  # noqa: E731
    first = results[exes[0]]
    keys = (
        f"fps={ns.fps:g} tracked_fps={med([r['tracked_fps'] for r in first]):.1f} "
        f"dropped={sum(r['dropped'] for r in first)} "
        f"cpu_percent={med([r['cpu_percent'] for r in first]):.1f} "
        f"us_per_frame={med([r['us_per_frame'] for r in first]):.0f}"
    )
    for i, exe in enumerate(exes[1:], 1):
        keys += f" cpu_percent_{i}={med([r['cpu_percent'] for r in results[exe]]):.1f}"
        ratios = [a["us_per_frame"] / b["us_per_frame"] for a, b in zip(first, results[exe])]
        keys += f" ratio_{i}={med(ratios):.2f}"
    print(f"BENCH tracking_node {keys}")


if __name__ == "__main__":
    main()
