"""``ros2 run [--prefix CMD] PKG EXE [args ...]``: exec the package's executable."""

from __future__ import annotations

import argparse
import os
import shlex

from . import ament
from .ros_args import split_ros_args


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "run",
        help="Run a package specific executable",
        description="Run a package specific executable",
    )
    p.add_argument(
        "--prefix",
        metavar="PREFIX",
        help="Prefix command, which should go before the executable "
        "(e.g. 'gdb -ex run --args'); split like a shell would",
    )
    p.add_argument("package_name", help="Name of the ROS package")
    p.add_argument("executable_name", help="Name of the executable")
    p.add_argument(
        "argv", nargs=argparse.REMAINDER, help="Pass arbitrary arguments to the executable"
    )
    p.set_defaults(func=main)


def child_env(env: dict[str, str] | None = None) -> dict[str, str]:
    """Environment for started nodes: discovery stays on this machine unless the user set it."""
    out = dict(os.environ if env is None else env)
    out.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return out


def command(pkg: str, exe: str, argv: list[str], prefix: str | None = None) -> list[str]:
    path = ament.find_executable(pkg, exe)
    # Validates --ros-args before rcl sees them; the arguments themselves pass through unchanged.
    split_ros_args(argv)
    return [*(shlex.split(prefix) if prefix else []), str(path), *argv]


def main(args: argparse.Namespace) -> int:
    cmd = command(args.package_name, args.executable_name, args.argv, args.prefix)
    # exec (not a child process): signals, the exit code and the terminal go to the node itself.
    os.execvpe(cmd[0], cmd, child_env())
    return 0  # not reached
