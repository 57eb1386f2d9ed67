"""Bag benchmark: recorder loss at 1 kHz / 4 kHz, throughput vs a bare raw subscriber, images.

    python bench/bags.py            # ~2 minutes on 2 cores

Every figure comes from counting: the publisher numbers its messages, the recorder's
metadata reports what it received and what it found missing by sequence number. Printed:
recorded/published per load, the loss the recorder reported (which must equal
published - recorded), the recorder's message rate under a flood as a ratio to a bare raw
subscriber that writes nothing, MB/s of 640x480 mono8 images at 200 Hz, and the recorder's CPU
per message under the rig's mix (bench/bags_mix.py: ~2200 msg/s on 9 topics) with its
messages taken by executor callbacks (the old path) and by the intake thread, alternating in
this process, and the CPU of one discovery poll, old and new. Last line: ``BENCH bags
ratio=... loss_1k=... loss_4k=... image_mbps=... intake_us_old=... intake_us_new=...
intake_ratio=... coalesce_us_old=... coalesce_ratio=... discover_us_old=...
discover_us_new=...``.

    python bench/bags.py --intake-only   # only the CPU figures (~1.5 minutes)
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import bags_mix  # bench/bags_mix.py: the rig's message mix
import machine  # bench/machine.py: states the CPU and the load before the run

ROOT = Path(__file__).resolve().parent.parent
RECORDER = ROOT / "ros_ws" / "install" / "leaf_bag" / "lib" / "leaf_bag" / "recorder"


def publish(topic: str, kind: str, rate: float, duration: float) -> None:
    """Publish numbered messages at `rate` (0 = as fast as possible) once someone listens."""
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile

    rclpy.init()
    node = Node("bench_publisher")
    if kind == "image":
        from sensor_msgs.msg import Image

        msg = Image(height=480, width=640, encoding="mono8", step=640)
        msg.data = bytes(640 * 480)
        cls = Image
    else:
        from std_msgs.msg import String

        cls, msg = String, String()
    pub = node.create_publisher(cls, topic, QoSProfile(depth=1000))
    deadline = time.monotonic() + 30
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)  # both directions of discovery
    n, t0 = 0, time.monotonic()
    end = t0 + duration
    while True:
        now = time.monotonic()
        if now >= end:
            break
        if rate:
            target = t0 + n / rate
            if now < target:
                time.sleep(target - now)
        if kind == "image":
            msg.header.frame_id = str(n)
        else:
            msg.data = str(n)
        pub.publish(msg)
        n += 1
    elapsed = time.monotonic() - t0
    time.sleep(1.5)  # reliable delivery of the tail
    print(json.dumps({"published": n, "seconds": elapsed}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def bare(topic: str, kind: str) -> None:
    """A raw subscriber that only counts: the recorder's reference.

    It takes queued messages the way the recorder does (drained in the callback), so the
    ratio measures what recording costs, not a difference in how messages are taken.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import String

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    node = Node("bench_bare")
    count = [0]
    subs = []

    def on_message(data, info) -> None:
        count[0] += 1
        sub = subs[0]
        for _ in range(256):
            with sub.handle:
                if sub.handle.take_message(sub.msg_type, True) is None:
                    return
            count[0] += 1

    subs.append(
        node.create_subscription(String, topic, on_message, QoSProfile(depth=1000), raw=True)
    )
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while True:  # spin_once with a timeout: a signal is only handled between waits
            executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    print(json.dumps({"received": count[0]}), flush=True)


def _env(domain: int) -> dict[str, str]:
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(domain),
        PYTHONUNBUFFERED="1",
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    return env


def _run_publisher(env, topic, kind, rate, duration) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, "--publish", topic, kind, str(rate), str(duration)],
        env=env,
        capture_output=True,
        text=True,
        timeout=duration + 60,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def _stop(proc: subprocess.Popen) -> str:
    proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return out


def record_run(env, work: Path, name: str, kind: str, rate: float, duration: float) -> dict:
    """Recorder + publisher; returns published, recorded, reported loss, bytes, seconds."""
    from leaf_bag import BagReader

    bag = work / name
    rec = subprocess.Popen(
        [str(RECORDER), "--topics", "/bench", "-o", str(bag)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    pub = _run_publisher(env, "/bench", kind, rate, duration)
    _stop(rec)
    reader = BagReader(bag)
    loss = json.loads(reader.metadata.custom_data.get("leaf_lab.loss", "{}")).get("/bench", {})
    recorded = reader.topics["/bench"].message_count if "/bench" in reader.topics else 0
    size = sum(f.stat().st_size for f in bag.glob("*.mcap"))
    span = reader.metadata.duration_ns / 1e9
    shutil.rmtree(bag)
    return {
        "published": pub["published"],
        "pub_seconds": pub["seconds"],
        "recorded": recorded,
        "reported_gaps": loss.get("sequence_gaps", 0),
        "reported_mw_lost": loss.get("middleware_lost", 0),
        "bytes": size,
        "span": span,
    }


def flood_run(env, work: Path, duration: float) -> dict:
    """One flooding publisher, the recorder and the bare subscriber listening side by side:
    both see the same offered load and the same machine at the same moment."""
    from leaf_bag import BagReader

    bag = work / "flood"
    sub = subprocess.Popen(
        [sys.executable, __file__, "--bare", "/bench", "small"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    rec = subprocess.Popen(
        [str(RECORDER), "--topics", "/bench", "-o", str(bag)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    time.sleep(2.0)  # both subscribed before the publisher starts (it waits for one)
    pub = _run_publisher(env, "/bench", "small", 0, duration)
    out = _stop(sub)
    _stop(rec)
    lines = [line for line in out.splitlines() if line.startswith("{")]
    if not lines:
        raise RuntimeError(f"bare subscriber printed no count:\n{out}")
    recorded = BagReader(bag).topics["/bench"].message_count
    shutil.rmtree(bag)
    return {
        "published": pub["published"],
        "bare": json.loads(lines[-1])["received"],
        "recorded": recorded,
    }


def intake_keys(env: dict[str, str], rounds: int) -> str:
    """The rig's mix recorded in this process by the intake paths, alternating; BENCH keys."""
    from leaf_bag.intake import RECORDER_COALESCE_S

    runs = bags_mix.compare_paths(env, rounds=rounds)
    old = sorted(r["us_per_msg"] for r in runs["executor"])
    new = sorted(r["us_per_msg"] for r in runs["thread"])
    ratios = sorted(
        a["us_per_msg"] / b["us_per_msg"] for a, b in zip(runs["executor"], runs["thread"])
    )
    med = lambda v: v[len(v) // 2]  # noqa: E731
    lost = sum(r["lost"] for path in runs.values() for r in path)
    per_turn = sorted(r["us_per_msg"] for r in runs["thread0"])
    c_ratios = sorted(
        a["us_per_msg"] / b["us_per_msg"] for a, b in zip(runs["thread0"], runs["thread"])
    )
    turns = [med(sorted(r["turns_per_s"] for r in runs[p])) for p in ("thread0", "thread")]
    print(
        f"intake, CPU of the recording process per recorded message (all its threads), "
        f"{bags_mix.RATE} msg/s offered on {len(bags_mix.TOPICS)} topics: executor callbacks "
        f"{med(old):.1f} us (runs {', '.join(f'{v:.1f}' for v in old)}), intake thread "
        f"{med(new):.1f} us (runs {', '.join(f'{v:.1f}' for v in new)}); ratio per pair "
        f"{', '.join(f'{v:.2f}' for v in ratios)} (median {med(ratios):.2f}); lost {lost}",
        flush=True,
    )
    print(
        f"intake_coalesce: old {med(per_turn):.1f} us (a turn per wake-up, {turns[0]:.0f} "
        f"turns/s), new {med(new):.1f} us ({1e3 * RECORDER_COALESCE_S:.0f} ms "
        f"coalescing, {turns[1]:.0f} turns/s) CPU per recorded message: ratio "
        f"{med(c_ratios):.2f}x (per pair {', '.join(f'{v:.2f}' for v in c_ratios)})",
        flush=True,
    )
    disc = bags_mix.discover_cost(env)
    print(
        f"discovery poll (every 100 ms), the mix's {len(bags_mix.TOPICS)} topics: every "
        f"publisher's QoS each poll {disc['old']:.0f} us, only on a changed count / QoS event / "
        f"every 10th poll {disc['new']:.0f} us of CPU; ratio {disc['old'] / disc['new']:.2f}",
        flush=True,
    )
    return (
        f"intake_us_old={med(old):.1f} intake_us_new={med(new):.1f} "
        f"intake_ratio={med(ratios):.2f} coalesce_us_old={med(per_turn):.1f} "
        f"coalesce_ratio={med(c_ratios):.2f} discover_us_old={disc['old']:.0f} "
        f"discover_us_new={disc['new']:.0f}"
    )


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--publish", nargs=4)
    p.add_argument("--bare", nargs=2)
    p.add_argument("--seconds", type=float, default=10.0, help="duration of the 1k/4k loads")
    p.add_argument("--intake-only", action="store_true", help="only the CPU per message")
    p.add_argument("--rounds", type=int, default=3, help="old/new pairs of the intake bench")
    ns = p.parse_args()
    if ns.publish:
        publish(ns.publish[0], ns.publish[1], float(ns.publish[2]), float(ns.publish[3]))
        return
    if ns.bare:
        bare(*ns.bare)
        return
    machine.announce()
    env = _env(int(os.environ.get("BENCH_DOMAIN", 150 + os.getpid() % 50)))
    if ns.intake_only:
        print(f"BENCH bags {intake_keys(env, ns.rounds)}")
        return
    work = Path(tempfile.mkdtemp(prefix="bench_bags_"))
    try:
        results = {}
        for name, rate in (("1k", 1000.0), ("4k", 4000.0)):
            r = record_run(env, work, name, "small", rate, ns.seconds)
            lost = r["published"] - r["recorded"]
            r["loss_exact"] = lost == r["reported_gaps"]
            results[name] = r
            print(
                f"{name}: recorded/published {r['recorded']}/{r['published']} "
                f"({r['published'] / r['pub_seconds']:.0f} msg/s offered); missing "
                f"{lost}, reported by sequence {r['reported_gaps']} "
                f"(exact: {r['loss_exact']}), middleware-reported {r['reported_mw_lost']}"
            )
        flood = 5.0
        ratios = []
        for _ in range(2):  # twice: one run on a shared machine is noisy
            f = flood_run(env, work, flood)
            ratios.append(f["recorded"] / f["bare"] if f["bare"] else 0.0)
            print(
                f"flood {flood:.0f} s, {f['published']} published as fast as possible: bare "
                f"raw subscriber received {f['bare']} ({f['bare'] / flood:.0f} msg/s), "
                f"recorder recorded {f['recorded']} ({f['recorded'] / flood:.0f} msg/s); "
                f"ratio {ratios[-1]:.3f}"
            )
        ratio = sum(ratios) / len(ratios)
        print(f"recorder/bare ratio, mean of {len(ratios)}: {ratio:.3f} (target >= 0.9)")
        im = record_run(env, work, "image", "image", 200.0, 5.0)
        mbps = im["bytes"] / 1e6 / im["span"] if im["span"] else 0.0
        print(
            f"images 640x480 mono8 @200 Hz, 5 s: recorded/published {im['recorded']}/"
            f"{im['published']}, reported missing {im['reported_gaps']}; {mbps:.1f} MB/s "
            f"written ({im['bytes'] / 1e6:.0f} MB in {im['span']:.2f} s)"
        )
        loss_1k = 1 - results["1k"]["recorded"] / results["1k"]["published"]
        loss_4k = 1 - results["4k"]["recorded"] / results["4k"]["published"]
        intake = intake_keys(env, ns.rounds)
        print(
            f"BENCH bags ratio={ratio:.3f} loss_1k={loss_1k:.4f} loss_4k={loss_4k:.4f} "
            f"image_mbps={mbps:.1f} {intake}"
        )
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
