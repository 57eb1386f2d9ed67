"""virtual_electrometer driven by /rig/world/state (its default gap source)."""

from __future__ import annotations

import math
import time

import pytest
from test_electrometer_node import BIN, free_port, stamp

from leaf_electrometer.keithley6517b import Keithley6517B

pytestmark = pytest.mark.ros


def test_gap_from_the_world_state_topic(rclpy_node, start_process):
    from leaf_interfaces.msg import ContactEvent, HybridState

    truth = []
    rclpy_node.create_subscription(ContactEvent, "/virtual_electrometer/truth", truth.append, 50)
    pub = rclpy_node.create_publisher(HybridState, "/rig/world/state", 1000)
    port = free_port()
    virt = start_process([str(BIN / "virtual_electrometer"), "--ros-args", "-p", f"port:={port}"])
    sent = []  # (wall time, in_contact) of what we published

    t0 = time.time()

    def publish():
        now = rclpy_node.get_clock().now()  # a live world stamps its states with wall time
        t_wall = now.nanoseconds * 1e-9
        s = math.sin(2 * math.pi * 4.0 * (t_wall - t0))  # the content belongs to the stamp
        msg = HybridState(gap_m=max(0.0, 4e-3 * (s - 0.3) / 0.7), in_contact=s <= 0.3)
        msg.header.stamp = now.to_msg()
        pub.publish(msg)
        sent.append((t_wall, msg.in_contact))

    rclpy_node.create_timer(0.002, publish)
    assert rclpy_node.spin_until(lambda: len(truth) >= 8, timeout=40.0), virt.output()[-2000:]
    # every truth event sits on a transition we published: between the last state before it
    # and the first after it (a loaded machine may delay our 2 ms timer). +- 20 ms: on a busy
    # machine we saw DDS hand the instrument states ~20 ms apart around a transition;
    # transitions are >= 100 ms apart, so the association is still unambiguous
    changes = [(t0, t) for (t, c), (t0, c0) in zip(sent[1:], sent[:-1]) if c != c0]
    kinds = [tr.kind for tr in truth]
    assert all(a != b for a, b in zip(kinds, kinds[1:]))  # impact, separation, impact, ...
    for tr in truth:
        assert any(a - 0.02 < stamp(tr) < b + 0.02 for a, b in changes), (
            stamp(tr) % 100,
            [(round(a % 100, 4), round(b % 100, 4)) for a, b in changes],
            [(round(stamp(x) % 100, 4), x.kind) for x in truth],
            round(sent[0][0] % 100, 3),
        )
        # Q(t+w)-Q(t-w): 0.87 nC for this motion (1.4 mm opening 10 ms after the crossing);
        # less when our timer stalled and the instrument interpolated over the missing states
        assert 0.5e-9 < abs(tr.charge_c) < 0.9e-9
    # and the SCPI side answers while the topic drives it
    k = Keithley6517B(f"TCPIP::127.0.0.1::{port}::SOCKET")
    try:
        assert "6517B" in k.id
    finally:
        k.close()
