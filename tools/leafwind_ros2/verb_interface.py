"""``ros2 interface list [-m|-s|-a]`` and ``ros2 interface show TYPE``."""

from __future__ import annotations

import argparse

from . import ament, interface_text


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("interface", help="Show information about ROS interfaces")
    verbs = p.add_subparsers(dest="interface_verb", metavar="Commands", required=True)
    lst = verbs.add_parser("list", help="List all interface types available")
    lst.add_argument("-m", "--only-msgs", action="store_true", help="Print out only the messages")
    lst.add_argument("-s", "--only-srvs", action="store_true", help="Print out only the services")
    lst.add_argument("-a", "--only-actions", action="store_true",
                     help="Print out only the actions")
    lst.set_defaults(func=_list)
    show = verbs.add_parser("show", help="Output the interface definition")
    show.add_argument("type", help="Full interface type (e.g. 'std_msgs/msg/String')")
    group = show.add_mutually_exclusive_group()
    group.add_argument("--all-comments", action="store_true",
                       help="Show all comments, including for nested interface definitions")
    group.add_argument("--no-comments", action="store_true", help="Show no comments or whitespace")
    show.set_defaults(func=_show)


def _list(args: argparse.Namespace) -> int:
    found = ament.interfaces()
    wanted = [k for k, flag in (("msg", args.only_msgs), ("srv", args.only_srvs),
                                ("action", args.only_actions)) if flag] or list(found)
    titles = {"msg": "Messages", "srv": "Services", "action": "Actions"}
    for kind in wanted:
        print(f"{titles[kind]}:")
        for name in found[kind]:
            print(f"    {name}")
    return 0


def _show(args: argparse.Namespace) -> int:
    comments = "all" if args.all_comments else "none" if args.no_comments else "root"
    print(interface_text.show(args.type, comments))
    return 0
