"""Schema text for ROS 2 message types, built from the installed ``.msg`` files as rosbag2 does.

A port of rosbag2's ``LocalMessageDefinitionSource`` (rosbag2_cpp, Jazzy): the root ``.msg`` file
verbatim (comments kept), then every dependency once, depth first in lexicographic order, each
preceded by ``"\\n" + "=" * 80 + "\\nMSG: " + <name as written in the field> + "\\n"``. The
share directories are those of ``AMENT_PREFIX_PATH`` (and ``sys.prefix``, where the PyPI wheels
install), so the result is what Foxglove and ``mcap_ros2`` decode with.
"""

from __future__ import annotations

import os
import re
import sys
from functools import lru_cache
from pathlib import Path

from leaf_bag.errors import BagError

ENCODING = "ros2msg"
_DELIMITER = "=" * 80
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 "
    "string wstring".split()
)
_TYPE_NAME = re.compile(r"^([a-zA-Z0-9_]+)/(?:(msg|srv|action)/)?([a-zA-Z0-9_]+)$")


def prefixes() -> list[Path]:
    """Install prefixes searched for ``share/<pkg>/msg``: AMENT_PREFIX_PATH, then sys.prefix."""
    found = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if Path(sys.prefix) not in found:
        found.append(Path(sys.prefix))
    return found


def split_type(type_name: str) -> tuple[str, str, str]:
    """``pkg/msg/Name`` or ``pkg/Name`` -> (pkg, interface kind, Name); BagError otherwise."""
    m = _TYPE_NAME.match(type_name)
    if not m:
        raise BagError(f"message type {type_name!r} is not of the form package/msg/Name")
    return m.group(1), m.group(2) or "msg", m.group(3)


@lru_cache(maxsize=512)
def _definition_file(type_name: str) -> Path:
    pkg, kind, name = split_type(type_name)
    for prefix in prefixes():
        path = prefix / "share" / pkg / kind / f"{name}.msg"
        if path.is_file():
            return path
    searched = ", ".join(str(p / "share" / pkg / kind) for p in prefixes())
    raise BagError(f"unknown message type {type_name!r}: no {name}.msg in {searched}")


def _dependencies(text: str, package: str) -> list[str]:
    deps = set()
    for field_type in _FIELD_TYPE.findall(text):
        if field_type in _PRIMITIVES:
            continue
        deps.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(deps)  # rosbag2 keeps them in a std::set


def message_definition(type_name: str) -> str:
    """Full ``ros2msg`` schema text of ``type_name`` (e.g. ``sensor_msgs/msg/Image``).

    Raises BagError naming the type and the searched directories when a file is missing.
    Service event types (``pkg/srv/Name_Event``) have no ``.msg`` file and raise as well.
    """
    seen: set[tuple[str, str]] = set()

    def expand(name: str) -> str:
        path = _definition_file(name)
        text = path.read_text(encoding="utf-8")
        out = text
        for dep in _dependencies(text, split_type(name)[0]):
            pkg, _, dep_name = split_type(dep)
            if (pkg, dep_name) in seen:  # std_msgs/Header and std_msgs/msg/Header are one type
                continue
            seen.add((pkg, dep_name))
            out += f"\n{_DELIMITER}\nMSG: {dep}\n" + expand(dep)
        return out

    return expand(type_name)
