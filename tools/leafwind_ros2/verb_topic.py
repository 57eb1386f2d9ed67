"""``ros2 topic list | info | type | find | echo | hz | pub``."""

from __future__ import annotations

import argparse
from typing import Any

from . import topic_echo, topic_hz, topic_pub
from .errors import CliError
from .graph import add_spin_time, graph_node, is_hidden, print_found, print_types, resolve_topic


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("topic", help="Various topic related sub-commands")
    p.add_argument(
        "--include-hidden-topics", action="store_true", help="Consider hidden topics as well"
    )
    verbs = p.add_subparsers(dest="topic_verb", metavar="Commands", required=True)
    lst = verbs.add_parser("list", help="Output a list of available topics")
    lst.add_argument(
        "-t", "--show-types", action="store_true", help="Additionally show the topic type"
    )
    lst.add_argument(
        "-c",
        "--count-topics",
        action="store_true",
        help="Only display the number of topics discovered",
    )
    _hidden(lst)
    lst.add_argument(
        "-v", "--verbose", action="store_true", help="List full details about each topic"
    )
    add_spin_time(lst)
    lst.set_defaults(func=_list)
    info = verbs.add_parser("info", help="Print information about a topic")
    info.add_argument("topic_name", help="Name of the ROS topic to get info (e.g. '/chatter')")
    info.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="Prints detailed information like the node name, node namespace, "
        "topic type, GUID and QoS Profile of the publishers and subscribers",
    )
    add_spin_time(info)
    info.set_defaults(func=_info)
    typ = verbs.add_parser("type", help="Print a topic's type")
    typ.add_argument("topic_name", help="Name of the ROS topic to get type (e.g. '/chatter')")
    _hidden(typ)
    add_spin_time(typ)
    typ.set_defaults(func=_type)
    find = verbs.add_parser("find", help="Output a list of available topics of a given type")
    find.add_argument(
        "topic_type", help="Name of the ROS topic type to filter for (e.g. 'std_msgs/msg/String')"
    )
    find.add_argument(
        "-c",
        "--count-topics",
        action="store_true",
        help="Only display the number of topics discovered",
    )
    _hidden(find)
    add_spin_time(find)
    find.set_defaults(func=_find)
    topic_echo.add_parser(verbs, add_spin_time)
    topic_hz.add_parser(verbs, add_spin_time)
    topic_pub.add_parser(verbs)


def _hidden(p: argparse.ArgumentParser) -> None:
    # Also accepted after the verb, as ros2topic does (argparse.SUPPRESS keeps the command's).
    p.add_argument(
        "--include-hidden-topics",
        action="store_true",
        default=argparse.SUPPRESS,
        help="Consider hidden topics as well",
    )


def _topics(args: argparse.Namespace, g: Any) -> list[tuple[str, list[str]]]:
    return [
        (n, t)
        for n, t in g.node.get_topic_names_and_types()
        if args.include_hidden_topics or not is_hidden(n)
    ]


def format_verbose_list(info: list[tuple[str, list[str], int, int]]) -> str:
    """``topic list -v``: both sections, as ros2topic prints them (each ends in a blank line)."""
    out = []
    for title, column, noun in (("Published", 2, "publisher"), ("Subscribed", 3, "subscriber")):
        out.append(f"{title} topics:\n")
        for row in info:
            count = row[column]
            if count:
                plural = "s" if count > 1 else ""
                out.append(f" * {row[0]} [{', '.join(row[1])}] {count} {noun}{plural}\n")
        out.append("\n")
    return "".join(out)


def _list(args: argparse.Namespace) -> int:
    with graph_node(args.spin_time, discover=True) as g:
        topics = _topics(args, g)
        info = [(n, t, g.node.count_publishers(n), g.node.count_subscribers(n)) for n, t in topics]
    if args.count_topics:
        print(len(topics))
    elif args.verbose:
        if topics:
            print(format_verbose_list(info), end="")
    else:
        for name, types in topics:
            print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _type(args: argparse.Namespace) -> int:
    with graph_node(args.spin_time, discover=True) as g:
        entries = _topics(args, g)
    return print_types(entries, args.topic_name)


def _find(args: argparse.Namespace) -> int:
    with graph_node(args.spin_time, discover=True) as g:
        entries = _topics(args, g)
    return print_found(entries, args.topic_type, args.count_topics)


def _info(args: argparse.Namespace) -> int:
    with graph_node(0.0) as g:
        topic = resolve_topic(g.node, args.topic_name)
        # The whole graph (every endpoint of the topic), then the topic: a name that is not
        # there once discovery is complete is unknown (no wait for the full --spin-time).
        g.wait_for_discovery(args.spin_time)
        types = g.topic_types(topic)
        if not types:
            raise CliError(f"Unknown topic '{topic}'", prefix=False)
        pubs = g.node.get_publishers_info_by_topic(topic)
        subs = g.node.get_subscriptions_info_by_topic(topic)
    type_str = types[0] if len(types) == 1 else types
    end = "\n\n" if args.verbose else "\n"
    print(f"Type: {type_str}", end=end)
    print(f"Publisher count: {len(pubs)}", end=end)
    if args.verbose:
        for endpoint in pubs:
            print(endpoint, end=end)
    print(f"Subscription count: {len(subs)}", end=end)
    if args.verbose:
        for endpoint in subs:
            print(endpoint, end=end)
    return 0
