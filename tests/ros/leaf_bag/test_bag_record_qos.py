"""Recorder QoS as rosbag2's: subscribe once a publisher is there, adapted to every offered
profile, re-adapted when a later publisher needs it (never an incompatible subscription).

The lab case: a camera driver publishes best-effort (sensor data) and starts after the
recorder, while the tracker (a best-effort subscriber) already made the topic known.
"""

from __future__ import annotations

import pytest
from bag_helpers import exe, wait_for

pytestmark = pytest.mark.ros


def _datas(bag, topic: str) -> list[str]:
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    from leaf_bag import BagReader

    return [
        deserialize_message(m.data, String).data for m in BagReader(bag).messages(topics=[topic])
    ]


def test_best_effort_publisher_after_the_recorder_is_recorded(rclpy_node, start_process, tmp_path):
    from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
    from std_msgs.msg import String

    node = rclpy_node

    def spin(t: float) -> None:
        node.spin_until(lambda: False, t)

    tracker = node.create_subscription(String, "/cam", lambda m: None, qos_profile_sensor_data)
    bag_all, bag_topics = tmp_path / "all", tmp_path / "topics"
    recorders = [
        start_process(
            [
                exe("recorder"),
                "-a",
                "-o",
                str(bag_all),
                "--node-name",
                "rec_all",
                "--exclude-topics",
                "/rosout",
                "/parameter_events",
            ]
        ),
        start_process(
            [
                exe("recorder"),
                "--topics",
                "/cam",
                "/mixed",
                "-o",
                str(bag_topics),
                "--node-name",
                "rec_topics",
            ]
        ),
    ]
    wait_for(
        lambda: {"rec_all", "rec_topics"} <= set(node.get_node_names()), 20, "both recorders", spin
    )
    spin(0.5)  # several discovery polls while /cam is known only from its subscriber

    best_effort = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
    cam = node.create_publisher(String, "/cam", best_effort)
    wait_for(
        lambda: cam.get_subscription_count() >= 3,
        20,
        "both recorders matched to the best-effort /cam publisher",
        spin,
    )
    # /mixed: reliable first, then a best-effort publisher the subscription must adapt to
    reliable_pub = node.create_publisher(String, "/mixed", 100)
    wait_for(
        lambda: reliable_pub.get_subscription_count() >= 2,
        20,
        "both recorders on the reliable /mixed publisher",
        spin,
    )
    for i in range(20):
        reliable_pub.publish(String(data=f"r{i}"))
        spin(0.005)
    late = node.create_publisher(String, "/mixed", best_effort)
    wait_for(
        lambda: late.get_subscription_count() >= 2,
        20,
        "both recorders re-adapted to the best-effort /mixed publisher",
        spin,
    )
    spin(0.3)
    for i in range(20, 40):
        reliable_pub.publish(String(data=f"r{i}"))
        late.publish(String(data=f"b{i}"))
        spin(0.005)
    n = 300
    for i in range(n):
        cam.publish(String(data=str(i)))
        spin(0.004)
    spin(1.0)
    node.destroy_subscription(tracker)
    for rec in recorders:
        assert rec.stop() == 0, rec.output()
    for bag, rec in zip((bag_all, bag_topics), recorders):
        assert _datas(bag, "/cam") == [str(i) for i in range(n)], rec.output()
        mixed = _datas(bag, "/mixed")
        assert [d for d in mixed if d[0] == "b"] == [f"b{i}" for i in range(20, 40)], mixed
        # the reliable publisher's stream goes on through the re-subscription, no duplicates
        assert [d for d in mixed if d[0] == "r"] == [f"r{i}" for i in range(40)], mixed
