"""live_view: a Foxglove WebSocket client sees the relayed channels with their ros2msg schemas
and receives the raw CDR bytes that were published."""

from __future__ import annotations

import json
import re
import struct
import time

import pytest

pytestmark = pytest.mark.ros
EXE = "ros_ws/install/leaf_lab/lib/leaf_lab/live_view"


@pytest.mark.parametrize(
    "offer, chosen",
    [
        # the Foxglove app offers both; foxglove-sdk's server alone would refuse the second case
        # (HTTP 400): older Foxglove builds and Lichtblick offer only foxglove.websocket.v1
        (["foxglove.websocket.v1", "foxglove.sdk.v1"], "foxglove.sdk.v1"),
        (["foxglove.websocket.v1"], "foxglove.websocket.v1"),
    ],
)
def test_live_view_advertises_and_relays(rclpy_node, start_process, offer, chosen):
    from rclpy.serialization import deserialize_message, serialize_message
    from websockets.sync.client import connect

    from leaf_bag.msgdef import message_definition
    from leaf_interfaces.msg import ComparisonMetrics, HybridState

    proc = start_process([EXE, "--ros-args", "-p", "port:=0"])
    metrics = rclpy_node.create_publisher(ComparisonMetrics, "/compare/metrics", 10)
    state = rclpy_node.create_publisher(HybridState, "/model/state", 10)
    url = None
    deadline = time.monotonic() + 30
    while url is None and time.monotonic() < deadline:
        m = re.search(r"live_view: (ws://127\.0\.0\.1:\d+)", proc.output())
        url = m.group(1) if m else None
        rclpy_node.spin_until(lambda: False, 0.1)
    assert url, proc.output()
    msg = ComparisonMetrics(agreement_score=0.75, outcome_model="separated")
    channels: dict[str, dict] = {}
    with connect(url, subprotocols=offer, open_timeout=10) as ws:
        assert ws.subprotocol == chosen
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not {"/compare/metrics", "/model/state"} <= set(
            channels
        ):
            metrics.publish(msg)
            state.publish(HybridState())
            rclpy_node.spin_until(lambda: False, 0.05)
            try:
                frame = ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                op = json.loads(frame)
                if op.get("op") == "advertise":
                    channels.update({c["topic"]: c for c in op["channels"]})
        assert {"/compare/metrics", "/model/state"} <= set(channels), (channels, proc.output())
        ch = channels["/compare/metrics"]
        assert ch["schemaName"] == "leaf_interfaces/msg/ComparisonMetrics"
        assert ch["encoding"] == "cdr" and ch["schemaEncoding"] == "ros2msg"
        assert ch["schema"] == message_definition("leaf_interfaces/msg/ComparisonMetrics")
        assert channels["/model/state"]["schemaName"] == "leaf_interfaces/msg/HybridState"

        ws.send(
            json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": ch["id"]}]})
        )
        payload = None
        deadline = time.monotonic() + 20
        while payload is None and time.monotonic() < deadline:
            metrics.publish(msg)
            rclpy_node.spin_until(lambda: False, 0.05)
            try:
                frame = ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            if isinstance(frame, bytes) and frame[0] == 1:  # opcode 1: message data
                sub_id, _log_time = struct.unpack_from("<IQ", frame, 1)
                assert sub_id == 7
                payload = frame[13:]
        # The relayed bytes are the publisher's CDR; compare decoded (CDR padding bytes are
        # not defined, so byte equality with a local serialize_message would be luck).
        assert len(payload) == len(serialize_message(msg))
        assert deserialize_message(payload, ComparisonMetrics) == msg


def test_live_view_refuses_a_client_without_a_foxglove_subprotocol(start_process):
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    proc = start_process([EXE, "--ros-args", "-p", "port:=0"])
    url = None
    deadline = time.monotonic() + 30
    while url is None and time.monotonic() < deadline:
        m = re.search(r"live_view: (ws://127\.0\.0\.1:\d+)", proc.output())
        url = m.group(1) if m else None
        time.sleep(0.1)
    assert url, proc.output()
    with pytest.raises(InvalidStatus) as err:
        connect(url, subprotocols=["chat"], open_timeout=10)
    assert err.value.response.status_code == 400
