"""The QoS profiles of the suite's topics, by role (no bare integer depths in the nodes).

Reliable, volatile, keep-last unless said otherwise. Depths are sized for the producers'
bursts: the sim publishes up to 500 states per second in 50 Hz ticks, the tracker up to 900
results per second.
"""

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

# Streams of states / results (/model/*, /tracking/*): one 50 Hz tick of the sim at 2.5 kHz.
STATE = QoSProfile(depth=50)
# Contact events (/model/contacts, /electrometer/events, ~/truth): rare, none may be lost.
EVENTS = QoSProfile(depth=50)
# Sample blocks (/electrometer/samples, /scope/samples): one message per buffer run.
SAMPLES = QoSProfile(depth=10)
# /diagnostics, heartbeats, /compare/metrics: periodic, the latest matters.
DIAGNOSTICS = QoSProfile(depth=10)
STATUS = QoSProfile(depth=10)
METRICS = QoSProfile(depth=10)
# /wind from an anemometer.
WIND = QoSProfile(depth=10)
# A subscriber that must not lose a sample of a burst (compare_node's window, the virtual
# electrometer's gap): ~2 s of the fastest stream.
DEEP_INPUT = QoSProfile(depth=2000)
# A subscriber that renders from the latest state and must not fall behind a burst: a short
# queue (0.2 s of the 500 Hz world) drops the oldest instead of replaying stale states late
# (the virtual camera).
FOLLOW_INPUT = QoSProfile(depth=100)
# Camera frames as published by camera_node / virtual_camera: reliable and shallow, which
# matches best-effort (sensor-data) and reliable subscribers alike.
IMAGE_PUBLISH = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)
# The debug image: a viewer's, never worth a queue.
DEBUG_IMAGE = QoSProfile(depth=2)


def sensor_input(depth: int) -> QoSProfile:
    """Best-effort, volatile subscription of a camera / driver stream (sensor-data QoS) with
    a queue of ``depth`` messages that absorbs scheduling hiccups."""
    return QoSProfile(
        depth=depth,
        history=HistoryPolicy.KEEP_LAST,
        reliability=qos_profile_sensor_data.reliability,
        durability=DurabilityPolicy.VOLATILE,
    )
