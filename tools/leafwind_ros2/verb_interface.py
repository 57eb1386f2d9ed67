"""``ros2 interface list | package PKG | packages | show TYPE``."""

from __future__ import annotations

import argparse

from . import ament, interface_text
from .errors import CliError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("interface", help="Show information about ROS interfaces")
    verbs = p.add_subparsers(dest="interface_verb", metavar="Commands", required=True)
    lst = verbs.add_parser("list", help="List all interface types available")
    lst.add_argument("-m", "--only-msgs", action="store_true", help="Print out only the messages")
    lst.add_argument("-s", "--only-srvs", action="store_true", help="Print out only the services")
    lst.add_argument(
        "-a", "--only-actions", action="store_true", help="Print out only the actions"
    )
    lst.set_defaults(func=_list)
    pkg = verbs.add_parser(
        "package", help="Output a list of available interface types within one package"
    )
    _kinds(pkg)
    pkg.add_argument("package_name", help="Name of the ROS package (e.g. 'example_interfaces')")
    pkg.set_defaults(func=_package)
    pkgs = verbs.add_parser("packages", help="Output a list of packages that provide interfaces")
    _kinds(pkgs)
    pkgs.set_defaults(func=_packages)
    show = verbs.add_parser("show", help="Output the interface definition")
    show.add_argument("type", help="Full interface type (e.g. 'std_msgs/msg/String')")
    group = show.add_mutually_exclusive_group()
    group.add_argument(
        "--all-comments",
        action="store_true",
        help="Show all comments, including for nested interface definitions",
    )
    group.add_argument("--no-comments", action="store_true", help="Show no comments or whitespace")
    show.set_defaults(func=_show)


def _kinds(p: argparse.ArgumentParser) -> None:
    p.add_argument("-m", "--only-msgs", action="store_true", help="Only message types")
    p.add_argument("-s", "--only-srvs", action="store_true", help="Only service types")
    p.add_argument("-a", "--only-actions", action="store_true", help="Only action types")


def _selected(args: argparse.Namespace) -> list[str]:
    chosen = [
        k
        for k, flag in (
            ("msg", args.only_msgs),
            ("srv", args.only_srvs),
            ("action", args.only_actions),
        )
        if flag
    ]
    return chosen or ["msg", "srv", "action"]


def _package(args: argparse.Namespace) -> int:
    by_pkg = ament.interfaces_by_package()
    if args.package_name not in ament.resources("packages"):
        raise CliError(f"Unknown package '{args.package_name}'", prefix=False)
    found = by_pkg.get(args.package_name, {})
    # ros2interface prints them in set order; sorted here (a valid order, and a stable one).
    for kind in _selected(args):
        for name in found.get(kind, []):
            print(name)
    return 0


def _packages(args: argparse.Namespace) -> int:
    by_pkg = ament.interfaces_by_package()
    if args.only_msgs or args.only_srvs or args.only_actions:
        # ros2interface looks at the first of -m, -s, -a given only.
        kind = "msg" if args.only_msgs else "srv" if args.only_srvs else "action"
        names = [p for p, kinds in by_pkg.items() if kinds.get(kind)]
    else:
        names = list(by_pkg)
    for name in sorted(names):
        print(name)
    return 0


def _list(args: argparse.Namespace) -> int:
    found = ament.interfaces()
    wanted = [
        k
        for k, flag in (
            ("msg", args.only_msgs),
            ("srv", args.only_srvs),
            ("action", args.only_actions),
        )
        if flag
    ] or list(found)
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
