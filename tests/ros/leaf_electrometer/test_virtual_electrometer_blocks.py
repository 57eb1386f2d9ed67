"""virtual_electrometer driven by the world sim's 'gap' SampleBlocks (/rig/world/electrical).

The blocks are published late on purpose (each 0.25 s after its first sample, all of a tick's
samples at once, as a starved world or DDS burst delivers them): the truth must still sit on
the stamps of the gap's own transitions, to the 2 ms sample spacing."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from test_electrometer_node import BIN, free_port, stamp

pytestmark = pytest.mark.ros

PERIOD = 2e-3  # the world's 500 Hz samples
N = 10  # samples per block (one 20 ms sim tick)
LATE_S = 0.25


def _gap(t: np.ndarray, t0: float) -> np.ndarray:
    s = np.sin(2 * math.pi * 3.0 * (t - t0))
    return np.maximum(0.0, 4e-3 * (s - 0.3) / 0.7)


def test_gap_blocks_place_the_contacts_at_their_stamps(rclpy_node, start_process):
    from leaf_interfaces.msg import ContactEvent, SampleBlock

    truth = []
    rclpy_node.create_subscription(ContactEvent, "/virtual_electrometer/truth", truth.append, 50)
    pub = rclpy_node.create_publisher(SampleBlock, "/rig/world/electrical", 1000)
    port = free_port()
    virt = start_process([str(BIN / "virtual_electrometer"), "--ros-args", "-p", f"port:={port}"])
    t0 = time.time()
    sent = {"next": t0}  # stamp of the next block's first sample

    def publish():
        while sent["next"] + N * PERIOD <= time.time() - LATE_S:
            t = sent["next"] + PERIOD * np.arange(N)
            msg = SampleBlock(
                source="model:teng", quantity="gap", unit="m", sample_period_s=PERIOD
            )
            msg.values = _gap(t, t0)
            ns = round(sent["next"] * 1e9)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            msg.header.frame_id = "world"
            pub.publish(msg)
            sent["next"] += N * PERIOD

    rclpy_node.create_timer(0.05, publish)
    assert rclpy_node.spin_until(lambda: len(truth) >= 8, timeout=40.0), virt.output()[-2000:]
    tt = np.arange(t0, sent["next"], PERIOD / 50)
    closed = _gap(tt, t0) <= 0
    changes = tt[1:][closed[1:] != closed[:-1]]
    for tr in truth:
        assert np.min(np.abs(changes - stamp(tr))) < PERIOD, (stamp(tr) - t0, changes - t0)
        assert 0.3e-9 < abs(tr.charge_c) < 1.2e-9
