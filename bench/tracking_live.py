"""Benchmark of live tracking from the image topic (issue 5: a 900 fps camera, tracked live).

Starts `camera_node` (a synthetic 640x480 PNG recording, 6 dark markers, looped, at --fps) and
measures, from this process, on a private ROS_DOMAIN_ID:
1. baseline, the ceiling of Python intake: a bare rclpy subscriber (sensor-data QoS,
   SingleThreadedExecutor, a callback that only counts) to /camera/image_raw in this process;
2. `tracker_node` subscribed to /camera/image_raw: frames processed per s and its dropped-frame
   count, both from its /diagnostics (`frames`, `dropped_frames`), the camera's published rate
   from the camera's /diagnostics (`frames_sent`);
and the CPU% of every process (psutil, user + system time over the window / wall time). Rates
are deltas between the first and the last diagnostics of a node inside the window, over the
difference of their stamps (wall clock of that node). The machine is shared, so run it more
than once; CPU% says whether a process is bound by its own work.

dropped_frac = dropped / (processed + dropped) as the tracker reports it (from the stamps);
lost_frac = 1 - tracker_fps / camera_fps (cross-check, includes frames never received).

    python bench/tracking_live.py [--seconds 15] [--fps 900] [--frames 150] [--count-outputs]

Last line: BENCH tracking_live camera_fps=... tracker_fps=... dropped_frac=... lost_frac=...
bare_sub_fps=... ratio=... (ratio = tracker_fps / bare_sub_fps).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import machine  # bench/machine.py: states the CPU and the load before the run
import psutil

ROOT = Path(__file__).resolve().parent.parent


def start(args: list[str], env: dict[str, str], log: Path) -> subprocess.Popen:
    fh = open(log, "w")
    return subprocess.Popen(
        args, env=env, stdout=fh, stderr=subprocess.STDOUT, start_new_session=True
    )


def stop(p: subprocess.Popen) -> None:
    if p.poll() is None:
        try:
            os.killpg(p.pid, signal.SIGINT)
            p.wait(10)
        except (subprocess.TimeoutExpired, ProcessLookupError):
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait(5)


class CpuMeter:
    """CPU time (user + system, all threads) of a process over a window."""

    def __init__(self, pid: int) -> None:
        self.proc = psutil.Process(pid)
        self.c0, self.t0 = self._cpu(), time.monotonic()

    def _cpu(self) -> float:
        try:
            t = self.proc.cpu_times()
        except psutil.NoSuchProcess:
            return float("nan")
        return t.user + t.system

    def percent(self) -> float:
        return 100.0 * (self._cpu() - self.c0) / max(time.monotonic() - self.t0, 1e-9)


def diag_values(arr) -> dict[str, dict[str, str]]:
    """{status name: {key: value}} plus the stamp as '_t'."""
    t = arr.header.stamp.sec + 1e-9 * arr.header.stamp.nanosec
    return {s.name: {**{kv.key: kv.value for kv in s.values}, "_t": t} for s in arr.status}


def rate(samples: list[dict[str, str]], key: str) -> float:
    if len(samples) < 2:
        return float("nan")
    a, b = samples[0], samples[-1]
    return (float(b[key]) - float(a[key])) / max(b["_t"] - a["_t"], 1e-9)


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--seconds", type=float, default=15.0, help="measuring window per phase")
    ap.add_argument("--fps", type=float, default=900.0, help="camera rate")
    ap.add_argument("--frames", type=int, default=150, help="frames of the synthetic recording")
    ap.add_argument(
        "--domain",
        type=int,
        default=200 + os.getpid() % 30,
        help="ROS_DOMAIN_ID (default: a private one outside the tests' 1..100)",
    )
    ap.add_argument(
        "--count-outputs",
        action="store_true",
        help="also count /tracking/markers and /tracking/leaves (raw) here",
    )
    ap.add_argument(
        "--tracker-arg",
        action="append",
        default=[],
        help="extra -p NAME:=VALUE for tracker_node (repeatable)",
    )
    ap.add_argument(
        "--camera-arg",
        action="append",
        default=[],
        help="extra -p NAME:=VALUE for camera_node (repeatable)",
    )
    a = ap.parse_args()
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(a.domain),
        PYTHONUNBUFFERED="1",
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    os.environ.update(ROS_DOMAIN_ID=str(a.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import Image

    from leaf_interfaces.msg import TrackedLeaves, TrackedMarkers
    from leaf_tracking.synth_cli import main as synth

    tmp = Path(tempfile.mkdtemp(prefix="leafwind_live_"))
    procs: list[subprocess.Popen] = []
    rclpy.init()
    node = Node("bench_tracking_live")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    diags: dict[str, list[dict[str, str]]] = {}

    def on_diag(arr) -> None:
        for name, vals in diag_values(arr).items():
            diags.setdefault(name, []).append(vals)

    def spin_until(pred, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not pred():
            ex.spin_once(timeout_sec=0.05)
        return pred()

    def spin_for(seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)

    def window(name: str, t0: float) -> list[dict[str, str]]:
        return [d for d in diags.get(name, []) if d["_t"] >= t0]

    try:
        with open(os.devnull, "w") as devnull:
            old, sys.stdout = sys.stdout, devnull
            try:
                synth(
                    [
                        str(tmp),
                        "--frames",
                        str(a.frames),
                        "--size",
                        "640x480",
                        "--format",
                        "png",
                        "--fps",
                        str(a.fps),
                    ]
                )
            finally:
                sys.stdout = old
        node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 100)
        cam_args = [
            "ros2",
            "run",
            "leaf_tracking",
            "camera_node",
            "--ros-args",
            "-p",
            f"source:={tmp / 'frames'}",
            "-p",
            f"fps:={a.fps}",
            "-p",
            "loop:=true",
            "-p",
            "preload_mb:=1000.0",
        ]
        for extra in a.camera_arg:
            cam_args += ["-p", extra]
        cam = start(cam_args, env, tmp / "camera.log")
        procs.append(cam)
        cam_name = "/camera_node"
        if not spin_until(lambda: len(diags.get(cam_name, [])) >= 2, 60):
            raise RuntimeError(
                f"camera_node sends no diagnostics:\n{(tmp / 'camera.log').read_text()}"
            )

        # 1. the ceiling: bare subscribers that only count, (a) as rclpy does by default
        # (sensor-data QoS, SingleThreadedExecutor), (b) with tracker_node's intake (sensor-data
        # QoS with image_queue_depth 100, EventsExecutor)
        bare = {}
        for kind in ("default", "intake"):
            count = [0]
            qos = qos_profile_sensor_data
            if kind == "intake":
                qos = QoSProfile(depth=100, reliability=qos.reliability, durability=qos.durability)
            bnode = node if kind == "default" else Node("bench_bare_intake")
            sub = bnode.create_subscription(
                Image, "/camera/image_raw", lambda _m, c=count: c.__setitem__(0, c[0] + 1), qos
            )
            stop_bg = threading.Event()
            bg = None
            if kind == "intake":

                def spin_bg(n=bnode, stop_bg=stop_bg) -> None:
                    ev = EventsExecutor()
                    ev.add_node(n)
                    while not stop_bg.is_set():
                        ev.spin_once(timeout_sec=0.05)
                    ev.shutdown()

                bg = threading.Thread(target=spin_bg, daemon=True)
                bg.start()
            try:
                if not spin_until(lambda c=count: c[0] > 10, 30):
                    raise RuntimeError(f"the bare subscriber ({kind}) receives no frames")
                spin_for(1.0)
                cpu_cam, me = CpuMeter(cam.pid), CpuMeter(os.getpid())
                t0, n0, w0 = time.time(), count[0], time.monotonic()
                spin_for(a.seconds)
                fps = (count[0] - n0) / (time.monotonic() - w0)
                bare[kind] = fps
                cam_fps_a = rate(window(cam_name, t0), "frames_sent")
                print(
                    f"bare subscriber ({kind}): {fps:.0f} fps received (camera published "
                    f"{cam_fps_a:.0f} fps); CPU bench {me.percent():.0f}%, camera "
                    f"{cpu_cam.percent():.0f}%"
                )
            finally:
                stop_bg.set()
                if bg is not None:
                    bg.join(5.0)
                bnode.destroy_subscription(sub)
                if bnode is not node:
                    bnode.destroy_node()

        # 2. tracker_node on the topic
        trk_args = [
            "ros2",
            "run",
            "leaf_tracking",
            "tracker_node",
            "--ros-args",
            "-p",
            f"config:={tmp / 'markers.yaml'}",
            "-p",
            f"fps:={a.fps}",
        ]
        for extra in a.tracker_arg:
            trk_args += ["-p", extra]
        trk = start(trk_args, env, tmp / "tracker.log")
        procs.append(trk)
        trk_name = "/tracker_node"
        outs = {"markers": 0, "leaves": 0}
        if a.count_outputs:
            for topic, typ in (("markers", TrackedMarkers), ("leaves", TrackedLeaves)):
                node.create_subscription(
                    typ,
                    f"/tracking/{topic}",
                    lambda _m, k=topic: outs.__setitem__(k, outs[k] + 1),
                    1000,
                    raw=True,
                )

        def tracking() -> bool:
            d = diags.get(trk_name, [])
            return bool(d) and int(d[-1]["frames"]) > 100

        if not spin_until(tracking, 90):
            raise RuntimeError(
                f"tracker_node processes no frames:\n{(tmp / 'tracker.log').read_text()}"
            )
        spin_for(2.0)
        cpu_cam, cpu_trk, me = CpuMeter(cam.pid), CpuMeter(trk.pid), CpuMeter(os.getpid())
        t0, w0, o0 = time.time(), time.monotonic(), dict(outs)
        spin_for(a.seconds)
        wall = time.monotonic() - w0
        cam_cpu, trk_cpu, bench_cpu = cpu_cam.percent(), cpu_trk.percent(), me.percent()
        tw, cw = window(trk_name, t0), window(cam_name, t0)
        trk_fps, cam_fps = rate(tw, "frames"), rate(cw, "frames_sent")
        drop_rate = rate(tw, "dropped_frames")
        dropped_frac = drop_rate / max(trk_fps + drop_rate, 1e-9)
        lost_frac = 1.0 - trk_fps / max(cam_fps, 1e-9)
        print(
            f"tracker_node: {trk_fps:.0f} fps processed, {drop_rate:.0f} fps dropped "
            f"({dropped_frac:.1%}); camera published {cam_fps:.0f} fps (target {a.fps:g}); "
            f"CPU tracker {trk_cpu:.0f}%, camera {cam_cpu:.0f}%, bench {bench_cpu:.0f}%"
        )
        if a.count_outputs:
            print(
                "  received here: "
                + ", ".join(f"/tracking/{k} {(outs[k] - o0[k]) / wall:.0f}/s" for k in outs)
            )
        if tw:
            print(
                f"  tracker diagnostics: {tw[-1].get('lost_markers') or 'no marker lost'}, "
                f"errors {tw[-1].get('errors')}"
            )
        ratio = trk_fps / max(bare["intake"], 1e-9)
        print(
            f"BENCH tracking_live camera_fps={cam_fps:.0f} tracker_fps={trk_fps:.0f} "
            f"dropped_frac={dropped_frac:.3f} lost_frac={lost_frac:.3f} "
            f"bare_sub_fps={bare['default']:.0f} bare_intake_fps={bare['intake']:.0f} "
            f"ratio={ratio:.2f} cpu_tracker={trk_cpu:.0f} cpu_camera={cam_cpu:.0f}"
        )
        return 0
    finally:
        for p in procs:
            stop(p)
        shutil.rmtree(tmp, ignore_errors=True)
        ex.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    machine.announce()
    sys.exit(main())
