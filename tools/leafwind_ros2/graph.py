"""A short-lived hidden node for the graph verbs (the daemon-less ``--no-daemon`` behaviour).

The node's name starts with '_' so that it is hidden from ``node list`` like ros2cli's own.
Discovery is spun for a bounded time; every wait here has a timeout.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from .errors import CliError

DEFAULT_SPIN_TIME = 2.0


def is_hidden(name: str) -> bool:
    """Any '_'-prefixed token hides a topic/service/node (rclpy topic_or_service_is_hidden)."""
    return any(tok.startswith("_") for tok in name.split("/") if tok)


class GraphNode:
    def __init__(self, node: Any, executor: Any) -> None:
        self.node = node
        self.executor = executor

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, deadline - time.monotonic())))

    def spin_until(self, pred: Callable[[], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while True:
            if pred():
                return True
            if time.monotonic() >= deadline:
                return False
            self.executor.spin_once(timeout_sec=0.05)

    def topic_types(self, topic: str) -> list[str]:
        return dict(self.node.get_topic_names_and_types()).get(topic, [])

    def wait_for_topic_type(self, topic: str, timeout: float) -> str:
        found: list[str] = []

        def known() -> bool:
            found[:] = self.topic_types(topic)
            return bool(found)

        if not self.spin_until(known, timeout):
            raise CliError(f"Could not determine the type for the passed topic '{topic}': "
                           f"no publisher or subscription seen within {timeout:g} s "
                           "(give the type explicitly or raise --spin-time)")
        if len(found) > 1:
            raise CliError(f"Topic '{topic}' has more than one type ({', '.join(found)}); "
                           "give the type explicitly")
        return found[0]


def resolve_topic(node: Any, topic: str) -> str:
    from rclpy.expand_topic_name import expand_topic_name

    try:
        return expand_topic_name(topic, node.get_name(), node.get_namespace())
    except Exception as exc:  # rclpy raises ValueError / RCLError subclasses
        raise CliError(f"Invalid topic name '{topic}': {exc}") from None


@contextmanager
def graph_node(spin_time: float = 0.0) -> Iterator[GraphNode]:
    """An initialised context + hidden node, spun ``spin_time`` s for discovery first."""
    import rclpy
    import rclpy.signals
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    ctx = Context()
    # No signal handlers: Ctrl-C raises KeyboardInterrupt, handled by main().
    rclpy.init(args=[], context=ctx, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = executor = None
    try:
        node = Node(f"_ros2cli_{os.getpid()}", context=ctx, start_parameter_services=False)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        graph = GraphNode(node, executor)
        if spin_time > 0:
            graph.spin_for(spin_time)
        yield graph
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)
