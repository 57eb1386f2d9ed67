"""``ros2 launch [--show-args] PKG FILE | PATH [name:=value ...]`` for YAML launch files."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from . import launch_file
from .errors import CliError
from .launch_runner import Supervisor


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "launch",
        help="Run a launch file",
        description="Run a YAML launch file (the real launch frontend format)",
    )
    p.add_argument(
        "-s",
        "--show-args",
        "--show-arguments",
        action="store_true",
        help="Show arguments that may be given to the launch file",
    )
    p.add_argument(
        "-p",
        "--print",
        "--print-description",
        action="store_true",
        help="Print the commands the launch would start, then exit (this "
        "implementation prints command lines, not the launch description tree)",
    )
    p.add_argument(
        "-n",
        "--noninteractive",
        action="store_true",
        help="The launch is not run from a terminal: on SIGINT, send SIGINT to "
        "every process itself (from a terminal they have it already)",
    )
    p.add_argument(
        "package_name",
        help="Name of the ROS package which contains the launch file, or a path to a launch file",
    )
    p.add_argument("launch_file_name", nargs="?", help="Name of the launch file")
    p.add_argument(
        "launch_arguments",
        nargs="*",
        help="Arguments to the launch file; '<name>:=<value>' (for duplicates, last one wins)",
    )
    p.set_defaults(func=main)


def parse_launch_arguments(items: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            raise CliError(
                f"Malformed launch argument '{item}', expected format '<name>:=<value>'"
            )
        out[name] = value
    return out


def resolve(args: argparse.Namespace) -> tuple[Path, list[str]]:
    rest = list(args.launch_arguments)
    first = Path(args.package_name)
    if first.is_file():
        if args.launch_file_name is not None:
            rest.insert(0, args.launch_file_name)
        return first, rest
    if args.launch_file_name is None:
        raise CliError(
            f"'{args.package_name}' is not a launch file; give a path to a launch "
            "file or 'PKG FILE'"
        )
    if ":=" in args.launch_file_name:
        raise CliError(
            f"'{args.package_name}' is not a launch file and "
            f"'{args.launch_file_name}' is a launch argument, not a file name"
        )
    return launch_file.find_launch_file(args.package_name, args.launch_file_name), rest


def show_args(path: Path) -> str:
    decls = launch_file.declared_args(path)
    if not decls:
        return "No arguments."
    lines = ["Arguments (pass arguments as '<name>:=<value>'):", ""]
    for d in decls:
        lines += [f"    '{d.name}':", f"        {d.description or 'no description given'}"]
        if d.default is not None:
            lines.append(f"        (default: '{d.default}')")
        lines.append("")
    return "\n".join(lines).rstrip("\n")


def main(args: argparse.Namespace) -> int:
    path, rest = resolve(args)
    if args.show_args:
        print(show_args(path))
        return 0
    desc = launch_file.load(path, parse_launch_arguments(rest))
    try:
        if args.print:
            for spec in desc.processes:
                env = " ".join(f"{k}={shlex.quote(v)}" for k, v in spec.env.items())
                print(f"{spec.label}: {(env + ' ') if env else ''}{shlex.join(spec.cmd)}")
            return 0
        return Supervisor(
            desc.processes,
            sigterm_timeout=desc.sigterm_timeout,
            sigkill_timeout=desc.sigkill_timeout,
            noninteractive=args.noninteractive,
        ).run()
    finally:
        desc.remove_temp_files()
