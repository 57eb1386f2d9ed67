"""Interface classes by name, and filling a message from YAML data (for pub / service call)."""

from __future__ import annotations

import importlib
from typing import Any

import yaml

from .errors import CliError


def normalize_type(type_name: str, kind: str = "msg") -> str:
    """``pkg/Name`` or ``pkg/msg/Name`` -> ``pkg/msg/Name``."""
    parts = type_name.strip("/").split("/")
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or not all(parts):
        raise CliError(f"Invalid type '{type_name}': expected '<pkg>/{kind}/<Name>'")
    return "/".join(parts)


def get_class(type_name: str, kind: str = "msg") -> type:
    pkg, kind, name = normalize_type(type_name, kind).split("/")
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
    except ImportError as exc:
        raise CliError(f"Unknown type '{type_name}': package '{pkg}' has no Python "
                       f"{kind} module ({exc})") from None
    try:
        return getattr(module, name)
    except AttributeError:
        raise CliError(f"Unknown type '{type_name}': '{pkg}.{kind}' has no '{name}'") from None


def parse_yaml_values(text: str, what: str) -> dict:
    """The YAML argument of ``topic pub`` / ``service call`` as a mapping ('' -> {})."""
    try:
        data = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as exc:
        raise CliError(f"The {what} values '{text}' are not valid YAML: {exc}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise CliError(f"The {what} values must be a YAML mapping like '{{data: 1}}', "
                       f"got {type(data).__name__}: {text!r}")
    return data


def set_fields(msg: Any, values: dict, path: str = "", now: Any = None) -> Any:
    """Assign ``values`` to ``msg`` recursively; ``now``: a Time for 'now' stamps / 'auto' headers.

    Unknown fields and values of the wrong type raise CliError naming the field and the value.
    """
    fields = msg.get_fields_and_field_types()
    for key, value in values.items():
        where = f"{path}{key}"
        if key not in fields:
            raise CliError(f"Message {type(msg).__name__} has no field '{where}'; "
                           f"its fields are: {', '.join(fields)}")
        current = getattr(msg, key)
        ftype = fields[key]
        if ftype == "builtin_interfaces/Time" and value == "now" and now is not None:
            value = now
        elif ftype == "std_msgs/Header" and value == "auto" and now is not None:
            current.stamp = now
            continue
        if isinstance(value, dict) and hasattr(current, "get_fields_and_field_types"):
            set_fields(current, value, where + ".", now)
            continue
        if isinstance(value, list) and ftype.startswith("sequence<") and "/" in ftype:
            value = [_nested_from(ftype, v, f"{where}[{i}]", now) for i, v in enumerate(value)]
        elif _is_float_type(ftype):
            # YAML '1' for a float field is accepted, as rosidl_runtime_py does.
            if isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            elif isinstance(value, list):
                value = [float(v) if isinstance(v, int) and not isinstance(v, bool) else v
                         for v in value]
        try:
            setattr(msg, key, value)
        except (AssertionError, TypeError, ValueError) as exc:
            raise CliError(f"Invalid value {value!r} for field '{where}' of type {ftype}: "
                           f"{exc or 'wrong type or out of range'}") from None
    return msg


def _is_float_type(ftype: str) -> bool:
    base = ftype[len("sequence<"):].split(",")[0].rstrip(">") if ftype.startswith("sequence<") \
        else ftype.split("[")[0]
    return base in ("float", "double")


def _nested_from(ftype: str, value: Any, where: str, now: Any) -> Any:
    inner = ftype[len("sequence<"):].split(",")[0].rstrip(">")
    cls = get_class(inner)
    if not isinstance(value, dict):
        raise CliError(f"Invalid value {value!r} for '{where}': expected a mapping for {inner}")
    return set_fields(cls(), value, where + ".", now)
