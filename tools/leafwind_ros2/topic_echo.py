"""``ros2 topic echo TOPIC [TYPE]``: print received messages as YAML, each followed by ``---``."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from .errors import CliError
from .graph import graph_node, resolve_topic
from .msg_types import get_class, normalize_type
from .msg_yaml import to_yaml
from .qos_args import add_qos_arguments, choose_qos

DISCOVERY_TIMEOUT = 5.0


def add_parser(verbs: argparse._SubParsersAction, spin_time: Any) -> None:
    p = verbs.add_parser("echo", help="Output messages from a topic")
    p.add_argument("topic_name", help="Name of the ROS topic to listen to (e.g. '/chatter')")
    p.add_argument("message_type", nargs="?",
                   help="Type of the ROS message (e.g. 'std_msgs/msg/String')")
    add_qos_arguments(p, "sensor_data")
    p.add_argument("--field", type=str, default=None,
                   help="Echo a selected field of a message, e.g. 'header.stamp'")
    p.add_argument("-f", "--full-length", action="store_true",
                   help="Output all elements for arrays, bytes, and string with a length > "
                        "'--truncate-length'")
    p.add_argument("-l", "--truncate-length", type=_non_negative, default=128,
                   help="The length to truncate arrays, bytes, and string to (default: 128)")
    p.add_argument("--no-arr", action="store_true", help="Don't print array fields of messages")
    p.add_argument("--no-str", action="store_true", help="Don't print string fields of messages")
    p.add_argument("--flow-style", action="store_true",
                   help="Print sequences in YAML flow style ([a, b])")
    p.add_argument("--once", action="store_true", help="Print the first message received and exit")
    p.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                   help="Give up (exit code 1) if no message arrives within this time")
    spin_time(p, DISCOVERY_TIMEOUT)
    p.set_defaults(func=main)


def _non_negative(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} is negative; use a length >= 0")
    return value


def select_field(msg: Any, field: str | None) -> Any:
    if not field:
        return msg
    value = msg
    for i, name in enumerate(field.split(".")):
        if not hasattr(value, "get_fields_and_field_types") or \
                name not in value.get_fields_and_field_types():
            done = ".".join(field.split(".")[:i]) or "the message"
            valid = (", ".join(value.get_fields_and_field_types())
                     if hasattr(value, "get_fields_and_field_types") else "none (not a message)")
            raise CliError(f"Invalid field '{field}': {done} has no field '{name}'; "
                           f"valid fields there: {valid}")
        value = getattr(value, name)
    return value


def main(args: argparse.Namespace) -> int:
    truncate = None if args.full_length else args.truncate_length
    with graph_node(0.0) as g:
        topic = resolve_topic(g.node, args.topic_name)
        if args.message_type:
            type_name = normalize_type(args.message_type)
        else:
            type_name = g.wait_for_topic_type(topic, args.spin_time)
        cls = get_class(type_name)
        if args.field:
            select_field(cls(), args.field)  # a bad --field fails before any message arrives
        qos = choose_qos(args, "sensor_data", g.node.get_publishers_info_by_topic(topic))
        state = {"count": 0}

        def on_message(msg: Any) -> None:
            if args.once and state["count"]:
                return
            state["count"] += 1
            text = to_yaml(select_field(msg, args.field), truncate_length=truncate,
                           no_arr=args.no_arr, no_str=args.no_str, flow_style=args.flow_style)
            sys.stdout.write(text + "---\n")
            sys.stdout.flush()

        g.node.create_subscription(cls, topic, on_message, qos)
        start = time.monotonic()
        while not (args.once and state["count"]):
            if args.timeout is not None and not state["count"] and \
                    time.monotonic() - start > args.timeout:
                raise CliError(f"No message received on '{topic}' ({type_name}) within "
                               f"{args.timeout:g} s")
            g.executor.spin_once(timeout_sec=0.1)
    return 0
