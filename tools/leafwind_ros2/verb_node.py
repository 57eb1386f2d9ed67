"""``ros2 node list`` and ``ros2 node info NODE``."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .errors import CliError
from .graph import add_spin_time, graph_node, is_hidden


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("node", help="Various node related sub-commands")
    verbs = p.add_subparsers(dest="node_verb", metavar="Commands", required=True)
    lst = verbs.add_parser("list", help="Output a list of available nodes")
    lst.add_argument("-a", "--all", action="store_true", help="Display all nodes even hidden ones")
    lst.add_argument(
        "-c",
        "--count-nodes",
        action="store_true",
        help="Only display the number of nodes discovered",
    )
    add_spin_time(lst)
    lst.set_defaults(func=_list)
    info = verbs.add_parser("info", help="Output information about a node")
    info.add_argument("node_name", help="Node name to request information")
    info.add_argument(
        "--include-hidden",
        action="store_true",
        help="Display hidden topics, services, and actions as well",
    )
    add_spin_time(info)
    info.set_defaults(func=_info)


def fully_qualified(name: str, namespace: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


def node_names(g: Any, include_hidden: bool) -> list[str]:
    """Full names of the discovered nodes; a node is hidden when its base name starts with '_'
    (as ros2node decides: a hidden namespace does not hide it)."""
    return [
        fully_qualified(n, ns)
        for n, ns in g.node.get_node_names_and_namespaces()
        if include_hidden or (n and not n.startswith("_"))
    ]


def _list(args: argparse.Namespace) -> int:
    with graph_node(args.spin_time, discover=True) as g:
        names = sorted(node_names(g, args.all))
    if args.count_nodes:
        print(len(names))
    elif names:
        if len(set(names)) < len(names):
            print(
                "WARNING: Be aware that there are nodes in the graph that share an exact "
                "name, which can have unintended side effects.",
                file=sys.stderr,
            )
        print("\n".join(names))
    return 0


def split_node_name(full_name: str) -> tuple[str, str]:
    """'/ns/name' -> ('name', '/ns'); 'name' -> ('name', '/')."""
    full = full_name if full_name.startswith("/") else "/" + full_name
    namespace, name = full.rsplit("/", 1)
    return name, namespace or "/"


def format_section(title: str, entries: list[tuple[str, list[str]]]) -> str:
    """One section of ``node info``: the title, then ``    name: type, type`` lines (an empty
    section has one empty line: ros2node prints its empty list as a line of its own)."""
    lines = [f"    {name}: {', '.join(types)}" for name, types in entries] or [""]
    return f"  {title}:\n" + "\n".join(lines) + "\n"


def node_info_text(g: Any, full_name: str, include_hidden: bool) -> str:
    from rclpy.action import (
        get_action_client_names_and_types_by_node,
        get_action_server_names_and_types_by_node,
    )

    name, namespace = split_node_name(full_name)
    node = g.node
    queries = (
        ("Subscribers", node.get_subscriber_names_and_types_by_node),
        ("Publishers", node.get_publisher_names_and_types_by_node),
        ("Service Servers", node.get_service_names_and_types_by_node),
        ("Service Clients", node.get_client_names_and_types_by_node),
        ("Action Servers", lambda n, ns: get_action_server_names_and_types_by_node(node, n, ns)),
        ("Action Clients", lambda n, ns: get_action_client_names_and_types_by_node(node, n, ns)),
    )
    out = [full_name + "\n"]
    for title, query in queries:
        entries = [
            (n, list(t)) for n, t in query(name, namespace) if include_hidden or not is_hidden(n)
        ]
        out.append(format_section(title, entries))
    return "".join(out)


def _info(args: argparse.Namespace) -> int:
    full = args.node_name if args.node_name.startswith("/") else "/" + args.node_name
    with graph_node(args.spin_time, discover=True) as g:
        names = node_names(g, args.include_hidden)
        if full not in names:
            # ros2node compares the name as given; '/x' and 'x' are the same node here.
            raise CliError(f"Unable to find node '{args.node_name}'", prefix=False)
        if names.count(full) > 1:
            print(
                f"There are {names.count(full)} nodes in the graph with the exact name "
                f'"{full}". You are seeing information about only one of them.',
                file=sys.stderr,
            )
        text = node_info_text(g, full, args.include_hidden)
    print(text, end="")
    return 0
