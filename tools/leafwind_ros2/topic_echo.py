"""``ros2 topic echo TOPIC [TYPE]``: print received messages as YAML, each followed by ``---``."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from typing import Any

import yaml

from .arg_types import int_at_least, positive_float
from .errors import CliError
from .graph import graph_node, resolve_topic
from .msg_types import get_class, normalize_type
from .msg_yaml import is_message, to_csv, to_yaml
from .qos_args import add_qos_arguments, choose_qos

DISCOVERY_TIMEOUT = 5.0


def add_parser(verbs: argparse._SubParsersAction, spin_time: Any) -> None:
    p = verbs.add_parser("echo", help="Output messages from a topic")
    p.add_argument("topic_name", help="Name of the ROS topic to listen to (e.g. '/chatter')")
    p.add_argument(
        "message_type", nargs="?", help="Type of the ROS message (e.g. 'std_msgs/msg/String')"
    )
    add_qos_arguments(p, "sensor_data")
    p.add_argument(
        "--field",
        type=str,
        default=None,
        help="Echo a selected field of a message, e.g. 'header.stamp'",
    )
    p.add_argument(
        "-f",
        "--full-length",
        action="store_true",
        help="Output all elements for arrays, bytes, and string with a length > "
        "'--truncate-length'",
    )
    p.add_argument(
        "-l",
        "--truncate-length",
        type=int_at_least(0),
        default=128,
        help="The length to truncate arrays, bytes, and string to (default: 128)",
    )
    p.add_argument("--no-arr", action="store_true", help="Don't print array fields of messages")
    p.add_argument("--no-str", action="store_true", help="Don't print string fields of messages")
    p.add_argument(
        "--flow-style",
        action="store_true",
        help="Print sequences in YAML flow style ([a, b]); not with --csv",
    )
    p.add_argument(
        "--csv",
        action="store_true",
        help="Output all recursive fields separated by commas (e.g. for plotting); "
        "with --include-message-info the message info comes first",
    )
    p.add_argument(
        "--no-lost-messages", action="store_true", help="Don't report when a message is lost"
    )
    p.add_argument("--raw", action="store_true", help="Echo the raw binary representation")
    p.add_argument(
        "--filter",
        dest="filter_expr",
        metavar="EXPR",
        help="Python expression to filter messages that are printed; it can use "
        "Python builtins and m (the message)",
    )
    p.add_argument("--once", action="store_true", help="Print the first message received and exit")
    p.add_argument(
        "--timeout",
        type=positive_float,
        default=None,
        metavar="N",
        help="Stop after N seconds (with --once: if no message came by then); "
        "exit code 0, as the real command",
    )
    p.add_argument(
        "-i",
        "--include-message-info",
        action="store_true",
        help="Shows the associated message info",
    )
    spin_time(p, DISCOVERY_TIMEOUT)
    p.set_defaults(func=main)


def compile_filter(expr: str | None) -> Callable[[Any], bool] | None:
    """``--filter EXPR``: a predicate on ``m`` (the message or the selected field)."""
    if not expr:
        return None
    try:
        code = compile(expr, "--filter", "eval")
    except SyntaxError as exc:
        raise CliError(f"Invalid --filter expression {expr!r}: {exc.msg}") from None

    def keep(m: Any) -> bool:
        try:
            return bool(eval(code, {}, {"m": m}))  # the user's own expression, as ros2topic
        except Exception as exc:
            raise CliError(
                f"--filter {expr!r} failed on a message: {type(exc).__name__}: {exc}"
            ) from None

    return keep


def format_output(
    value: Any, info: dict | None, args: argparse.Namespace, truncate: int | None
) -> str:
    """What ros2topic's echo prints for one received message (or selected field)."""
    if not is_message(value):
        # raw bytes or a non-message --field: printed with str(), whatever the format
        head = ""
        if info is not None:
            head = "---Got new message, message info:---\n" + f"{info}\n---Message data:---\n"
        return f"{head}{value}\n---\n"
    if args.csv:
        text = to_csv(value, truncate_length=truncate, no_arr=args.no_arr, no_str=args.no_str)
        if info is not None:
            text = ",".join(str(v) for v in info.values()) + "," + text
        return text + "\n"
    head = "" if info is None else yaml.dump(info) + "---\n"
    return (
        head
        + to_yaml(
            value,
            truncate_length=truncate,
            no_arr=args.no_arr,
            no_str=args.no_str,
            flow_style=args.flow_style,
        )
        + "---\n"
    )


def select_field(msg: Any, field: str | None) -> Any:
    if not field:
        return msg
    value = msg
    for i, name in enumerate(field.split(".")):
        if (
            not hasattr(value, "get_fields_and_field_types")
            or name not in value.get_fields_and_field_types()
        ):
            done = ".".join(field.split(".")[:i]) or "the message"
            valid = (
                ", ".join(value.get_fields_and_field_types())
                if hasattr(value, "get_fields_and_field_types")
                else "none (not a message)"
            )
            raise CliError(
                f"Invalid field '{field}': {done} has no field '{name}'; "
                f"valid fields there: {valid}"
            )
        value = getattr(value, name)
    return value


def main(args: argparse.Namespace) -> int:
    truncate = None if args.full_length else args.truncate_length
    if args.raw and args.field:
        raise CliError("--raw prints the serialized bytes; it cannot select a --field")
    keep = compile_filter(args.filter_expr)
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

        def on_message(msg: Any, info: Any) -> None:
            if args.once and state["count"]:
                return
            value = select_field(msg, args.field)
            if keep is not None and not keep(value):
                return
            state["count"] += 1
            shown = dict(info) if args.include_message_info else None
            sys.stdout.write(format_output(value, shown, args, truncate))
            sys.stdout.flush()

        _subscribe(g.node, cls, topic, on_message, qos, args)
        start = time.monotonic()
        while not (args.once and state["count"]):
            if args.timeout is not None and time.monotonic() - start > args.timeout:
                if not state["count"]:
                    print(
                        f"No message received on '{topic}' ({type_name}) within "
                        f"{args.timeout:g} s",
                        file=sys.stderr,
                    )
                break
            g.executor.spin_once(timeout_sec=0.1)
    return 0


def _on_lost(status: Any) -> None:
    sys.stdout.write(
        "A message was lost!!!\n\ttotal count change:"
        f"{status.total_count_change}\n\ttotal count: {status.total_count}---\n"
    )
    sys.stdout.flush()


def _subscribe(
    node: Any, cls: type, topic: str, callback: Any, qos: Any, args: argparse.Namespace
) -> Any:
    from rclpy.event_handler import SubscriptionEventCallbacks, UnsupportedEventTypeError

    events = None if args.no_lost_messages else SubscriptionEventCallbacks(message_lost=_on_lost)
    try:
        return node.create_subscription(
            cls, topic, callback, qos, event_callbacks=events, raw=args.raw
        )
    except UnsupportedEventTypeError:  # the rmw cannot report losses
        return node.create_subscription(cls, topic, callback, qos, raw=args.raw)
