"""Entry point of the ``ros2`` command (``.venv/bin/ros2`` calls ``main()``)."""

from __future__ import annotations

import argparse
import os
import signal
import sys

from . import (
    completers,
    verb_bag,
    verb_interface,
    verb_launch,
    verb_node,
    verb_param,
    verb_pkg,
    verb_run,
    verb_service,
    verb_topic,
)
from .errors import CliError

VERBS = (
    verb_bag,
    verb_interface,
    verb_launch,
    verb_node,
    verb_param,
    verb_pkg,
    verb_run,
    verb_service,
    verb_topic,
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ros2",
        description="ros2 is an extensible command-line tool for ROS 2. (Leafwind's own "
        "implementation for wheel-only installs; see docs/ros2cli.md)",
    )
    sub = parser.add_subparsers(dest="command", metavar="Commands", required=True)
    for verb in VERBS:
        verb.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    completers.autocomplete(parser)  # only when the shell asks for completions
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CliError as exc:
        print(f"ros2 {args.command}: {exc}" if exc.prefix else str(exc), file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        return signal.SIGINT  # what ros2cli returns on Ctrl-C
    except BrokenPipeError:
        # `ros2 pkg list | head`: the reader left; silence the flush at interpreter exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
