"""``ros2 bag ...``: handed to the project's recorder/player CLI once it exists."""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys

BAG_CLI = "leaf_bag.cli"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bag", help="Various rosbag related sub-commands", add_help=False)
    p.add_argument("argv", nargs=argparse.REMAINDER)
    p.set_defaults(func=main)


def bag_cli_available() -> bool:
    try:
        return importlib.util.find_spec(BAG_CLI) is not None
    except ModuleNotFoundError:  # leaf_bag itself missing
        return False


def main(args: argparse.Namespace) -> int:
    if not bag_cli_available():
        print(
            "ros2 bag is not available yet: the recorder/player (leaf_bag.cli) is not "
            "installed in this checkout",
            file=sys.stderr,
        )
        return 1
    rc = importlib.import_module(BAG_CLI).main(list(args.argv))
    return int(rc or 0)
