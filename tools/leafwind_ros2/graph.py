"""A short-lived hidden node for the graph verbs (there is no daemon; see ``wait_for_discovery``).

The node's name starts with '_' so that it is hidden from ``node list`` like ros2cli's own.
Every wait here has a timeout.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .errors import CliError

# The longest wait for discovery of the graph verbs; they return as soon as it is complete.
DEFAULT_SPIN_TIME = 10.0
# A fresh participant learns the graph in bursts; it is taken as complete once every
# participant bound on this machine has been discovered, every endpoint's node is known and
# nothing changed for QUIET_S.
MIN_SPIN_S = 0.3
QUIET_S = 0.5
# RTPS well-known ports (DDSI-RTPS 2.x, 9.6.1.1, the defaults of Fast DDS and Cyclone DDS):
# a participant's metatraffic unicast port is PB + DG * domain + D1 + PG * participant_id.
_PB, _DG, _PG, _D1 = 7400, 250, 2, 10
_MAX_PARTICIPANTS = 120
_UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"  # rmw_dds_common's name for it


def add_spin_time(p: argparse.ArgumentParser, default: float = DEFAULT_SPIN_TIME) -> None:
    """``--spin-time`` / ``--no-daemon`` / ``-s`` of ros2cli's graph verbs."""
    p.add_argument(
        "--spin-time",
        type=float,
        default=default,
        metavar="SECONDS",
        help="Longest wait for discovery in seconds; the command goes on as soon "
        f"as what it needs was discovered (default: {default:g})",
    )
    p.add_argument(
        "--no-daemon",
        action="store_true",
        help="Accepted for compatibility: this command never uses a daemon",
    )
    p.add_argument(
        "-s",
        "--use-sim-time",
        action="store_true",
        help="Accepted for compatibility (the command's node keeps wall time)",
    )


def local_participant_ids(
    domain_id: int, tables: tuple[str, ...] = ("/proc/net/udp", "/proc/net/udp6")
) -> set:
    """Participant ids of the DDS participants of ``domain_id`` on this machine (all users).

    Read from the bound UDP ports, so it counts participants that have not answered discovery
    yet (on a loaded machine a node can take seconds to answer); an empty set if unknown.
    """
    base = _PB + _DG * domain_id + _D1
    ids: set = set()
    for table in tables:
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) < 2 or ":" not in fields[1]:
                continue
            offset = int(fields[1].rsplit(":", 1)[1], 16) - base
            if 0 <= offset < _PG * _MAX_PARTICIPANTS and offset % _PG == 0:
                ids.add(offset // _PG)
    return ids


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

    def discovered_participants(self) -> int:
        """Participants whose ROS graph information writer has been discovered (ours too)."""
        return len(self.node.get_publishers_info_by_topic("ros_discovery_info", no_mangle=True))

    def graph_state(self) -> tuple[tuple, int]:
        """(a signature of the whole graph, endpoints whose node is not known yet).

        An endpoint is discovered separately from the graph information of its participant
        (which names the nodes); until that arrives rmw reports the endpoint's node as
        ``_NODE_NAME_UNKNOWN_`` and the node is missing from the node list.
        """
        node = self.node
        topics = node.get_topic_names_and_types(no_demangle=True)
        counts = []
        unknown = 0
        for name, _ in topics:
            pubs = node.get_publishers_info_by_topic(name, no_mangle=True)
            subs = node.get_subscriptions_info_by_topic(name, no_mangle=True)
            counts.append((len(pubs), len(subs)))
            if name != "ros_discovery_info":  # rmw's own endpoints belong to no node
                unknown += sum(e.node_name == _UNKNOWN_NODE for e in (*pubs, *subs))
        signature = (
            tuple(sorted(node.get_node_names_and_namespaces())),
            tuple((n, tuple(t)) for n, t in topics),
            tuple(counts),
        )
        return signature, unknown

    def wait_for_discovery(self, bound: float) -> bool:
        """Spin until the graph is complete (see MIN_SPIN_S / QUIET_S), at most ``bound`` s.

        False (and a warning on stderr) when the bound ended the wait first.
        """
        domain = int(os.environ.get("ROS_DOMAIN_ID", "0") or 0)
        start = time.monotonic()
        last_sig: tuple | None = None
        last_change = start
        expected = seen = 0
        while True:
            self.executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            sig, unknown = self.graph_state()
            if sig != last_sig:
                last_sig, last_change = sig, now
            expected = len(local_participant_ids(domain))
            seen = self.discovered_participants()
            if (
                now - start >= MIN_SPIN_S
                and seen >= expected
                and not unknown
                and now - last_change >= QUIET_S
            ):
                return True
            if now - start >= bound:
                break
        print(
            f"WARNING: discovery was still incomplete after {bound:g} s ({seen} of "
            f"{expected} participants on this machine seen, {unknown} endpoints of unknown "
            "nodes); the output may miss entries (raise --spin-time)",
            file=sys.stderr,
        )
        return False

    def topic_types(self, topic: str) -> list[str]:
        return dict(self.node.get_topic_names_and_types()).get(topic, [])

    def wait_for_topic_type(self, topic: str, timeout: float) -> str:
        found: list[str] = []

        def known() -> bool:
            found[:] = self.topic_types(topic)
            return bool(found)

        if not self.spin_until(known, timeout):
            raise CliError(
                "Could not determine the type for the passed topic "
                f"'{topic}': no publisher or subscription seen within {timeout:g} s "
                "(give the type explicitly or raise --spin-time)",
                prefix=False,
            )
        if len(found) > 1:
            raise CliError(
                f"Topic '{topic}' has more than one type ({', '.join(found)}); "
                "give the type explicitly"
            )
        return found[0]


def resolve_topic(node: Any, topic: str) -> str:
    from rclpy.expand_topic_name import expand_topic_name

    try:
        return expand_topic_name(topic, node.get_name(), node.get_namespace())
    except Exception as exc:  # rclpy raises ValueError / RCLError subclasses
        raise CliError(f"Invalid topic name '{topic}': {exc}") from None


@contextmanager
def graph_node(
    spin_time: float = 0.0, node_name: str | None = None, discover: bool = False
) -> Iterator[GraphNode]:
    """An initialised context + hidden node (or ``node_name``).

    ``discover``: wait for discovery to complete, at most ``spin_time`` s; otherwise spin a
    fixed ``spin_time`` s first (0: not at all).
    """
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
        node = Node(
            node_name or f"_ros2cli_{os.getpid()}", context=ctx, start_parameter_services=False
        )
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        graph = GraphNode(node, executor)
        if discover:
            graph.wait_for_discovery(spin_time)
        elif spin_time > 0:
            graph.spin_for(spin_time)
        yield graph
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def print_types(entries: list[tuple[str, list[str]]], name: str) -> int:
    """``topic type`` / ``service type``: one type a line; an unknown name prints nothing, exit 1
    (as ros2topic and ros2service do)."""
    types = dict(entries)
    if name not in types:
        return 1
    for type_name in types[name]:
        print(type_name)
    return 0


def print_found(entries: list[tuple[str, list[str]]], type_name: str, count: bool) -> int:
    """``topic find`` / ``service find``: the names offering ``type_name``, or their count."""
    found = [n for n, t in entries if type_name in t]
    if count:
        print(len(found))
    else:
        for name in found:
            print(name)
    return 0
