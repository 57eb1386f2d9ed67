"""live_view: a Foxglove WebSocket endpoint relaying the suite's topics as raw CDR with their
ros2msg schemas, so the Foxglove app plots angles, contacts and metrics live.

Raw subscriptions (no decoding); one foxglove Channel per topic, created when the topic appears
in the ROS graph; schema = leaf_bag.msgdef.message_definition (the same text the recorder
writes into bags). Bound to 127.0.0.1 by default; `host` opens it to the lab network on purpose.
"""

from __future__ import annotations

import importlib
import time

import foxglove
import rclpy
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from leaf_bag.errors import BagError
from leaf_bag.msgdef import message_definition

# The suite's topics (CONTRIBUTING.md). /rosout and parameter events are left out on purpose.
SUITE_TOPICS = ["/model/joint_states", "/model/state", "/model/contacts", "/wind",
                "/camera/image_raw", "/tracking/markers", "/tracking/leaves",
                "/tracking/joint_states", "/tracking/debug_image", "/electrometer/samples",
                "/electrometer/events", "/scope/samples", "/rig/world/state", "/compare/metrics",
                "/diagnostics", "/clock"]
# Best effort matches reliable and best-effort publishers alike; a viewer may drop, not block.
RELAY_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)


def message_class(type_name: str):
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class LiveView(Node):
    def __init__(self) -> None:
        super().__init__("live_view")
        self.declare_parameter("host", "127.0.0.1", ParameterDescriptor(
            description="interface the WebSocket server binds to (loopback by default)",
            read_only=True))
        self.declare_parameter("port", 8765, ParameterDescriptor(
            description="WebSocket port (0 = any free port)", read_only=True,
            integer_range=[IntegerRange(from_value=0, to_value=65535)]))
        self.declare_parameter("topics", SUITE_TOPICS, ParameterDescriptor(
            description="topics relayed when they appear in the graph"))
        self.declare_parameter("image_max_hz", 10.0, ParameterDescriptor(
            description="largest relay rate of sensor_msgs/Image topics [Hz] (900 fps frames "
                        "would saturate the link)",
            floating_point_range=[FloatingPointRange(from_value=0.1, to_value=1000.0)]))
        self.add_on_set_parameters_callback(self._check)
        host, port = self.get_parameter("host").value, self.get_parameter("port").value
        self.server = foxglove.start_server(name="leafwind", host=host, port=port)
        self.get_logger().info(f"Foxglove WebSocket on ws://{host}:{self.server.port}")
        print(f"live_view: ws://{host}:{self.server.port}", flush=True)
        self.channels: dict[str, foxglove.Channel] = {}
        self._last_image: dict[str, float] = {}
        self._discover()
        self.create_timer(1.0, self._discover)

    def _check(self, params) -> SetParametersResult:
        for p in params:
            if p.name == "topics" and any(not t.startswith("/") for t in p.value):
                return SetParametersResult(successful=False,
                                           reason=f"topics={p.value}: names must be absolute")
        return SetParametersResult(successful=True)

    def _discover(self) -> None:
        wanted = set(self.get_parameter("topics").value)
        for topic, types in self.get_topic_names_and_types():
            if topic not in wanted or topic in self.channels or not types:
                continue
            type_name = types[0]
            try:
                schema = foxglove.Schema(name=type_name, encoding="ros2msg",
                                         data=message_definition(type_name).encode())
                cls = message_class(type_name)
            except (BagError, ImportError, AttributeError, ValueError) as e:
                self.get_logger().warning(f"not relaying {topic} ({type_name}): {e}")
                self.channels[topic] = None  # do not retry every second
                continue
            ch = foxglove.Channel(topic, message_encoding="cdr", schema=schema)
            self.channels[topic] = ch
            image = type_name == "sensor_msgs/msg/Image"
            self.create_subscription(cls, topic, self._relay(topic, ch, image), RELAY_QOS,
                                     raw=True)
            self.get_logger().info(f"relaying {topic} [{type_name}]")

    def _relay(self, topic: str, ch, image: bool):
        def cb(data: bytes) -> None:
            if image:
                now = time.monotonic()
                if now - self._last_image.get(topic, -1e9) < 1.0 / self.get_parameter(
                        "image_max_hz").value:
                    return
                self._last_image[topic] = now
            ch.log(data, log_time=self.get_clock().now().nanoseconds)
        return cb

    def close(self) -> None:
        self.server.stop()


def main(args=None) -> None:
    rclpy.init(args=args)
    node = LiveView()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.close()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
