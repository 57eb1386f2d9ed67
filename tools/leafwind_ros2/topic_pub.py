"""``ros2 topic pub TOPIC TYPE 'yaml' [-r HZ] [-1|-t N]``."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from .arg_types import int_at_least, positive_float
from .errors import CliError
from .graph import graph_node, resolve_topic
from .msg_types import get_class, normalize_type, parse_yaml_values, set_fields
from .qos_args import add_qos_arguments, choose_qos


def add_parser(verbs: argparse._SubParsersAction) -> None:
    p = verbs.add_parser("pub", help="Publish a message to a topic")
    p.add_argument("topic_name", help="Name of the ROS topic to publish to (e.g. '/chatter')")
    p.add_argument("message_type", help="Type of the ROS message (e.g. 'std_msgs/String')")
    source = p.add_mutually_exclusive_group()
    source.add_argument(
        "values",
        nargs="?",
        default="{}",
        help="Values to fill the message with in YAML format (e.g. 'data: "
        "Hello'); 'now' for a Time field and 'auto' for a Header stamp "
        "the current time",
    )
    source.add_argument("--stdin", action="store_true", help="Read values from standard input")
    p.add_argument(
        "-r",
        "--rate",
        type=positive_float,
        default=1.0,
        metavar="N",
        help="Publishing rate in Hz (default: 1)",
    )
    p.add_argument(
        "-p",
        "--print",
        type=int,
        default=1,
        metavar="N",
        help="Only print every N-th published message (default: 1, 0: never)",
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument("-1", "--once", action="store_true", help="Publish one message and exit")
    group.add_argument(
        "-t",
        "--times",
        type=int_at_least(0),
        default=0,
        metavar="N",
        help="Publish this number of times and then exit",
    )
    p.add_argument(
        "-w",
        "--wait-matching-subscriptions",
        type=int_at_least(0),
        default=None,
        metavar="N",
        help="Wait until finding N matching subscriptions (default: 1 with --once "
        "or --times, 0 otherwise)",
    )
    p.add_argument(
        "--max-wait-time-secs",
        type=positive_float,
        default=None,
        metavar="SECONDS",
        help="Give up waiting for matching subscriptions after this time",
    )
    p.add_argument(
        "--keep-alive",
        type=positive_float,
        default=0.1,
        metavar="SECONDS",
        help="Keep publishing node alive for this time after the last message",
    )
    p.add_argument("-n", "--node-name", help="Name of the created publishing node")
    add_qos_arguments(p, "default")
    p.set_defaults(func=main)


def build_message(cls: type, text: str) -> tuple[Any, list]:
    """The message to publish and its stamp setters; a bad value is refused before any
    discovery (the real command refuses it too, but only after waiting for subscribers)."""
    values = parse_yaml_values(text, "message")
    if not isinstance(values, dict):
        raise CliError(
            f"The message values must be a YAML mapping like '{{data: 1}}', got "
            f"{type(values).__name__}: {text!r}",
            prefix=False,
        )
    msg = cls()
    return msg, set_fields(msg, values, expand_stamps=True)


def main(args: argparse.Namespace) -> int:
    cls = get_class(normalize_type(args.message_type))
    text = sys.stdin.read() if args.stdin else args.values
    msg, stamp_setters = build_message(cls, text)
    times = 1 if args.once else args.times
    wait_for = args.wait_matching_subscriptions
    if wait_for is None:
        wait_for = 1 if times else 0
    if wait_for == 0 and args.max_wait_time_secs is not None:
        raise CliError(
            "--max-wait-time-secs only applies with --wait-matching-subscriptions, "
            "--once or --times",
            prefix=False,
        )
    with graph_node(0.0, node_name=args.node_name) as g:
        topic = resolve_topic(g.node, args.topic_name)
        pub = g.node.create_publisher(cls, topic, choose_qos(args, "default", None))
        if wait_for:
            print(f"Waiting for at least {wait_for} matching subscription(s)...", flush=True)
            limit = args.max_wait_time_secs if args.max_wait_time_secs is not None else 1e9
            if not g.spin_until(lambda: pub.get_subscription_count() >= wait_for, limit):
                raise CliError(
                    f"Timed out waiting for subscribers: expected {wait_for} "
                    f"matching subscription(s) on '{topic}' within {limit:g} s, got "
                    f"{pub.get_subscription_count()}",
                    prefix=False,
                )
        print("publisher: beginning loop", flush=True)
        count = 0
        next_at = time.monotonic()
        while not times or count < times:
            stamp = g.node.get_clock().now().to_msg()
            for setter in stamp_setters:
                setter(stamp)
            pub.publish(msg)
            count += 1
            if args.print and count % args.print == 0:
                print(f"publishing #{count}: {msg!r}\n", flush=True)
            if times and count >= times:
                break
            next_at += 1.0 / args.rate
            # Spin (not sleep) so that discovery and QoS events keep being served.
            g.spin_for(max(0.0, next_at - time.monotonic()))
        g.spin_for(args.keep_alive)
    return 0
