"""``ros2 node list``."""

from __future__ import annotations

import argparse

from .graph import DEFAULT_SPIN_TIME, graph_node, is_hidden


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("node", help="Various node related sub-commands")
    verbs = p.add_subparsers(dest="node_verb", metavar="Commands", required=True)
    lst = verbs.add_parser("list", help="Output a list of available nodes")
    lst.add_argument("-a", "--all", action="store_true", help="Display all nodes even hidden ones")
    lst.add_argument("-c", "--count-nodes", action="store_true",
                     help="Only display the number of nodes discovered")
    lst.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME, metavar="SECONDS",
                     help=f"Spin time to wait for discovery (default: {DEFAULT_SPIN_TIME:g})")
    lst.add_argument("--no-daemon", action="store_true", help="Accepted; no daemon is used")
    lst.set_defaults(func=_list)


def fully_qualified(name: str, namespace: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


def _list(args: argparse.Namespace) -> int:
    with graph_node(args.spin_time) as g:
        names = sorted({fully_qualified(n, ns) for n, ns in g.node.get_node_names_and_namespaces()
                        if args.all or not is_hidden(fully_qualified(n, ns))})
    if args.count_nodes:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0
