"""electrometer_node against virtual_electrometer over TCP on loopback (issue 6 "done when").

The virtual instrument is driven by a gap file written here, so the truth is known twice: the
instrument publishes it (~/truth) and this test recomputes it from the file with the TENG model.
"""

from __future__ import annotations

import socket
import time
from pathlib import Path

import numpy as np
import pytest

from leaf_common.teng import TengCircuit, TengParams, contact_crossings

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[3]
BIN = ROOT / "ros_ws/install/leaf_electrometer/lib/leaf_electrometer"
PERIOD_S = 2.0
WINDOW_S = 0.025  # virtual_electrometer's truth_window_s = electrometer_node's charge window


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def gap_file(tmp_path: Path) -> tuple[Path, np.ndarray, np.ndarray]:
    """2 s of irregular flapping (5-7 Hz, varying opening), looped by the instrument."""
    t = np.arange(0, PERIOD_S + 1e-9, 0.0005)  # last row = PERIOD_S: the loop period
    f = 6.0 + 0.8 * np.sin(2 * np.pi * t / PERIOD_S)  # periodic in the loop
    phase = 2 * np.pi * np.cumsum(f) * 0.0005
    phase *= np.round(phase[-1] / (2 * np.pi)) * 2 * np.pi / phase[-1]  # whole cycles per loop
    amp = 5e-3 * (1 + 0.2 * np.sin(2 * np.pi * t / PERIOD_S))
    gap = amp * np.maximum(0.0, np.sin(phase) - 0.3) / 0.7
    path = tmp_path / "gap.csv"
    np.savetxt(path, np.column_stack([t, gap]), delimiter=",", header="time_s,gap_m", comments="")
    return path, t, gap


class Probe:
    def __init__(self, node) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        from leaf_interfaces.msg import ContactEvent, SampleBlock

        self.blocks, self.events, self.truth, self.diag = [], [], [], []
        node.create_subscription(SampleBlock, "/electrometer/samples", self.blocks.append, 50)
        node.create_subscription(ContactEvent, "/electrometer/events", self.events.append, 100)
        node.create_subscription(
            ContactEvent, "/virtual_electrometer/truth", self.truth.append, 100
        )
        node.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 50)

    def _diag(self, msg) -> None:
        for st in msg.status:
            if st.name == "/electrometer_node":
                self.diag.append({kv.key: kv.value for kv in st.values})


def stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def start_pair(start_process, tmp_path, port, points=500):
    path, _, _ = gap_file(tmp_path)
    virt = start_process(
        [
            str(BIN / "virtual_electrometer"),
            "--ros-args",
            "-p",
            f"port:={port}",
            "-p",
            f"gap_source:=file:{path}",
            "-p",
            "seed:=3",
        ]
    )
    node = start_process(
        [
            str(BIN / "electrometer_node"),
            "--ros-args",
            "-p",
            f"resource:=TCPIP::127.0.0.1::{port}::SOCKET",
            "-p",
            "function:=charge",
            "-p",
            f"block_s:={points * 0.002:g}",
            "-p",
            "timeout_s:=1.0",
        ]
    )
    return virt, node


def offline_truth(t, gap):
    """Crossings and Q(t+w)-Q(t-w) from the file, through the same TENG relations."""
    dt = 20e-6
    tt = np.arange(0, 3 * PERIOD_S, dt)
    g = np.interp(np.mod(tt, PERIOD_S), t, gap)
    q, _, _ = TengCircuit(TengParams(), dt).step(g)
    out = []
    for tc, kind in contact_crossings(tt, g):
        if PERIOD_S <= tc < 2 * PERIOD_S:  # second loop: initial transient gone
            k0, k1 = int(round((tc - WINDOW_S) / dt)), int(round((tc + WINDOW_S) / dt))
            out.append((tc - PERIOD_S, kind, q[k1] - q[k0]))
    return out


def measurable(probe):
    """Truth events the node can be held to, and the time span they are taken from.

    An event is measurable when its +-window (plus a sample) lies inside one run; events in
    the re-arm gaps between runs (~20-80 ms per 1 s run, what the 6517B buffer costs) are
    reported with NaN charge or not at all. Truth published before the probe matched, and
    the last run (its events follow its block, after the probe stopped), are outside the span.
    """
    if not probe.blocks or not probe.truth:
        return [], (0.0, 0.0)
    t_truth = [stamp(tr) for tr in probe.truth]
    runs = [(stamp(b), stamp(b) + (len(b.values) - 1) * b.sample_period_s) for b in probe.blocks]
    margin = WINDOW_S + 0.004
    span = (min(t_truth) + 0.02, min(runs[-1][0], max(t_truth) - 0.02))
    expected = [
        tr
        for tr in probe.truth
        if span[0] < stamp(tr) < span[1]
        and any(a + margin < stamp(tr) < b - margin for a, b in runs)
    ]
    return expected, span


def test_blocks_and_events_match_the_virtual_instruments_truth(
    rclpy_node, start_process, tmp_path
):
    port = free_port()
    probe = Probe(rclpy_node)  # subscribed before anything is published
    virt, node = start_pair(start_process, tmp_path, port)
    # wait for enough measurable events, not a fixed number of blocks: on a loaded machine the
    # re-arm gaps grow and fewer truth events fall inside the runs
    ok = rclpy_node.spin_until(
        lambda: (
            len(probe.blocks) >= 6
            and len(probe.events) >= 30
            and len(probe.truth) >= 45
            and len(measurable(probe)[0]) >= 25
        ),
        timeout=90.0,
    )
    assert ok, (
        len(probe.blocks),
        len(probe.events),
        len(measurable(probe)[0]),
        node.output()[-2000:],
        virt.output()[-2000:],
    )

    # sample blocks: one message per buffer run, charge in C, uniform 2 ms, counted indices
    base = probe.blocks[0].first_index  # 0 unless DDS matched after the first block
    for k, b in enumerate(probe.blocks):
        assert (b.quantity, b.unit, len(b.values)) == ("charge", "C", 500)
        assert b.sample_period_s == pytest.approx(0.002, rel=0.01)
        assert b.first_index == base + 500 * k
        assert b.source == f"6517B:TCPIP::127.0.0.1::{port}::SOCKET"
    values = np.concatenate([b.values for b in probe.blocks[1:]])
    # swing of Q over whole cycles: S sigma x/(d0+x) at the widest opening (4-6 mm) ~0.89 nC
    assert 0.8e-9 < np.nanmax(values) - np.nanmin(values) < 0.95e-9

    # the instrument's truth against the file, recomputed here: the instrument's time origin
    # is not known to the test, so find the offset that maps one onto the other, then demand
    # that every truth event lands on an offline one (0.5 ms; model step 20 us, file 0.5 ms)
    _, t, gap = gap_file(tmp_path)
    offline = offline_truth(t, gap)
    truth = sorted(probe.truth, key=stamp)
    assert len(truth) > 15

    def circ(x):
        return np.abs(np.mod(x + PERIOD_S / 2, PERIOD_S) - PERIOD_S / 2)

    def fit(offset):
        return max(min(circ(stamp(tr) - offset - o[0]) for o in offline) for tr in truth)

    offset = min((stamp(truth[0]) - o[0] for o in offline), key=fit)
    assert fit(offset) < 0.5e-3
    for tr in truth:
        o = min(offline, key=lambda o: circ(stamp(tr) - offset - o[0]))
        assert (tr.kind == tr.IMPACT) == (o[1] == "impact")
        assert tr.charge_c == pytest.approx(o[2], rel=0.01)  # same relations, same window

    # events of the node against the truth: kind, time within 5 ms, charge within 5 %
    t_truth = np.array([stamp(tr) for tr in probe.truth])
    expected, span = measurable(probe)
    assert len(expected) >= 25
    hits = 0
    dts = []
    for ev in probe.events:
        if not span[0] < stamp(ev) < span[1]:
            continue
        assert ev.source == ev.SOURCE_ELECTRICAL and ev.peak_unit == "C"
        assert ev.load_ohm == pytest.approx(10e6)
        same = [k for k, tr in enumerate(probe.truth) if tr.kind == ev.kind]
        j = min(same, key=lambda k: abs(t_truth[k] - stamp(ev)))
        dts.append(round(stamp(ev) - t_truth[j], 4))
        if abs(t_truth[j] - stamp(ev)) < 0.005 and np.isfinite(ev.charge_c):
            hits += 1
            assert ev.charge_c == pytest.approx(probe.truth[j].charge_c, rel=0.05)
            assert (ev.charge_c < 0) == (ev.kind == ev.IMPACT)
    # recall on measurable events: the bar for detection (0.95); precision is covered
    # by the charge/kind/time asserts on every hit and by the count below
    assert hits >= 0.95 * len(expected), (hits, len(expected), dts)
    in_span = [ev for ev in probe.events if span[0] < stamp(ev) < span[1]]
    assert len(in_span) <= len([tr for tr in probe.truth if span[0] < stamp(tr) < span[1]]) + 1
    assert np.diff([e.index for e in probe.events]).tolist() == [1] * (len(probe.events) - 1)
    # every block counts the events sent before it, so a subscriber knows it holds all that the
    # samples so far complete: an event stamped more than the detector's hold-back before the
    # block's last sample was sent before it (index below the block's count), one after it not
    counts = [b.events_published for b in probe.blocks]
    assert counts == sorted(counts) and counts[-1] > 0
    for b in probe.blocks:
        end = stamp(b) + b.sample_period_s * len(b.values)
        early = [e.index for e in probe.events if stamp(e) < end - 0.1]
        assert all(i < b.events_published for i in early), (b.events_published, early[-3:])
        later = [e.index for e in probe.events if stamp(e) > end]
        assert all(i >= b.events_published for i in later), (b.events_published, later[:3])

    rclpy_node.spin_until(lambda: len(probe.diag) >= 2, timeout=10.0)
    d = probe.diag[-1]
    assert d["connected"] == "True" and d["malformed"] == "0" and d["reconnects"] == "0"
    # the rate is a definition of the blocks, not a wall-clock figure: the timer trigger's
    # period (interval_s default 2 ms), 500 readings per run, runs numbered without a gap
    assert float(d["readings_per_s"]) >= 0.0  # reported (its value depends on the machine)
    # the instrument's period in host seconds: the timer setting through the clock's drift
    assert all(b.sample_period_s == pytest.approx(0.002, rel=2e-4) for b in probe.blocks)
    assert {len(b.values) for b in probe.blocks} == {500}
    assert np.diff([b.first_index for b in probe.blocks]).tolist() == [500] * (
        len(probe.blocks) - 1
    )


def test_link_drop_and_recovery(rclpy_node, start_process, tmp_path):
    port = free_port()
    probe = Probe(rclpy_node)
    virt, node = start_pair(start_process, tmp_path, port, points=100)
    assert rclpy_node.spin_until(lambda: len(probe.blocks) >= 3, timeout=60.0), node.output()
    virt.stop()  # the adapter goes away (power cycle): the link drops mid-run
    n_before = len(probe.blocks)
    assert rclpy_node.spin_until(
        lambda: any(d["connected"] == "False" for d in probe.diag[-2:]), timeout=20.0
    ), node.output()[-3000:]
    time.sleep(1.0)
    start_process(
        [
            str(BIN / "virtual_electrometer"),
            "--ros-args",
            "-p",
            f"port:={port}",
            "-p",
            "gap_source:=flap:freq_hz=5",
            "-p",
            "seed:=4",
        ]
    )
    assert rclpy_node.spin_until(
        lambda: (
            len(probe.blocks) >= n_before + 3 and any(d["reconnects"] != "0" for d in probe.diag)
        ),
        timeout=60.0,
    ), node.output()[-3000:]
    # the outage is booked with the first run read after the reconnect
    rclpy_node.spin_until(
        lambda: (
            probe.diag[-1]["connected"] == "True" and float(probe.diag[-1]["outage_total_s"]) > 1.0
        ),
        timeout=15.0,
    )
    d = probe.diag[-1]
    assert int(d["reconnects"]) >= 1
    assert float(d["link_gap_s"]) > 0.0
    assert float(d["outage_total_s"]) > 1.0  # at least the second we waited
    # every run read is published once, in order, before and after the drop: the run cut by
    # the drop was never read back, so it has no index (its samples died in the instrument)
    idx = [b.first_index for b in probe.blocks]
    assert np.diff(idx).tolist() == [100] * (len(idx) - 1), idx
    assert node.p.poll() is None  # the node kept running


def test_bad_parameter_is_refused_with_a_reason(start_process):
    proc = start_process(
        [str(BIN / "electrometer_node"), "--ros-args", "-p", "function:=temperature"]
    )
    proc.p.wait(timeout=30)
    assert proc.p.returncode != 0
    assert "function='temperature' is not allowed" in proc.output()
