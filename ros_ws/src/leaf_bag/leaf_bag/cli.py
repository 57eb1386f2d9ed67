"""``ros2 bag record|play|info|reindex`` with rosbag2's flags: ``main(argv) -> exit code``.

The project's ``ros2`` command calls ``main(sys.argv[2:])``. ``record`` and ``play`` import
their node lazily (this package stays free of rclpy otherwise); ``info`` and ``reindex`` never
touch ROS. Errors in the bag or the options print one line naming the file and the problem
and return 1; Ctrl-C closes a recording cleanly and returns 0.
"""

from __future__ import annotations

import argparse
import sys

from leaf_bag import options
from leaf_bag.errors import BagError


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ros2 bag", description="rosbag2-compatible bags")
    sub = parser.add_subparsers(dest="verb", required=True, metavar="record|play|info|reindex")
    options.add_record_arguments(sub.add_parser("record", help="record topics into a bag"))
    options.add_play_arguments(sub.add_parser("play", help="replay a bag"))
    info = sub.add_parser("info", help="print a bag's summary")
    info.add_argument("bag_path")
    info.add_argument("-s", "--storage", default="mcap", choices=["mcap"])
    info.add_argument("-t", "--topic-name", action="store_true", help="topic names only")
    info.add_argument("-v", "--verbose", action="store_true", help="accepted (no extra data)")
    reindex = sub.add_parser("reindex", help="rebuild metadata.yaml and damaged files")
    reindex.add_argument("bag_path")
    reindex.add_argument("-s", "--storage", default="mcap", choices=["mcap"])
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one verb; returns the process exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: list[str] = []
    if "--ros-args" in argv:  # rosbag2 passes --remap etc. to the node as ROS arguments
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    try:
        ns = _parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        if ns.verb == "info":
            from leaf_bag.info import info_and_warnings

            text, warnings = info_and_warnings(ns.bag_path, topic_names_only=ns.topic_name)
            print(text)
            for w in warnings:
                print(f"ros2 bag info: warning: {w}", file=sys.stderr)
            return 0
        if ns.verb == "reindex":
            from leaf_bag.reindex import reindex

            print(reindex(ns.bag_path).text())
            return 0
        if ns.verb == "record":
            opts = options.record_options(ns)
            from leaf_bag.recorder_node import run_recorder

            return run_recorder(opts, ros_args)
        opts = options.play_options(ns)
        from leaf_bag.player_node import run_player

        return run_player(opts, ros_args)
    except BagError as exc:
        print(f"ros2 bag {ns.verb}: error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # e.g. reindex in a folder that cannot be written
        print(f"ros2 bag {ns.verb}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    sys.exit(main())
