"""scope_node against the virtual scope served by virtual_electrometer (same TENG signal)."""

from __future__ import annotations

import numpy as np
import pytest
from test_electrometer_node import BIN, free_port, stamp

pytestmark = pytest.mark.ros


def test_scope_blocks_and_events(rclpy_node, start_process):
    from leaf_interfaces.msg import ContactEvent, SampleBlock

    blocks, events, truth = [], [], []
    rclpy_node.create_subscription(SampleBlock, "/scope/samples", blocks.append, 10)
    rclpy_node.create_subscription(ContactEvent, "/scope/events", events.append, 50)
    rclpy_node.create_subscription(ContactEvent, "/virtual_electrometer/truth", truth.append, 50)
    port, scope_port = free_port(), free_port()
    start_process(
        [
            str(BIN / "virtual_electrometer"),
            "--ros-args",
            "-p",
            f"port:={port}",
            "-p",
            f"scope_port:={scope_port}",
            "-p",
            "gap_source:=flap:freq_hz=5",
        ]
    )
    node = start_process(
        [
            str(BIN / "scope_node"),
            "--ros-args",
            "-p",
            f"resource:=TCPIP::127.0.0.1::{scope_port}::SOCKET",
            "-p",
            "points:=20000",
            "-p",
            "timebase_s_per_div:=0.03",
        ]
    )
    assert rclpy_node.spin_until(lambda: len(blocks) >= 3 and len(events) >= 4, timeout=60.0), (
        node.output()[-2000:]
    )
    for k, b in enumerate(blocks):
        assert b.first_index == blocks[0].first_index + 20000 * k
        assert (b.quantity, b.unit, len(b.values)) == ("voltage", "V", 20000)
        assert b.sample_period_s == pytest.approx(0.3 / 20000)
        assert b.source.endswith(":CHAN1")
    peak = max(np.nanmax(np.abs(b.values)) for b in blocks)
    assert 5.0 < peak < 20.0  # V = I R: ~1 uA into 10 MOhm (teng.py defaults)
    t_truth = np.array([stamp(t) for t in truth])
    for ev in events:
        if t_truth.size and t_truth.min() < stamp(ev) < t_truth.max():
            assert np.min(np.abs(t_truth - stamp(ev))) < 0.01
        assert ev.peak_unit == "V"
