"""``ros2 pkg list | executables [PKG] [--full-path] | prefix PKG [--share]``."""

from __future__ import annotations

import argparse

from . import ament


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("pkg", help="Various package related sub-commands")
    verbs = p.add_subparsers(dest="pkg_verb", metavar="Commands", required=True)
    lst = verbs.add_parser("list", help="Output a list of available packages")
    lst.set_defaults(func=_list)
    exe = verbs.add_parser("executables", help="Output a list of package specific executables")
    exe.add_argument("package_name", nargs="?", help="Name of the ROS package")
    exe.add_argument("--full-path", action="store_true",
                     help="Output the full path of executables")
    exe.set_defaults(func=_executables)
    pre = verbs.add_parser("prefix", help="Output the prefix path of a package")
    pre.add_argument("package_name", help="Name of the ROS package")
    pre.add_argument("--share", action="store_true", help="Show share directory for the package")
    pre.set_defaults(func=_prefix)


def _list(args: argparse.Namespace) -> int:
    for name in ament.package_names():
        print(name)
    return 0


def _executables(args: argparse.Namespace) -> int:
    pkgs = [args.package_name] if args.package_name else ament.package_names()
    for pkg in pkgs:
        for exe in ament.executables(pkg):
            if args.full_path:
                print(ament.find_executable(pkg, exe))
            else:
                print(f"{pkg} {exe}")
    return 0


def _prefix(args: argparse.Namespace) -> int:
    print(ament.package_share(args.package_name) if args.share
          else ament.package_prefix(args.package_name))
    return 0
