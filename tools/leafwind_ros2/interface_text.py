"""The text ``ros2 interface show`` prints: the file as installed, nested types expanded.

The root file is printed verbatim (comments kept); after every field whose type is a message,
that message's fields follow, indented by one tab per level, without comments or blank lines
(the real command's default; ``--all-comments`` keeps them, ``--no-comments`` drops them all).
"""

from __future__ import annotations

import re
from pathlib import Path

from . import ament

PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}
_FIELD = re.compile(r"^\s*([A-Za-z][\w/]*)(?:<=\d+)?(?:\[[^\]]*\])?\s+([A-Za-z]\w*)")


def strip_comment(line: str) -> str:
    """The line without its comment; a '#' inside a quoted default value is kept."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            return line[:i].rstrip()
    return line.rstrip()


def nested_type(line: str, pkg: str) -> str | None:
    """'pkg/msg/Name' of a field line's type if it is a message, else None (constants too)."""
    code = strip_comment(line)
    match = _FIELD.match(code)
    if not match:
        return None
    base = match.group(1)
    if base in PRIMITIVES or base.startswith(("string<", "wstring<")):
        return None
    if re.match(r"^\s*\S+\s+\w+\s*=", code):  # a constant: TYPE NAME=value
        return None
    parts = base.split("/")
    if len(parts) == 1:
        # Header without package is std_msgs/Header for historical reasons (rosidl_adapter).
        return "std_msgs/msg/Header" if base == "Header" else f"{pkg}/msg/{base}"
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return base


def _expand(lines: list[str], pkg: str, depth: int, comments: str) -> list[str]:
    out: list[str] = []
    for raw in lines:
        line = raw.rstrip("\n").rstrip()
        keep_all = comments == "all" or (comments == "root" and depth == 0)
        text = line if keep_all else strip_comment(line)
        if not text.strip() and not keep_all:
            continue
        out.append("\t" * depth + text)
        sub = nested_type(line, pkg)
        if sub:
            sub_pkg, _, _, path = ament.interface_file(sub)
            out += _expand(path.read_text().splitlines(), sub_pkg, depth + 1, comments)
    return out


def show(type_name: str, comments: str = "root") -> str:
    """comments: 'root' (default of ros2 interface show), 'all' or 'none'."""
    pkg, _, _, path = ament.interface_file(type_name)
    return "\n".join(_expand(Path(path).read_text().splitlines(), pkg, 0, comments))
