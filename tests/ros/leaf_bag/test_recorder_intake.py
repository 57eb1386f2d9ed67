"""The recorder's intake thread (leaf_bag/intake.py): messages and QoS events are taken
without the executor, with their times; a failure in the thread reaches the node's loop.

No executor spins the recorder here (its discovery runs by hand): what is recorded was taken
by the intake thread.
"""

from __future__ import annotations

import time

import pytest

pytestmark = pytest.mark.ros


def _until(pred, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.02)
    return pred()


def _recorder(ctx, out, topics):
    from leaf_bag.options import RecordOptions
    from leaf_bag.recorder_node import Recorder

    rec = Recorder(
        RecordOptions(output=str(out), topics=topics, node_name=f"intake_{out.name}"),
        context=ctx,
    )

    def discovered() -> bool:
        rec._discover()  # the executor's discovery timer, by hand
        return set(topics) <= set(rec.writer.topics)

    assert _until(discovered), sorted(rec.writer.topics)
    return rec


def test_messages_are_recorded_with_their_times_by_the_thread(rclpy_context, tmp_path):
    from rclpy.node import Node
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    from leaf_bag import BagReader, loss

    node = Node("intake_pub", context=rclpy_context)
    pub = node.create_publisher(String, "/intake", 1000)
    rec = _recorder(rclpy_context, tmp_path / "times", ["/intake"])
    try:
        assert _until(lambda: pub.get_subscription_count() >= 1)
        time.sleep(0.3)  # matched both ways
        before = time.time_ns()
        for i in range(300):
            pub.publish(String(data=str(i)))
        after = time.time_ns()
        assert _until(lambda: rec.writer.meta.message_count == 300), rec.writer.meta.message_count
        assert rec.close() is True
    finally:
        rec.destroy_node()
        node.destroy_node()
    reader = BagReader(tmp_path / "times")
    msgs = list(reader.messages())
    assert [deserialize_message(m.data, String).data for m in msgs] == [str(i) for i in range(300)]
    for m in msgs:
        # publish time = the source's stamp, log time = reception, after it
        assert before <= m.publish_time_ns <= after
        assert m.publish_time_ns <= m.log_time_ns <= after + 5_000_000_000
    counted = loss.from_custom_data(reader.metadata.custom_data)["/intake"]
    assert counted == {"received": 300, "sequence_gaps": 0, "middleware_lost": 0}


def test_qos_event_is_served_by_the_thread(rclpy_context, tmp_path, capfd):
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    node = Node("intake_qos", context=rclpy_context)
    node.create_publisher(String, "/qos_event", 10)  # reliable: the recorder subscribes so
    rec = _recorder(rclpy_context, tmp_path / "qos", ["/qos_event"])
    try:
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_publisher(String, "/qos_event", best_effort)  # cannot match a reliable sub
        seen = ""

        def warned() -> bool:
            nonlocal seen
            seen += capfd.readouterr().err
            return "a publisher offers QoS incompatible" in seen

        assert _until(warned), seen
        assert "RELIABILITY" in seen or "reliability" in seen.lower(), seen
    finally:
        rec.close()
        rec.destroy_node()
        node.destroy_node()


def test_a_failure_in_the_thread_is_raised_in_the_node(rclpy_context, tmp_path):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import String

    from leaf_bag.errors import BagError

    node = Node("intake_fail", context=rclpy_context)
    pub = node.create_publisher(String, "/fail", 10)
    rec = _recorder(rclpy_context, tmp_path / "fail", ["/fail"])

    def refuse(*args, **kwargs):
        raise BagError("no space left on the test device")

    rec.writer.write = refuse
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(rec)
    try:
        assert _until(lambda: pub.get_subscription_count() >= 1)
        time.sleep(0.3)
        pub.publish(String(data="x"))
        assert _until(lambda: rec._intake.error is not None)
        with pytest.raises(BagError, match="no space left"):
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.1)  # the flush tick raises it
    finally:
        ex.shutdown(timeout_sec=1.0)
        rec.close()
        rec.destroy_node()
        node.destroy_node()


def test_a_replaced_publisher_is_re_adapted_at_the_next_poll(rclpy_context, tmp_path, capfd):
    """Discovery looks at a topic's publishers' QoS when their count changes, every 10th
    poll, and -- here -- when the subscription's incompatible-QoS event came: a reliable
    publisher replaced by a best-effort one keeps the count at 1."""
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    node = Node("intake_swap", context=rclpy_context)
    reliable = node.create_publisher(String, "/swap", 10)
    rec = _recorder(rclpy_context, tmp_path / "swap", ["/swap"])
    try:
        assert rec._subs["/swap"].request["reliability"] == "reliable"
        node.destroy_publisher(reliable)
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_publisher(String, "/swap", best_effort)
        seen = ""

        def warned() -> bool:
            nonlocal seen
            seen += capfd.readouterr().err
            return "a publisher offers QoS incompatible" in seen

        assert _until(warned), seen
        assert _until(lambda: rec.count_publishers("/swap") == 1)
        rec._polls = 0  # the next poll is not a full one
        rec._discover()
        assert rec._subs["/swap"].request["reliability"] == "best_effort"
    finally:
        rec.close()
        rec.destroy_node()
        node.destroy_node()


def test_coalescing_takes_what_arrives_during_the_sleep_in_one_turn(rclpy_context, tmp_path):
    """With coalesce_s the thread sleeps after a wake-up, then takes from every subscription
    that has messages: messages published one by one during the sleep, on two topics, cost
    one turn (a turn per message without it), and none is lost; a stop ends the sleep at once
    and what had arrived is still recorded."""
    from rclpy.node import Node
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    from leaf_bag import BagReader
    from leaf_bag.options import RecordOptions
    from leaf_bag.recorder_node import Recorder

    node = Node("intake_coalesce", context=rclpy_context)
    pubs = [node.create_publisher(String, t, 100) for t in ("/co_a", "/co_b")]
    opts = RecordOptions(
        output=str(tmp_path / "co"), topics=["/co_a", "/co_b"], node_name="intake_co"
    )
    rec = Recorder(opts, context=rclpy_context, coalesce_s=2.0)
    try:
        assert _until(lambda: (rec._discover(), len(rec.writer.topics) == 2)[1])
        assert _until(lambda: all(p.get_subscription_count() >= 1 for p in pubs))
        time.sleep(0.5)  # matched both ways
        turns = rec._intake.turns
        for i in range(10):  # 0.5 s of single messages, inside the 2 s sleep
            pubs[i % 2].publish(String(data=str(i)))
            time.sleep(0.05)
        assert _until(lambda: rec.writer.meta.message_count == 10), rec.writer.meta.message_count
        assert rec._intake.turns - turns <= 2  # the first wake-up (+ one the sleep may end)
        t0 = time.monotonic()
        pubs[0].publish(String(data="10"))
        time.sleep(0.2)  # the thread now sleeps: a stop ends the sleep and takes the message
        assert rec.close() is True
        assert time.monotonic() - t0 < 1.5
        assert rec.writer.meta.message_count == 11
    finally:
        rec.destroy_node()
        node.destroy_node()
    got = [deserialize_message(m.data, String).data for m in BagReader(tmp_path / "co").messages()]
    assert sorted(got, key=int) == [str(i) for i in range(11)]


def test_a_turn_that_took_a_flood_is_not_followed_by_a_sleep(rclpy_context, tmp_path):
    """After a turn that took FLOOD_TURN messages or more the thread takes without sleeping
    (under a flood the sleeps cut what the recorder keeps up with); after a turn of a few
    messages it sleeps again."""
    from rclpy.node import Node
    from std_msgs.msg import String

    from leaf_bag.intake import FLOOD_TURN
    from leaf_bag.options import RecordOptions
    from leaf_bag.recorder_node import Recorder

    node = Node("intake_flood", context=rclpy_context)
    pub = node.create_publisher(String, "/fl_a", 1000)
    opts = RecordOptions(output=str(tmp_path / "fl"), topics=["/fl_a"], node_name="intake_fl")
    rec = Recorder(opts, context=rclpy_context, coalesce_s=1.0)
    try:
        assert _until(lambda: (rec._discover(), len(rec.writer.topics) == 1)[1])
        assert _until(lambda: pub.get_subscription_count() >= 1)
        time.sleep(0.5)  # matched both ways
        n = 2 * FLOOD_TURN
        for i in range(n):  # inside the first wake-up's 1 s sleep
            pub.publish(String(data=str(i)))
        assert _until(lambda: rec.writer.meta.message_count == n), rec.writer.meta.message_count
        assert rec._intake._backlog is True
        pub.publish(String(data="one"))
        assert _until(lambda: rec.writer.meta.message_count == n + 1)
        assert rec._intake._backlog is False  # a turn of one message: the next one sleeps
    finally:
        rec.close()
        rec.destroy_node()
        node.destroy_node()
