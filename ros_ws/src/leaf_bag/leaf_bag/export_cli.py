"""``ros2 run leaf_lab bag_export BAG --topics T.. -o out/``: topics of a bag to CSV files.

No ROS needed (decoding uses the schemas stored in the bag).
"""

from __future__ import annotations

import argparse
import sys

from leaf_bag.errors import BagError
from leaf_bag.export import ARRAY_MODES, export_csv
from leaf_common.atomic import cli_errors


@cli_errors("bag_export")
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="bag_export", description=__doc__.splitlines()[0])
    p.add_argument("bag", help="bag directory or .mcap file")
    p.add_argument("--topics", nargs="+", default=[], help="topics (default: all with data)")
    p.add_argument("-o", "--output", required=True, help="output directory for <topic>.csv")
    p.add_argument(
        "--arrays",
        choices=ARRAY_MODES,
        default="flatten",
        help="arrays as name[i] columns, one row per element, or a JSON cell",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    ns = p.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        for path in export_csv(ns.bag, ns.topics, ns.output, ns.arrays, not ns.no_progress):
            print(path)
    except BagError as exc:
        print(f"bag_export: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
