"""SIGKILL during a 1 kHz recording: after reindex every message older than 1 s before the
kill is present and decodes (the recorder flushes its chunks at least twice a second)."""

from __future__ import annotations

import os
import signal
import time

import pytest
from bag_helpers import exe, wait_for

pytestmark = pytest.mark.ros


def test_sigkill_loses_at_most_the_last_second(rclpy_node, start_process, tmp_path):
    from std_msgs.msg import String

    node = rclpy_node
    out = tmp_path / "killed"
    rec = start_process([exe("recorder"), "--topics", "/fast", "-o", str(out),
                         "--node-name", "killrec"])
    pub = node.create_publisher(String, "/fast", 1000)
    wait_for(lambda: pub.get_subscription_count() > 0, 20, "recorder on /fast",
             lambda t: node.spin_until(lambda: False, t))
    sent: list[float] = []  # wall time of each publish; message i carries "i"
    period = 1e-3
    t0 = time.monotonic()
    kill_at = t0 + 3.0
    i = 0
    while True:
        now = time.monotonic()
        if now >= kill_at:
            os.kill(rec.p.pid, signal.SIGKILL)
            killed = time.monotonic()
            break
        target = t0 + i * period
        if now < target:
            time.sleep(target - now)
        pub.publish(String(data=str(i)))
        sent.append(time.monotonic())
        i += 1
    rec.p.wait(10)
    assert rec.p.returncode == -signal.SIGKILL

    from leaf_bag.cli import main
    assert main(["reindex", str(out)]) == 0
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    (f,) = out.glob("*.mcap")
    with open(f, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        got = [int(dec.data) for _, _, _, dec in reader.iter_decoded_messages()]
    old = [k for k, t in enumerate(sent) if t < killed - 1.0]
    assert len(old) > 1500  # ~2 s of 1 kHz (the rate is not asserted, only the coverage)
    missing = sorted(set(old) - set(got))
    assert not missing, f"{len(missing)} messages older than 1 s lost, first {missing[:5]}"
    assert got == sorted(got) and len(got) == len(set(got))
