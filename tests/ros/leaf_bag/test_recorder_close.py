"""The recorder's close path: never raises, and the counts it logs are the counts stored."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.ros


def test_close_with_losses_on_one_topic_only(rclpy_context, tmp_path, capfd):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from leaf_bag import BagReader, loss
    from leaf_bag.metadata import TopicInfo
    from leaf_bag.options import RecordOptions
    from leaf_bag.recorder_node import Recorder

    out = tmp_path / "closing"
    rec = Recorder(
        RecordOptions(output=str(out), topics=["/clean", "/gappy"], node_name="closerec"),
        context=rclpy_context,
    )
    try:
        for topic, seqs in (("/clean", [1, 2, 3]), ("/gappy", [1, 2, 5])):
            rec.writer.add_topic(TopicInfo(topic, "std_msgs/msg/String"))
            rec.losses[topic], rec._pub_counts[topic] = loss.TopicLoss(), 1
            for s in seqs:
                rec._record(
                    topic,
                    serialize_message(String(data=str(s))),
                    {
                        "received_timestamp": 1_000_000 * s,
                        "source_timestamp": s,
                        "publication_sequence_number": s,
                    },
                )
        assert rec.close() is True  # rclpy used to raise: one call site, two severities
    finally:
        rec.destroy_node()
    logged = capfd.readouterr().err
    stored = BagReader(out).topics
    assert stored["/clean"].message_count == 3 and stored["/gappy"].message_count == 3
    assert "/clean: 3 recorded, 0 missing by sequence" in logged, logged
    assert "/gappy: 3 recorded, 2 missing by sequence" in logged, logged
    assert "Closed" in logged
