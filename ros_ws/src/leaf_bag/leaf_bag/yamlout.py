"""A YAML emitter in yaml-cpp's block style (what rosbag2's metadata.yaml looks like).

PyYAML does not indent sequences under their key and quotes differently; rosbag2 users diff
metadata files, so we write the same text rosbag2 writes for the same content.
"""

from __future__ import annotations

import json
from functools import lru_cache
from typing import Any

import yaml


def _scalar(value: Any) -> str:
    if value is None:
        return "~"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    return _string(str(value))


# The recorder rewrites metadata.yaml at every flush with the same topic strings (QoS profiles
# are long YAML texts themselves): parsing each again with safe_load was ~40 % of the recorder's
# CPU in the virtual rig (py-spy, issue 15). Strings map to the same text every time.
@lru_cache(maxsize=4096)
def _string(text: str) -> str:
    if text == "":
        return '""'
    try:
        plain_ok = yaml.safe_load(text) == text and "\n" not in text and text.strip() == text
    except yaml.YAMLError:
        plain_ok = False
    if plain_ok and not any(c in text for c in ":#{}[],&*!|>'\"%@`"):
        return text
    return json.dumps(text)  # a JSON string is a valid YAML double-quoted scalar


def _emit(value: Any, indent: int, lines: list[str]) -> None:
    pad = " " * indent
    if isinstance(value, dict):
        for key, item in value.items():
            if isinstance(item, dict) and item:
                lines.append(f"{pad}{key}:")
                _emit(item, indent + 2, lines)
            elif isinstance(item, list) and item:
                lines.append(f"{pad}{key}:")
                _emit(item, indent + 2, lines)
            elif isinstance(item, list):
                lines.append(f"{pad}{key}:")
                lines.append(f"{pad}  []")
            elif isinstance(item, dict):
                lines.append(f"{pad}{key}: {{}}")
            else:
                lines.append(f"{pad}{key}: {_scalar(item)}")
    elif isinstance(value, list):
        for item in value:
            if isinstance(item, dict | list) and item:
                sub: list[str] = []
                _emit(item, indent + 2, sub)
                first = sub[0][indent + 2 :]
                lines.append(f"{pad}- {first}")
                lines.extend(sub[1:])
            elif isinstance(item, list | dict):
                lines.append(f"{pad}- []" if isinstance(item, list) else f"{pad}- {{}}")
            else:
                lines.append(f"{pad}- {_scalar(item)}")
    else:
        lines.append(pad + _scalar(value))


def dump(value: dict[str, Any]) -> str:
    """Block-style YAML text of a nested dict (no trailing newline, as yaml-cpp)."""
    lines: list[str] = []
    _emit(value, 0, lines)
    return "\n".join(lines)
