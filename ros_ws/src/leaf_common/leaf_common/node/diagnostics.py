"""One way to build and publish /diagnostics (diagnostic_msgs/DiagnosticArray) from any node.

``Diagnostics(node, hardware_id)`` publishes one DiagnosticStatus per call, named after the
node's fully qualified name, its level given as ``ok`` / ``warn`` / ``error`` / ``stale`` and
its values as a dict (every value becomes a string, as the message requires). docs/nodes.md
lists each node's keys.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from leaf_common import topics
from leaf_common.errors import CommonError
from leaf_common.node import qos

LEVELS = {
    "ok": DiagnosticStatus.OK,
    "warn": DiagnosticStatus.WARN,
    "error": DiagnosticStatus.ERROR,
    "stale": DiagnosticStatus.STALE,
}


def level_of(level: str | int | bytes) -> bytes:
    if isinstance(level, bytes):
        return level
    if isinstance(level, int):
        return bytes([level])
    try:
        return LEVELS[level]
    except KeyError:
        raise CommonError(
            f"diagnostic level {level!r} is not one of {', '.join(LEVELS)}"
        ) from None


def status(
    name: str,
    level: str | int | bytes,
    message: str,
    values: Mapping[str, Any] | None = None,
    hardware_id: str = "",
) -> DiagnosticStatus:
    """A DiagnosticStatus; floats are written with 6 significant digits."""
    st = DiagnosticStatus(
        level=level_of(level), name=name, message=str(message), hardware_id=hardware_id
    )
    st.values = [KeyValue(key=str(k), value=_text(v)) for k, v in (values or {}).items()]
    return st


def _text(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


class Diagnostics:
    """The /diagnostics publisher of one node."""

    def __init__(self, node: Node, hardware_id: str) -> None:
        self._node = node
        self.hardware_id = hardware_id
        self._pub = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS)

    def publish(
        self,
        level: str | int | bytes,
        message: str,
        values: Mapping[str, Any] | None = None,
        stamp=None,
        hardware_id: str | None = None,
    ) -> DiagnosticStatus:
        st = status(
            self._node.get_fully_qualified_name(),
            level,
            message,
            values,
            self.hardware_id if hardware_id is None else hardware_id,
        )
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = stamp if stamp is not None else self._node.get_clock().now().to_msg()
        self._pub.publish(arr)
        return st
