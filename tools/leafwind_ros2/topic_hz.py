"""``ros2 topic hz TOPIC [-w N]``: average receive rate, printed about once a second."""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

from .arg_types import int_at_least
from .graph import graph_node, resolve_topic
from .msg_types import get_class, normalize_type
from .qos_args import add_qos_arguments, choose_qos


def add_parser(verbs: argparse._SubParsersAction, spin_time: Any) -> None:
    p = verbs.add_parser("hz", help="Print the average publishing rate to screen")
    p.add_argument("topic_name", help="Name of the ROS topic to listen to (e.g. '/chatter')")
    p.add_argument("message_type", nargs="?", help="Type of the ROS message (optional)")
    p.add_argument(
        "-w",
        "--window",
        type=int_at_least(1),
        default=10000,
        help="Window size, in # of messages, for calculating rate (default: 10000)",
    )
    p.add_argument(
        "--wall-time",
        action="store_true",
        help="Calculates rate using wall time (the node clock otherwise)",
    )
    p.add_argument(
        "--max-reports",
        type=int_at_least(1),
        default=None,
        metavar="N",
        help="Exit after N reports (not in the real ros2; for scripts and tests)",
    )
    add_qos_arguments(p, "sensor_data")
    spin_time(p, 5.0)
    p.set_defaults(func=main)


def rate_stats(intervals: list[float]) -> tuple[float, float, float, float, int]:
    """(rate, min, max, std dev, window) as ros2topic's ROSTopicHz computes them."""
    n = len(intervals)
    mean = sum(intervals) / n
    rate = 1.0 / mean if mean > 0.0 else 0.0
    std_dev = math.sqrt(sum((x - mean) ** 2 for x in intervals) / n)
    return rate, min(intervals), max(intervals), std_dev, n + 1


def format_stats(stats: tuple[float, float, float, float, int]) -> str:
    rate, lo, hi, std, window = stats
    return (
        f"average rate: {rate:.3f}\n\tmin: {lo:.3f}s max: {hi:.3f}s "
        f"std dev: {std:.5f}s window: {window}"
    )


def main(args: argparse.Namespace) -> int:
    with graph_node(0.0) as g:
        topic = resolve_topic(g.node, args.topic_name)
        if args.message_type:
            type_name = normalize_type(args.message_type)
        else:
            type_name = g.wait_for_topic_type(topic, args.spin_time)
        qos = choose_qos(args, "sensor_data", g.node.get_publishers_info_by_topic(topic))
        intervals: list[float] = []
        last: list[float] = []
        fresh = [False]

        def now() -> float:
            if args.wall_time:
                return time.monotonic()
            return g.node.get_clock().now().nanoseconds * 1e-9

        def on_message(_raw: bytes) -> None:
            t = now()
            if last and t < last[0]:
                print("WARNING: time has reset")  # e.g. a player's /clock restarted
                intervals.clear()
            elif last:
                intervals.append(t - last[0])
                if len(intervals) > args.window:  # ros2topic keeps `window` intervals
                    del intervals[0]
                fresh[0] = True
            last[:] = [t]

        # raw=True: rate measurement must not pay for deserialisation (ros2cli#871).
        g.node.create_subscription(get_class(type_name), topic, on_message, qos, raw=True)
        reports = 0
        next_print = time.monotonic() + 1.0
        while args.max_reports is None or reports < args.max_reports:
            g.executor.spin_once(timeout_sec=0.05)
            if time.monotonic() >= next_print:
                next_print += 1.0
                if fresh[0] and intervals:
                    fresh[0] = False
                    print(format_stats(rate_stats(intervals)), flush=True)
                    reports += 1
    return 0
