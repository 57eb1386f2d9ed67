"""Recorder node: discovery during recording, values as published (read by rosbags and
mcap_ros2, our own leaf_interfaces type included), split/pause/resume services, SIGINT close,
loss accounting in metadata."""

from __future__ import annotations

import json

import pytest
from bag_helpers import call_trigger, exe, wait_for

pytestmark = pytest.mark.ros


def test_record_discover_split_pause_and_decode(rclpy_node, start_process, tmp_path):
    from std_msgs.msg import String

    from leaf_interfaces.msg import WindSpeed

    node = rclpy_node

    def spin(t: float) -> None:
        node.spin_until(lambda: False, t)

    out = tmp_path / "wind_test_01"
    rec = start_process(
        [
            exe("recorder"),
            "-a",
            "-o",
            str(out),
            "--exclude-topics",
            "/rosout",
            "/parameter_events",
            "--node-name",
            "bagrec",
        ]
    )
    wait_for(lambda: "bagrec" in node.get_node_names(), 20, "the recorder node", spin)
    chatter = node.create_publisher(String, "/chatter", 10)
    wait_for(lambda: chatter.get_subscription_count() > 0, 15, "recorder on /chatter", spin)
    # a topic that appears after the recording started, of our own message type
    wind = node.create_publisher(WindSpeed, "/wind", 10)
    wait_for(lambda: wind.get_subscription_count() > 0, 15, "recorder on /wind", spin)

    def publish(first: int, n: int) -> None:
        for i in range(first, first + n):
            chatter.publish(String(data=f"msg {i}"))
            w = WindSpeed(speed_mps=0.5 * i, direction_rad=-0.01 * i)
            w.header.frame_id = "fan"
            wind.publish(w)
            spin(0.01)

    publish(0, 40)
    spin(0.5)  # let the recorder drain its queue before the split
    assert call_trigger(node, "/bagrec/split_bagfile").success
    publish(40, 40)
    spin(0.5)
    assert call_trigger(node, "/bagrec/pause").success
    publish(1000, 10)  # not recorded
    spin(0.5)
    assert call_trigger(node, "/bagrec/resume").success
    publish(80, 20)
    spin(0.5)
    assert rec.stop() == 0, rec.output()

    expected = list(range(0, 100))
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([out], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        got = {"/chatter": [], "/wind": []}
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            got[conn.topic].append(msg)
    assert [m.data for m in got["/chatter"]] == [f"msg {i}" for i in expected]
    assert [(m.speed_mps, m.direction_rad, m.header.frame_id) for m in got["/wind"]] == [
        (0.5 * i, -0.01 * i, "fan") for i in expected
    ]

    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    files = sorted(out.glob("*.mcap"))
    assert [f.name for f in files] == ["wind_test_01_0.mcap", "wind_test_01_1.mcap"]
    speeds = []
    for f in files:  # each file decodes alone
        with open(f, "rb") as fh:
            r = make_reader(fh, decoder_factories=[DecoderFactory()])
            for _, _, m, dec in r.iter_decoded_messages(topics=["/wind"]):
                speeds.append(dec.speed_mps)
                assert m.publish_time <= m.log_time  # source time, then reception time
            qos = [c.metadata["offered_qos_profiles"] for c in r.get_summary().channels.values()]
            assert all("reliability: reliable" in q for q in qos)
    assert speeds == [0.5 * i for i in expected]

    from leaf_bag import metadata as md

    meta = md.load(out / "metadata.yaml")
    assert meta.message_count == 200 and len(meta.files) == 2
    losses = json.loads(meta.custom_data["leaf_lab.loss"])
    assert losses["/chatter"] == {"received": 100, "sequence_gaps": 0, "middleware_lost": 0}
    assert losses["/wind"]["received"] == 100 and losses["/wind"]["sequence_gaps"] == 0
    assert "/rosout" not in losses


def test_loss_reported_exactly_when_the_queue_overflows(rclpy_node, start_process, tmp_path):
    """A recorder with a 2-message queue under a burst: what is missing is what it reports."""
    from std_msgs.msg import String

    node = rclpy_node
    out = tmp_path / "lossy"
    rec = start_process(
        [
            exe("recorder"),
            "--topics",
            "/burst",
            "-o",
            str(out),
            "--queue-depth",
            "2",
            "--node-name",
            "lossrec",
        ]
    )
    pub = node.create_publisher(String, "/burst", 1000)
    wait_for(
        lambda: pub.get_subscription_count() > 0,
        20,
        "recorder on /burst",
        lambda t: node.spin_until(lambda: False, t),
    )
    node.spin_until(lambda: False, 0.5)
    n = 20000
    for i in range(n):  # as fast as rclpy publishes: far more than a depth of 2 absorbs
        pub.publish(String(data=str(i)))
    pub.publish(String(data="last"))  # a gap is only seen once a later message arrives
    from leaf_bag import BagReader

    def last_recorded() -> bytes:  # the live bag is readable: chunks are flushed every 0.5 s
        msgs = list(BagReader(out).messages())
        return msgs[-1].data if msgs else b""

    # reliable delivery of the tail may wait for the middleware's next heartbeat (~3 s)
    wait_for(
        lambda: b"last" in last_recorded(),
        20,
        "the last message in the live bag",
        lambda t: node.spin_until(lambda: False, t),
    )
    assert rec.stop() == 0, rec.output()
    reader = BagReader(out)
    recorded = reader.topics["/burst"].message_count
    losses = json.loads(reader.metadata.custom_data["leaf_lab.loss"])["/burst"]
    assert recorded < n  # the overflow happened (else this test proves nothing)
    assert losses["received"] == recorded
    # Accounting starts at the first message seen (what came before is not a loss but the
    # time before the subscription matched): from there on, recorded + gaps = published.
    first = int(next(iter(reader.messages())).data[8:].rstrip(b"\x00"))
    assert recorded + losses["sequence_gaps"] == n + 1 - first, (losses, first)


def test_use_sim_time_log_time_from_clock(rclpy_node, start_process, tmp_path):
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    node = rclpy_node
    out = tmp_path / "sim"
    rec = start_process(
        [
            exe("recorder"),
            "--topics",
            "/chatter",
            "-o",
            str(out),
            "--use-sim-time",
            "--node-name",
            "simrec",
        ]
    )
    clock = node.create_publisher(Clock, "/clock", 10)
    chatter = node.create_publisher(String, "/chatter", 10)
    wait_for(
        lambda: chatter.get_subscription_count() > 0 and clock.get_subscription_count() > 0,
        20,
        "recorder on /chatter and /clock",
        lambda t: node.spin_until(lambda: False, t),
    )
    chatter.publish(String(data="before any clock"))  # not written, as rosbag2
    node.spin_until(lambda: False, 0.3)
    for k in range(5):
        c = Clock()
        c.clock.sec = 1000 + k
        clock.publish(c)
        node.spin_until(lambda: False, 0.3)
        chatter.publish(String(data=f"at {1000 + k}"))
        node.spin_until(lambda: False, 0.3)
    assert rec.stop() == 0, rec.output()
    from leaf_bag import BagReader

    msgs = list(BagReader(out).messages())
    assert [m.log_time_ns for m in msgs] == [(1000 + k) * 1_000_000_000 for k in range(5)]
    assert BagReader(out).metadata.custom_data["leaf_lab.before_first_clock"] == "1"
