"""compare_node on a private domain: publish model + measurement, get metrics, summary on SIGINT,
and the live metrics equal the offline computation (same core) on the same messages."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest

pytestmark = pytest.mark.ros

EXE = "ros_ws/install/leaf_lab/lib/leaf_lab/compare_node"
T0 = 1000.0  # stamps far from 0: nothing may assume t starts at 0


def _stamp(msg, t):
    ns = round(t * 1e9)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)


def _messages(f_meas: float, duration_s: float = 5.0):
    """Time-ordered (topic, msg) of duration_s: model at 250 Hz, tracking at 200 fps, impacts."""
    from leaf_interfaces.msg import ContactEvent, HybridState, TrackedLeaves

    out = []
    for t in np.arange(0, duration_s, 1 / 250):
        m = HybridState()
        _stamp(m, T0 + t)
        m.artificial.y_c_m = -0.02 + 0.01 * math.cos(2 * math.pi * 4.0 * t)
        m.natural.y_c_m = -0.03 + 0.008 * math.cos(2 * math.pi * 5.0 * t)
        m.artificial.theta_e_rad = math.asin(m.artificial.y_c_m / 0.06)
        m.natural.theta_e_rad = math.asin(m.natural.y_c_m / 0.07)
        m.gap_m = max(0.0, 3e-3 * math.sin(2 * math.pi * 4.0 * t))
        m.artificial.phi_rad = -0.3
        out.append((t, "/model/state", m))
    for k, t in enumerate(np.arange(0.125, duration_s, 0.25)):  # gap 0 at t = 1/8 + k/4
        e = ContactEvent(kind=ContactEvent.IMPACT, source=ContactEvent.SOURCE_MODEL, index=k)
        _stamp(e, T0 + t)
        out.append((t, "/model/contacts", e))
    rng = np.random.default_rng(5)
    for k, t in enumerate(np.arange(0, duration_s, 1 / 200)):
        m = TrackedLeaves(frame_index=k, separation_valid=True)
        _stamp(m, T0 + t)
        for pose, f, amp, y0, lever in (
            (m.artificial, f_meas, 0.01, -0.02, 0.06),
            (m.natural, 5.0, 0.008, -0.03, 0.07),
        ):
            pose.valid = True
            pose.y_c_m = y0 + amp * math.cos(2 * math.pi * f * t) + rng.normal(0, 1e-4)
            pose.lamina_angle_rad = math.asin(pose.y_c_m / lever)
            pose.x_c_m = 0.05
        m.separation_m = max(0.0, 3e-3 * math.sin(2 * math.pi * f_meas * t))
        # the model's gap definition: (gamma_A - gamma_N) * 0.06 m
        m.natural.chord_angle_rad = -0.4
        m.artificial.chord_angle_rad = -0.4 + m.separation_m / 0.060
        out.append((t, "/tracking/leaves", m))
    out.sort(key=lambda x: x[0])
    return [(topic, msg) for _, topic, msg in out]


TYPES = {
    "/model/state": "leaf_interfaces/msg/HybridState",
    "/model/contacts": "leaf_interfaces/msg/ContactEvent",
    "/tracking/leaves": "leaf_interfaces/msg/TrackedLeaves",
    "/compare/metrics": "leaf_interfaces/msg/ComparisonMetrics",
    "/compare/intake": "std_msgs/msg/String",
    "/electrometer/samples": "leaf_interfaces/msg/SampleBlock",
    "/electrometer/events": "leaf_interfaces/msg/ContactEvent",
}


def write_bag(path, msgs):
    """A rosbag2 bag (the project's writer) of (topic, msg), log time = header stamp."""
    from rclpy.serialization import serialize_message

    from leaf_bag.metadata import TopicInfo
    from leaf_bag.writer import BagWriter

    with BagWriter(path) as w:
        for topic in sorted({t for t, _ in msgs}):
            w.add_topic(TopicInfo(name=topic, type=TYPES[topic]))
        log_ns = 0
        for topic, m in msgs:
            if hasattr(m, "header"):  # else (std_msgs/String) the previous message's time
                log_ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
            w.write(topic, serialize_message(m), log_ns)


def test_compare_node_metrics_summary_and_offline_equality(rclpy_node, start_process, tmp_path):
    from rclpy.qos import QoSProfile

    from leaf_interfaces.msg import ComparisonMetrics, ContactEvent, HybridState, TrackedLeaves
    from leaf_lab.compare import ingest
    from leaf_lab.compare.config import CompareConfig
    from leaf_lab.compare.data import CompareData
    from leaf_lab.compare.window import LIVE_ONLY_FIELDS, MESSAGE_FIELDS, compute_window

    out_dir = tmp_path / "summary"
    proc = start_process(
        [
            EXE,
            "--ros-args",
            "-p",
            "window_s:=2.0",
            "-p",
            "rate_hz:=10.0",
            "-p",
            "contact_gap_m:=0.0002",
            "-p",
            f"output_dir:={out_dir}",
        ]
    )
    qos = QoSProfile(depth=6000)
    pubs = {
        "/model/state": rclpy_node.create_publisher(HybridState, "/model/state", qos),
        "/model/contacts": rclpy_node.create_publisher(ContactEvent, "/model/contacts", qos),
        "/tracking/leaves": rclpy_node.create_publisher(TrackedLeaves, "/tracking/leaves", qos),
    }
    got: list = []
    rclpy_node.create_subscription(ComparisonMetrics, "/compare/metrics", got.append, 100)
    from diagnostic_msgs.msg import DiagnosticArray

    diag: list = []
    rclpy_node.create_subscription(
        DiagnosticArray,
        "/diagnostics",
        lambda m: diag.extend(s for s in m.status if "compare_node" in s.name),
        100,
    )
    assert rclpy_node.spin_until(
        lambda: (
            all(p.get_subscription_count() for p in pubs.values())
            and rclpy_node.count_publishers("/compare/metrics") > 0
        ),
        30.0,
    ), proc.output()

    msgs = _messages(f_meas=4.0)
    for i in range(0, len(msgs), 100):  # paced so that no reliable queue overflows
        for topic, m in msgs[i : i + 100]:
            pubs[topic].publish(m)
        rclpy_node.spin_until(lambda: False, 0.05)
    last = T0 + 5 - 1 / 200 - 0.2  # newest tracking stamp minus settle_s
    assert rclpy_node.spin_until(
        lambda: got and ingest.stamp_s(got[-1].header) >= last - 1e-6, 30.0
    ), proc.output()
    # the summary (JSON, Markdown, five figures) takes 10-20 s at a load average of 20
    assert proc.stop(timeout=90.0) == 0
    out = proc.output()
    assert "summary written" in out, out

    final = got[-1]
    assert final.window_s == 2.0 and final.samples_measured == pytest.approx(400, abs=1)
    # noise 0.1 mm on y_c -> rms ~1e-4; equal motion otherwise
    assert final.rms_yc_artificial_m < 2e-4 and final.agreement_score > 0.9
    assert final.freq_artificial_model_hz == pytest.approx(4.0, abs=0.1)
    assert final.impact_rate_model_hz == pytest.approx(4.0, abs=0.6)
    assert final.outcome_model == final.outcome_measured == "multiple_impacts"

    # The same messages through the same core offline give the very same numbers.
    cfg = CompareConfig(window_s=2.0, rate_hz=10.0, contact_gap_m=0.0002)
    data = CompareData()
    for topic, m in msgs:
        {
            "/model/state": lambda m: ingest.add_model_state(data, m),
            "/model/contacts": lambda m: ingest.add_model_contact(data, m),
            "/tracking/leaves": lambda m: ingest.add_tracked_leaves(data, m, cfg),
        }[topic](m)
    checked = 0
    for live in got:
        off = compute_window(data, ingest.stamp_s(live.header), cfg)
        if live.samples_measured != off.samples_measured:
            continue  # a window computed while its samples were still arriving (start only)
        for name in MESSAGE_FIELDS:
            if name in LIVE_ONLY_FIELDS:
                continue  # when the live node computed the window, not what it computed
            a, b = getattr(live, name), getattr(off, name)
            if isinstance(b, float):
                assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, abs=1e-12), name
            else:
                assert a == b, name
        checked += 1
    assert checked >= len(got) // 2 and checked >= 3

    # analyze on a bag of the same messages + the live metrics reproduces every live window.
    bag = tmp_path / "run_bag"
    write_bag(bag, msgs + [("/compare/metrics", m) for m in got])
    from leaf_lab.analyze import main as analyze_main

    assert (
        analyze_main([str(bag), "--out", str(tmp_path / "offline"), "--contact-gap-m", "0.0002"])
        == 0
    )
    lv = json.loads((tmp_path / "offline" / "summary.json").read_text())["live_vs_offline"]
    assert lv["equal"] and lv["compared"] == checked, lv

    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["windows"]["count"] == len(got)
    # what the node took of its inputs: every message sent, none lost (raw /model/state too)
    inputs = summary["live"]["inputs"]
    sent = {t: sum(1 for x, _ in msgs if x == t) for t in pubs}
    for topic, n in sent.items():
        got_in = {k: inputs[topic][k] for k in ("received", "sequence_gaps", "middleware_lost")}
        assert got_in == dict(received=n, sequence_gaps=0, middleware_lost=0), (topic, inputs)
        stamps = [ingest.stamp_s(m.header) for x, m in msgs if x == topic]
        span = (inputs[topic]["first_stamp_ns"], inputs[topic]["newest_stamp_ns"])
        assert span == (round(min(stamps) * 1e9), round(max(stamps) * 1e9)), (topic, span)
    assert summary["live"]["lost_inputs"] == 0
    # analyze puts those counts beside the bag's: a bag of 40 model states fewer than the live
    # node took is said, in words (the final /compare/intake as the recorder would keep it)
    from std_msgs.msg import String

    doc = String(data=json.dumps({"final": True, "inputs": inputs}))
    short = [x for k, x in enumerate(msgs) if not (x[0] == "/model/state" and 100 <= k < 140)]
    lost = len(msgs) - len(short)
    bag2 = tmp_path / "short_bag"
    write_bag(bag2, short + [("/compare/intake", doc)])
    assert (
        analyze_main([str(bag2), "--out", str(tmp_path / "short"), "--contact-gap-m", "2e-4"]) == 0
    )
    lv2 = json.loads((tmp_path / "short" / "summary.json").read_text())["live_vs_offline"]
    assert lv2["inputs"]["/model/state"]["bag_messages"] == sent["/model/state"] - lost, lv2
    assert lv2["inputs_notes"] == [
        f"/model/state: within the stamps the live node took, the bag holds {lost} message(s) "
        "fewer than it took"
    ], lv2
    # the node's own lag: every published window, node clock minus window end (these messages
    # carry stamps of long ago: far behind, and said so)
    live = summary["live"]
    assert live["windows"] == len(got) and live["behind_s"]["p50"] > live["behind_warn_s"]
    assert 0 < live["compute_s"]["p50"] < live["compute_s"]["max"] + 1e-12
    assert "after the window end" in out, out
    assert diag, "no /diagnostics from compare_node"
    vals = {kv.key: kv.value for kv in diag[-1].values}
    assert float(vals["behind_s"]) > 1.0 and "behind the measurement" in diag[-1].message
    assert float(vals["compute_ms"]) > 0
    assert summary["whole_run"]["agreement_score"] > 0.9
    for name in (
        "summary.md",
        "deflection.png",
        "voltage_separation.png",
        "events.png",
        "impact_rate.png",
    ):
        assert (out_dir / name).stat().st_size > 1000, name


def test_compare_node_rejects_bad_parameters(rclpy_node, start_process):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    proc = start_process([EXE, "--ros-args", "-r", "__node:=compare_probe"])
    cli = rclpy_node.create_client(SetParameters, "/compare_probe/set_parameters")
    assert rclpy_node.spin_until(cli.service_is_ready, 30.0), proc.output()
    req = SetParameters.Request(
        parameters=[
            Parameter("offset_mode", value="guess").to_parameter_msg(),
            Parameter("freq_min_hz", value=60.0).to_parameter_msg(),
            Parameter("window_s", value=8.0).to_parameter_msg(),
        ]
    )
    # A request sent just after discovery can lose its response (the server's reply writer not
    # yet matched with our reader; a known DDS race): ask again, up to three times.
    for _ in range(3):
        fut = cli.call_async(req)
        if rclpy_node.spin_until(fut.done, 10.0):
            break
    assert fut.done(), proc.output()
    res = fut.result().results
    assert not res[0].successful and (
        res[0].reason == "offset_mode='guess' is not allowed; one of fixed, estimate"
    )
    assert not res[1].successful and "freq_min_hz=60.0 must be below" in res[1].reason
    assert res[2].successful
    time.sleep(0)  # nothing to wait for: the fixture stops the node


def test_compare_node_under_use_sim_time(rclpy_node, start_process):
    """With use_sim_time the windows tick on /clock (a replayed bag), not on the wall clock:
    no /clock, no metrics; /clock advancing, metrics."""
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock

    from leaf_interfaces.msg import ComparisonMetrics, HybridState, TrackedLeaves

    proc = start_process(
        [
            EXE,
            "--ros-args",
            "-p",
            "use_sim_time:=true",
            "-p",
            "window_s:=1.0",
            "-p",
            "rate_hz:=5.0",
        ]
    )
    qos = QoSProfile(depth=6000)
    pubs = {
        "/model/state": rclpy_node.create_publisher(HybridState, "/model/state", qos),
        "/tracking/leaves": rclpy_node.create_publisher(TrackedLeaves, "/tracking/leaves", qos),
    }
    clock = rclpy_node.create_publisher(Clock, "/clock", 10)
    got: list = []
    rclpy_node.create_subscription(ComparisonMetrics, "/compare/metrics", got.append, 100)
    assert rclpy_node.spin_until(
        lambda: (
            all(p.get_subscription_count() for p in pubs.values())
            and clock.get_subscription_count() > 0
        ),
        30.0,
    ), proc.output()
    msgs = [(topic, m) for topic, m in _messages(4.0) if topic in pubs]
    for topic, m in msgs[:1500]:
        pubs[topic].publish(m)
    rclpy_node.spin_until(lambda: bool(got), 2.0)
    assert not got  # the sim clock has not moved: the timer never fired
    for k in range(100):
        c = Clock()
        c.clock.sec, c.clock.nanosec = 1000 + k // 10, (k % 10) * 100_000_000
        clock.publish(c)
        if rclpy_node.spin_until(lambda: bool(got), 0.05):
            break
    assert got, proc.output()
    assert got[0].samples_model > 0 and got[0].samples_measured > 0


def _electrometer(stop_s: float, block_s: float = 0.5, hold_s: float = 0.09):
    """An electrometer's (block, its events) of [0, stop_s): 500 Hz voltage blocks of block_s
    and, per model impact, an impact 3 ms and a separation 60 ms later, each sent with the
    block after whose samples the detector would have published it (peak < last - hold_s)."""
    from leaf_interfaces.msg import ContactEvent, SampleBlock

    rng = np.random.default_rng(2)
    times = [(t + 0.003, 0) for t in np.arange(0.125, 30, 0.25)]
    times = sorted(times + [(t + 0.06, 1) for t, _ in times])
    out, sent, n = [], 0, int(round(block_s * 500))
    for t0 in np.arange(0.0, stop_s - 1e-9, block_s):
        last = t0 + (n - 1) * 0.002
        events = []
        while times[sent][0] < last - hold_s:
            t, kind = times[sent]
            e = ContactEvent(kind=kind, source=ContactEvent.SOURCE_ELECTRICAL, index=sent)
            e.charge_c, e.energy_j, e.load_ohm = (-0.5e-9 if kind == 0 else 0.5e-9), 0.0, 1e7
            _stamp(e, T0 + t)
            events.append(e)
            sent += 1
        b = SampleBlock(quantity="voltage", unit="V", sample_period_s=0.002)
        b.first_index, b.events_published = int(round(t0 * 500)), sent
        b.values = (0.01 * rng.standard_normal(n)).tolist()
        _stamp(b, T0 + t0)
        out.append((last, b, events))
    return out


def test_electrical_terms_end_where_the_electrometers_events_are_complete(
    rclpy_node, start_process, tmp_path
):
    """The windows follow the mechanical streams (never held back by the electrometer); the
    electrical terms end at T_e (electrical_lag_s): a block taken before its events (sent here
    ticks apart, the order reversed) waits for them, so no live window lacks one; analyze
    recomputes every window, T_e included, exactly from the bag; an electrometer that stopped
    (5 s behind) gives NaN electrical terms and says so on /diagnostics."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.qos import QoSProfile

    from leaf_interfaces.msg import (
        ComparisonMetrics,
        ContactEvent,
        HybridState,
        SampleBlock,
        TrackedLeaves,
    )
    from leaf_lab.analyze import main as analyze_main
    from leaf_lab.compare import ingest
    from leaf_lab.compare.window import EVENT_LOOKAHEAD_S

    out_dir = tmp_path / "summary"
    proc = start_process(
        [EXE, "--ros-args", "-p", "window_s:=1.0", "-p", "rate_hz:=10.0"]
        + ["-p", "contact_gap_m:=0.0002", "-p", f"output_dir:={out_dir}"]
    )
    qos = QoSProfile(depth=6000)
    pubs = {
        "/model/state": rclpy_node.create_publisher(HybridState, "/model/state", qos),
        "/model/contacts": rclpy_node.create_publisher(ContactEvent, "/model/contacts", qos),
        "/tracking/leaves": rclpy_node.create_publisher(TrackedLeaves, "/tracking/leaves", qos),
        "/electrometer/samples": rclpy_node.create_publisher(
            SampleBlock, "/electrometer/samples", qos
        ),
        "/electrometer/events": rclpy_node.create_publisher(
            ContactEvent, "/electrometer/events", qos
        ),
    }
    got: list = []
    rclpy_node.create_subscription(ComparisonMetrics, "/compare/metrics", got.append, 100)
    diag: list = []
    rclpy_node.create_subscription(
        DiagnosticArray,
        "/diagnostics",
        lambda m: diag.extend(s for s in m.status if "compare_node" in s.name),
        100,
    )
    assert rclpy_node.spin_until(
        lambda: (
            all(p.get_subscription_count() for p in pubs.values())
            and rclpy_node.count_publishers("/compare/metrics") > 0
        ),
        30.0,
    ), proc.output()
    duration, stop = 9.0, 3.0
    mech = _messages(4.0, duration)
    blocks = _electrometer(stop)
    # in stamp order, each block 0.3 s after its last sample (the chain's latency) and its
    # events 1 s of stamps after it (the race, stretched over ticks whose windows advance)
    sched = [(ingest.stamp_s(m.header) - T0, topic, m) for topic, m in mech]
    for last, b, evs in blocks:
        sched.append((last + 0.3, "/electrometer/samples", b))
        sched += [(last + 1.3, "/electrometer/events", e) for e in evs]
    sched.sort(key=lambda x: x[0])
    bag_msgs = []
    for n, (_, topic, m) in enumerate(sched):
        pubs[topic].publish(m)
        bag_msgs.append((topic, m))
        if n % 100 == 99:  # paced so that no reliable queue overflows
            rclpy_node.spin_until(lambda: False, 0.05)
    newest = T0 + duration - 1 / 200 - 0.2  # newest tracking stamp minus settle_s
    assert rclpy_node.spin_until(
        lambda: got and ingest.stamp_s(got[-1].header) >= newest - 1e-6, 30.0
    ), proc.output()
    rclpy_node.spin_until(lambda: False, 0.5)  # the last tick's /diagnostics
    assert proc.stop(timeout=90.0) == 0
    assert "summary written" in proc.output(), proc.output()

    lags = [m.electrical_lag_s for m in got]
    with_e = [m for m in got if math.isfinite(m.electrical_lag_s)]
    assert with_e and all(m.electrical_lag_s >= 0 for m in with_e), lags
    assert any(m.electrical_lag_s > 0 for m in with_e), lags  # the terms' own, earlier window
    assert any(math.isfinite(m.event_f1) and m.impact_rate_electrical_hz > 0 for m in with_e)
    # the electrometer stopped at 3 s: its events complete to 3 - 0.154 s; more than 5 s
    # before the window end it is stale: its terms NaN, the others still computed
    final = got[-1]
    assert ingest.stamp_s(final.header) > T0 + stop + 5.0
    assert math.isnan(final.electrical_lag_s) and math.isnan(final.impact_rate_electrical_hz)
    assert math.isnan(final.event_f1) and math.isnan(final.energy_measured_j)
    assert final.rms_yc_artificial_m < 2e-4 and math.isfinite(final.agreement_score)
    last_diag = diag[-1]
    vals = {kv.key: kv.value for kv in last_diag.values}
    assert vals["electrometer"] == "stale" and "electrometer stale" in last_diag.message, vals
    assert last_diag.level == DiagnosticStatus.WARN
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["live"]["late_electrical_events"] == 0, summary["live"]
    assert summary["live"]["electrical_lag_s"]["p50"] >= 0
    # the whole run keeps the electrometer's complete part (up to its last block's events)
    run = summary["whole_run"]
    assert run["impact_rate_electrical_hz"] > 0 and run["event_f1"] > 0, run
    t_e = ingest.stamp_s(blocks[-1][1].header) + 0.002 * 249 - EVENT_LOOKAHEAD_S
    assert run["t_end_electrical_s"] == pytest.approx(t_e, abs=1e-6), run

    bag = tmp_path / "el_bag"
    write_bag(bag, bag_msgs + [("/compare/metrics", m) for m in got])
    dest = tmp_path / "el_offline"
    assert analyze_main([str(bag), "--out", str(dest), "--contact-gap-m", "0.0002"]) == 0
    doc = json.loads((dest / "summary.json").read_text())
    lv = doc["live_vs_offline"]
    assert lv["equal"], lv
    # only before the electrometer's first messages had reached the live node: they were in
    # the bag, not live (the electrical rate and energy offline, NaN live)
    assert set(lv["inputs_differ"]) <= {
        "impact_rate_electrical_hz",
        "energy_measured_j",
        "power_measured_w",
    }, lv
    assert lv["compared"] >= len(got) // 2, lv
    offline = {w["t_end_s"]: w for w in doc["window_metrics"]}
    for m in with_e:  # the electrical window recomputed at the live T_e
        w = offline[ingest.stamp_s(m.header)]
        assert w["electrical_lag_s"] == m.electrical_lag_s
