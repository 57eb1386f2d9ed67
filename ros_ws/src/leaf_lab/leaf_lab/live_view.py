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
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from leaf_bag.errors import BagError
from leaf_bag.msgdef import message_definition
from leaf_common import topics
from leaf_common.errors import CommonError
from leaf_common.node.main import run_node
from leaf_common.node.params import declare_params
from leaf_common.node.spec import Param, ParamTable
from leaf_lab.ws_subprotocols import SUBPROTOCOLS, SubprotocolFront

# The suite's topics (CONTRIBUTING.md). /rosout and parameter events are left out on purpose.
SUITE_TOPICS = [
    topics.MODEL_JOINT_STATES,
    topics.MODEL_STATE,
    topics.MODEL_CONTACTS,
    topics.WIND,
    topics.CAMERA_IMAGE,
    topics.TRACKING_MARKERS,
    topics.TRACKING_LEAVES,
    topics.TRACKING_JOINT_STATES,
    topics.TRACKING_DEBUG_IMAGE,
    topics.ELECTROMETER_SAMPLES,
    topics.ELECTROMETER_EVENTS,
    topics.SCOPE_SAMPLES,
    topics.RIG_WORLD_STATE,
    topics.COMPARE_METRICS,
    topics.DIAGNOSTICS,
    topics.CLOCK,
]
# Best effort matches reliable and best-effort publishers alike; a viewer may drop, not block.
RELAY_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)

TABLE = ParamTable(
    "live_view",
    {
        "host": Param(
            "127.0.0.1", "interface the WebSocket server binds to (loopback by default)"
        ),
        "port": Param(8765, "WebSocket port (0 = any free port)", 0, 65535),
        "topics": Param(
            SUITE_TOPICS, "topics relayed when they appear in the graph", dynamic=True
        ),
        "image_max_hz": Param(
            10.0,
            "largest relay rate of sensor_msgs/Image topics [Hz] (900 fps "
            "frames would saturate the link)",
            0.1,
            1000.0,
            dynamic=True,
        ),
    },
)


def _check_topics(values: dict) -> str | None:
    bad = [t for t in values["topics"] if not t.startswith("/")]
    return f"topics={bad}: names must be absolute (start with /)" if bad else None


def message_class(type_name: str):
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class LiveView(Node):
    def __init__(self) -> None:
        super().__init__("live_view")
        self.p = declare_params(self, TABLE, validate=_check_topics)
        host, port = self.p["host"], self.p["port"]
        # the SDK's server on a private loopback port; users connect to the front, which
        # speaks both subprotocol names (ws_subprotocols.py)
        self.server = foxglove.start_server(name="leafwind", host="127.0.0.1", port=0)
        try:
            self.front = SubprotocolFront(host, port, f"ws://127.0.0.1:{self.server.port}")
        except OSError as e:
            self.server.stop()
            raise CommonError(f"cannot serve on {host}:{port}: {e.strerror or e}") from None
        self.front.start()
        self.get_logger().info(
            f"Foxglove WebSocket on ws://{host}:{self.front.port} "
            f"(subprotocols {', '.join(SUBPROTOCOLS)})"
        )
        print(f"live_view: ws://{host}:{self.front.port}", flush=True)
        self.channels: dict[str, foxglove.Channel] = {}
        self._last_image: dict[str, float] = {}
        self._discover()
        self.create_timer(1.0, self._discover)

    def _discover(self) -> None:
        wanted = set(self.p["topics"])
        for topic, types in self.get_topic_names_and_types():
            if topic not in wanted or topic in self.channels or not types:
                continue
            type_name = types[0]
            try:
                schema = foxglove.Schema(
                    name=type_name, encoding="ros2msg", data=message_definition(type_name).encode()
                )
                cls = message_class(type_name)
            except (BagError, ImportError, AttributeError, ValueError) as e:
                self.get_logger().warning(f"not relaying {topic} ({type_name}): {e}")
                self.channels[topic] = None  # do not retry every second
                continue
            ch = foxglove.Channel(topic, message_encoding="cdr", schema=schema)
            self.channels[topic] = ch
            image = type_name == "sensor_msgs/msg/Image"
            self.create_subscription(
                cls, topic, self._relay(topic, ch, image), RELAY_QOS, raw=True
            )
            self.get_logger().info(f"relaying {topic} [{type_name}]")

    def _relay(self, topic: str, ch, image: bool):
        def cb(data: bytes) -> None:
            if image:
                now = time.monotonic()
                if now - self._last_image.get(topic, -1e9) < 1.0 / self.p["image_max_hz"]:
                    return
                self._last_image[topic] = now
            ch.log(data, log_time=self.get_clock().now().nanoseconds)

        return cb

    def on_shutdown(self) -> None:
        self.front.stop()
        self.server.stop()


def main(args=None) -> None:
    raise SystemExit(run_node(LiveView, args, name="live_view"))


if __name__ == "__main__":
    main()
