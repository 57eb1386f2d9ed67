"""compare_node's intake CPU: the executor's callbacks (old) against the intake thread (new).

Starts compare_node (new: this tree's; old: a copy of the module from before the intake thread,
given with --old-module) as a child process on a private domain, publishes the rig's input
mix at its rates for --duration s (500 Hz /model/state, 100 Hz /tracking/leaves, 20 Hz
/model/electrical blocks; the states 10 at a time, per 20 ms sim tick, as the sim publishes
them), and reads the child's CPU time
(psutil) over that span. Old and new alternate, --pairs times; the ratio of the medians carries
the claim (both see the same machine). compare_node's windows run at rate_hz 0.05 (one per
20 s: none in the span), so this is the intake alone.

    python bench/compare_intake.py --old-module /path/compare_node_old.py [--duration 10]
Last line: BENCH compare_intake old_cpu_percent=... new_cpu_percent=... ratio=...
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import psutil


def _child(module: str | None, domain: int) -> subprocess.Popen:
    code = (
        "import importlib.util, sys\n"
        f"spec = importlib.util.spec_from_file_location('cn_old', {module!r})\n"
        "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)\n"
        "m.main(['--ros-args', '-p', 'rate_hz:=0.05'])\n"
        if module
        else "from leaf_lab.compare_node import main\n"
        "main(['--ros-args', '-p', 'rate_hz:=0.05'])\n"
    )
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.Popen([sys.executable, "-c", code], env=env)


def _run(module: str | None, duration: float, domain: int) -> tuple[float, int]:
    import rclpy
    from rclpy.qos import QoSProfile

    from leaf_interfaces.msg import HybridState, SampleBlock, TrackedLeaves

    child = _child(module, domain)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node("bench_compare_intake", context=ctx)
    qos = QoSProfile(depth=1000)
    pubs = {
        "state": node.create_publisher(HybridState, "/model/state", qos),
        "leaves": node.create_publisher(TrackedLeaves, "/tracking/leaves", qos),
        "el": node.create_publisher(SampleBlock, "/model/electrical", qos),
    }
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and not all(
        p.get_subscription_count() for p in pubs.values()
    ):
        time.sleep(0.1)
    time.sleep(2.0)  # the child's start-up (numba, matplotlib) is not measured
    proc = psutil.Process(child.pid)
    c0 = proc.cpu_times()
    t_start = time.monotonic()
    k = sent = 0
    while k / 500.0 <= duration:
        # the sim publishes a 20 ms tick's 10 states at once, the tracker each frame
        target = t_start + k / 500.0
        now = time.monotonic()
        if target > now:
            time.sleep(target - now)
        for j in range(k, k + 10):
            t = j / 500.0
            ns = round((1000.0 + t) * 1e9)
            s = HybridState()
            s.header.stamp.sec, s.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            s.header.frame_id = "leaf_pair"
            s.t_model_s = t
            s.artificial.y_c_m = -0.02 + 0.01 * math.cos(2 * math.pi * 5 * t)
            pubs["state"].publish(s)
            sent += 1
            if j % 5 == 0:
                m = TrackedLeaves(frame_index=j // 5)
                m.header.stamp = s.header.stamp
                pubs["leaves"].publish(m)
                sent += 1
            if j % 25 == 0:
                b = SampleBlock(quantity="charge", unit="C", sample_period_s=0.002)
                b.header.stamp, b.header.frame_id = s.header.stamp, "leaf_pair"
                b.values = [0.0] * 25
                pubs["el"].publish(b)
                sent += 1
        k += 10
    c1 = proc.cpu_times()
    span = time.monotonic() - t_start
    child.terminate()
    try:
        child.wait(30)
    except subprocess.TimeoutExpired:
        child.kill()
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    cpu = (c1.user + c1.system - c0.user - c0.system) / span * 100.0
    return cpu, sent


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--old-module", required=True, help="compare_node.py before the change")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--pairs", type=int, default=2)
    a = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from leafwind_testing import take_domain

    domain, _lock = take_domain()  # a private ROS domain, held while this runs
    res: dict[str, list[float]] = {"old": [], "new": []}
    for i in range(a.pairs):
        for which in ("old", "new") if i % 2 == 0 else ("new", "old"):
            cpu, sent = _run(a.old_module if which == "old" else None, a.duration, domain)
            res[which].append(cpu)
            print(
                f"{which}: compare_node {cpu:.1f} % of one core, {sent} messages in "
                f"{a.duration:g} s",
                flush=True,
            )
    old, new = (statistics.median(res[k]) for k in ("old", "new"))
    print(f"machine load average {os.getloadavg()[0]:.1f}")
    print(
        f"BENCH compare_intake old_cpu_percent={old:.1f} new_cpu_percent={new:.1f} "
        f"ratio={old / new:.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
