"""The ``--ros-args ... [--]`` part of a node's command line: split, validate and build it.

rcl parses these arguments inside the node (``rclpy.init``); the ros2 command passes them through
unchanged and only checks them first, so that a typo gets a clear message instead of rcl's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .errors import CliError

# Flags of the rcl argument grammar that take one value (rcl/arguments.h).
_WITH_VALUE = {
    "-p": "param",
    "--param": "param",
    "-r": "remap",
    "--remap": "remap",
    "--params-file": "params_file",
    "-e": "enclave",
    "--enclave": "enclave",
    "--log-level": "log_level",
    "--log-config-file": "log_config_file",
    "--log-file-name": "log_file_name",
}
_FLAGS = {
    f"--{mode}-{what}-logs"
    for mode in ("enable", "disable")
    for what in ("stdout", "rosout", "external-lib")
}


@dataclass
class RosArgs:
    """A command line split into the program's own arguments and the ROS arguments."""

    user_args: list[str] = field(default_factory=list)
    params: list[tuple[str, str]] = field(default_factory=list)
    remaps: list[tuple[str, str]] = field(default_factory=list)
    params_files: list[str] = field(default_factory=list)
    other: list[str] = field(default_factory=list)  # enclave, log flags ... kept verbatim


def _pair(kind: str, value: str) -> tuple[str, str]:
    name, sep, rhs = value.partition(":=")
    if not sep or not name:
        example = "name:=value" if kind == "param" else "from:=to"
        raise CliError(f"Invalid --ros-args {kind} '{value}': expected {example}")
    return name, rhs


def split_ros_args(argv: list[str], check_files: bool = True) -> RosArgs:
    """Split ``argv`` at every ``--ros-args`` scope (ended by ``--`` or the end of argv)."""
    out = RosArgs()
    i = 0
    in_ros = False
    while i < len(argv):
        tok = argv[i]
        if not in_ros:
            if tok == "--ros-args":
                in_ros = True
            else:
                out.user_args.append(tok)
            i += 1
            continue
        if tok == "--":
            in_ros = False
        elif tok == "--ros-args":
            pass  # a second scope simply continues
        elif tok in _WITH_VALUE:
            if i + 1 >= len(argv):
                raise CliError(f"--ros-args option '{tok}' needs a value")
            kind, value = _WITH_VALUE[tok], argv[i + 1]
            if kind == "param":
                out.params.append(_pair(kind, value))
            elif kind == "remap":
                out.remaps.append(_pair(kind, value))
            elif kind == "params_file":
                if check_files and not Path(value).is_file():
                    raise CliError(f"--params-file '{value}' does not exist or is not a file")
                out.params_files.append(value)
            else:
                out.other += [tok, value]
            i += 2
            continue
        elif tok in _FLAGS:
            out.other.append(tok)
        else:
            allowed = ", ".join(sorted(set(_WITH_VALUE) | _FLAGS))
            raise CliError(f"Unknown --ros-args option '{tok}'; allowed are: {allowed}")
        i += 1
    return out


def build_ros_args(
    params: list[tuple[str, str]] = (),
    remaps: list[tuple[str, str]] = (),
    params_files: list[str] = (),
    node_name: str | None = None,
    namespace: str | None = None,
) -> list[str]:
    """The ``--ros-args`` section for a node started by launch (empty if nothing to pass)."""
    out: list[str] = []
    if node_name:
        out += ["-r", f"__node:={node_name}"]
    if namespace:
        out += ["-r", f"__ns:={namespace if namespace.startswith('/') else '/' + namespace}"]
    for path in params_files:
        out += ["--params-file", str(path)]
    for name, value in params:
        out += ["-p", f"{name}:={value}"]
    for src, dst in remaps:
        out += ["-r", f"{src}:={dst}"]
    return ["--ros-args", *out] if out else []
