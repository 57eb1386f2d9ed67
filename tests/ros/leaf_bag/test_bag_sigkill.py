"""SIGKILL during a 1 kHz recording: metadata.yaml, as the killed recorder left it, counts
every message older than 1 s before the kill (it is rewritten at every flush); `info` reads the
bag as it is and warns; after reindex every such message is present and decodes in rosbags and
mcap (the recorder flushes its chunks at least twice a second)."""

from __future__ import annotations

import os
import signal
import time

import pytest
from bag_helpers import exe, wait_for

pytestmark = pytest.mark.ros


def test_sigkill_loses_at_most_the_last_second(rclpy_node, start_process, tmp_path, capsys):
    from std_msgs.msg import String

    node = rclpy_node
    out = tmp_path / "killed"
    rec = start_process(
        [exe("recorder"), "--topics", "/fast", "-o", str(out), "--node-name", "killrec"]
    )
    pub = node.create_publisher(String, "/fast", 1000)
    wait_for(
        lambda: pub.get_subscription_count() > 0,
        20,
        "recorder on /fast",
        lambda t: node.spin_until(lambda: False, t),
    )
    sent: list[float] = []  # wall time of each publish; message i carries "i"
    period = 1e-3
    t0 = time.monotonic()
    kill_at = t0 + 3.0
    i = 0
    while True:
        now = time.monotonic()
        if now >= kill_at:
            os.kill(rec.p.pid, signal.SIGKILL)
            killed, killed_wall = time.monotonic(), time.time()
            break
        target = t0 + i * period
        if now < target:
            time.sleep(target - now)
        pub.publish(String(data=str(i)))
        sent.append(time.monotonic())
        i += 1
    rec.p.wait(10)
    assert rec.p.returncode == -signal.SIGKILL

    old = [k for k, t in enumerate(sent) if t < killed - 1.0]
    assert len(old) > 1500  # ~2 s of 1 kHz (the rate is not asserted, only the coverage)
    from leaf_bag import metadata as md

    left = md.load(out / "metadata.yaml")  # what rosbag2 would trust
    (topic,) = [t for t in left.topics if t.name == "/fast"]
    assert topic.message_count >= len(old) and left.message_count >= len(old)
    assert left.files[0].message_count == left.message_count
    assert left.starting_time_ns + left.duration_ns >= (killed_wall - 1.0) * 1e9

    from leaf_bag.cli import main

    capsys.readouterr()
    assert main(["info", str(out)]) == 0
    shown = capsys.readouterr()
    assert "Topic: /fast" in shown.out and "ros2 bag reindex" in shown.err, shown
    assert main(["reindex", str(out)]) == 0
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([out], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        by_rosbags = [
            int(reader.deserialize(raw, c.msgtype).data) for c, _, raw in reader.messages()
        ]
    assert set(old) <= set(by_rosbags)
    assert topic.message_count <= len(by_rosbags)  # the metadata claimed nothing not there
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (f,) = out.glob("*.mcap")
    with open(f, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        got = [int(dec.data) for _, _, _, dec in reader.iter_decoded_messages()]
    missing = sorted(set(old) - set(got))
    assert not missing, f"{len(missing)} messages older than 1 s lost, first {missing[:5]}"
    assert got == sorted(got) and len(got) == len(set(got))
