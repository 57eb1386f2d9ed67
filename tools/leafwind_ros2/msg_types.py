"""Interface classes by name, and filling a message from YAML data (for pub / service call).

The generated message classes of the Jazzy wheels do not check assigned values unless
``ROS_PYTHON_CHECK_FIELDS=1``: a string stored in a float64 field is published as garbage and
one stored in a nested message aborts the process in the C conversion. So every value is
converted and checked here, against the field's rosidl type, before anything is published.

The rules follow rosidl_runtime_py's ``set_message_fields`` (what the real ``ros2 topic pub`` and
``ros2 service call`` use) where it refuses a value or converts it losslessly (``'1.5'`` for a
float, ``1`` for a float, a number for a string); where it would silently change the value
(``int(1.5)``, ``bool('false')``, 300 in a uint8) this refuses instead. Refusals are
``Failed to populate field: ...`` with exit code 1, as the real command's.
"""

from __future__ import annotations

import array
import importlib
import math
from collections.abc import Callable
from typing import Any

import numpy
import yaml

from .errors import CliError

_INT_RANGES = {
    "int8": (-(2**7), 2**7 - 1),
    "uint8": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
_FLOAT32_MAX = 3.4028234663852886e38
# rosidl (IDL) names -> the names of .msg files, for messages users read.
_MSG_NAMES = {"boolean": "bool", "octet": "byte", "float": "float32", "double": "float64"}

StampSetter = Callable[[Any], None]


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
        raise CliError(
            f"Unknown type '{type_name}': package '{pkg}' has no Python {kind} module ({exc})"
        ) from None
    try:
        return getattr(module, name)
    except AttributeError:
        raise CliError(f"Unknown type '{type_name}': '{pkg}.{kind}' has no '{name}'") from None


def parse_yaml_values(text: str, what: str) -> Any:
    """The YAML argument of ``topic pub`` / ``service call`` (any YAML value; None for '')."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        detail = " ".join(str(exc).split())
        raise CliError(f"The {what} values {text!r} are not valid YAML: {detail}") from None


def type_name_of(field_type: Any) -> str:
    """A rosidl_parser.definition type as the .msg syntax spells it (``float64[3]``)."""
    kind = type(field_type).__name__
    if kind == "BasicType":
        return _MSG_NAMES.get(field_type.typename, field_type.typename)
    if kind in ("UnboundedString", "UnboundedWString"):
        return "string" if kind == "UnboundedString" else "wstring"
    if kind in ("BoundedString", "BoundedWString"):
        base = "string" if kind == "BoundedString" else "wstring"
        return f"{base}<={field_type.maximum_size}"
    if kind == "NamespacedType":
        return "/".join(field_type.namespaced_name())
    if kind == "Array":
        return f"{type_name_of(field_type.value_type)}[{field_type.size}]"
    if kind == "BoundedSequence":
        return f"{type_name_of(field_type.value_type)}[<={field_type.maximum_size}]"
    if kind == "UnboundedSequence":
        return f"{type_name_of(field_type.value_type)}[]"
    return kind


def message_type_name(msg: Any) -> str:
    """``pkg/msg/Name`` of a message instance (``pkg.msg._name`` module)."""
    cls = type(msg)
    return "/".join(cls.__module__.split(".")[:2] + [cls.__name__])


def _fields(msg: Any) -> list[tuple[str, Any]]:
    # Names in .msg order zipped with their rosidl types, as the generated classes define both.
    return list(zip(msg.get_fields_and_field_types().keys(), msg.SLOT_TYPES))


class _Refused(Exception):
    """One value that cannot be stored: the reason, before the field path is added."""


def _refuse(where: str, field_type: Any, value: Any, reason: str) -> CliError:
    return CliError(
        f"Failed to populate field: {reason} (field '{where}' is "
        f"{type_name_of(field_type)}, got {value!r})",
        prefix=False,
    )


def _to_float(field_type: Any, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise _Refused("expected a number")
    try:
        result = float(value)  # '1.5' and '.nan' as text are numbers, as for the real tool
    except (ValueError, OverflowError) as exc:
        raise _Refused(str(exc)) from None
    if field_type.typename == "float" and math.isfinite(result) and abs(result) > _FLOAT32_MAX:
        raise _Refused(f"out of range: float32 holds at most {_FLOAT32_MAX:g} in magnitude")
    return result


def _to_int(field_type: Any, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise _Refused("expected an integer")
    if isinstance(value, float):
        if not value.is_integer():
            raise _Refused("expected an integer (a fraction would be cut off)")
        result = int(value)
    elif isinstance(value, str):
        try:
            result = int(value)
        except ValueError as exc:
            raise _Refused(str(exc)) from None
    else:
        result = value
    lo, hi = _INT_RANGES[field_type.typename]
    if not lo <= result <= hi:
        raise _Refused(f"out of range: {field_type.typename} holds {lo} .. {hi}")
    return result


def _to_basic(field_type: Any, value: Any) -> Any:
    name = field_type.typename
    if name == "boolean":
        if not isinstance(value, bool):
            raise _Refused("expected true or false")
        return value
    if name in ("float", "double", "long double"):
        return _to_float(field_type, value)
    if name in _INT_RANGES:
        return _to_int(field_type, value)
    if name == "octet":
        if isinstance(value, bytes) and len(value) == 1:
            return value
        if isinstance(value, str) and len(value) == 1 and ord(value) < 256:
            return bytes([ord(value)])
        if isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= 255:
            return bytes([value])
        raise _Refused("expected one byte: an integer 0 .. 255 or one character")
    if name in ("char", "wchar"):
        if isinstance(value, str) and len(value) == 1 and (name == "wchar" or ord(value) < 128):
            return value
        raise _Refused("expected one character")
    raise _Refused(f"unsupported field type {name}")


def _to_string(field_type: Any, value: Any) -> str:
    if value is None or isinstance(value, (dict, list, tuple)):
        raise _Refused("expected a string")
    text = value if isinstance(value, str) else str(value)
    limit = getattr(field_type, "maximum_size", None)
    if limit is not None and len(text) > limit:
        raise _Refused(f"too long: {len(text)} characters, at most {limit}")
    return text


class _Filler:
    def __init__(self, expand_stamps: bool) -> None:
        self.expand_stamps = expand_stamps
        self.stamp_setters: list[StampSetter] = []

    def fill(self, msg: Any, values: Any, path: str) -> Any:
        if not isinstance(values, dict):
            what = f"field '{path.rstrip('.')}'" if path else "the message"
            raise CliError(
                f"Failed to populate field: value {values!r} for {what} "
                f"({message_type_name(msg)}) must be a YAML mapping, not "
                f"{type(values).__name__}",
                prefix=False,
            )
        fields = dict(_fields(msg))
        for key, value in values.items():
            where = f"{path}{key}"
            if key not in fields:
                raise CliError(
                    f"Failed to populate field: '{type(msg).__name__}' object has no "
                    f"attribute '{key}' (field '{where}'; the fields of "
                    f"{message_type_name(msg)} are: {', '.join(fields) or 'none'})",
                    prefix=False,
                )
            converted = self.convert(fields[key], getattr(msg, key), value, where, msg, key)
            if converted is not _STAMP:
                setattr(msg, key, converted)
        return msg

    def convert(
        self,
        field_type: Any,
        current: Any,
        value: Any,
        where: str,
        parent: Any = None,
        key: str = "",
    ) -> Any:
        kind = type(field_type).__name__
        if kind == "NamespacedType":
            type_name = "/".join(field_type.namespaced_name())
            if self.expand_stamps and parent is not None:
                if type_name == "builtin_interfaces/msg/Time" and value == "now":
                    self.stamp_setters.append(lambda t, m=parent, k=key: setattr(m, k, t))
                    return _STAMP
                if type_name == "std_msgs/msg/Header" and value == "auto":
                    header = getattr(parent, key)
                    self.stamp_setters.append(lambda t, h=header: setattr(h, "stamp", t))
                    return _STAMP
            return self.fill(type(current)(), value, where + ".")
        if kind in ("Array", "BoundedSequence", "UnboundedSequence"):
            return self._sequence(field_type, current, value, where)
        try:
            if kind == "BasicType":
                return _to_basic(field_type, value)
            return _to_string(field_type, value)
        except _Refused as exc:
            raise _refuse(where, field_type, value, str(exc)) from None

    def _sequence(self, field_type: Any, current: Any, value: Any, where: str) -> Any:
        kind = type(field_type).__name__
        if not isinstance(value, (list, tuple)):
            raise _refuse(where, field_type, value, "expected a YAML list like [1, 2]")
        if kind == "Array" and len(value) != field_type.size:
            raise _refuse(
                where,
                field_type,
                value,
                f"expected exactly {field_type.size} elements, got {len(value)}",
            )
        if kind == "BoundedSequence" and len(value) > field_type.maximum_size:
            raise _refuse(
                where,
                field_type,
                value,
                f"expected at most {field_type.maximum_size} elements, got {len(value)}",
            )
        inner = field_type.value_type
        if type(inner).__name__ == "NamespacedType":
            cls = getattr(importlib.import_module(".".join(inner.namespaces)), inner.name)
            return [self.fill(cls(), v, f"{where}[{i}].") for i, v in enumerate(value)]
        items = [self.convert(inner, None, v, f"{where}[{i}]") for i, v in enumerate(value)]
        # The container the generated class uses for this field (its default value's type).
        if isinstance(current, array.array):
            return array.array(current.typecode, items)
        if isinstance(current, numpy.ndarray):
            return numpy.array(items, dtype=current.dtype)
        return items


_STAMP = object()  # marker: the field is stamped at publish time


def set_fields(msg: Any, values: Any, *, expand_stamps: bool = False) -> list[StampSetter]:
    """Fill ``msg`` from YAML data, every value checked against its field's type.

    ``expand_stamps`` (``topic pub``): ``now`` in a ``builtin_interfaces/Time`` field and
    ``auto`` in a ``std_msgs/Header`` field are stamped when publishing; the returned setters
    take the current time. Refusals raise CliError (``Failed to populate field: ...``).
    """
    filler = _Filler(expand_stamps)
    filler.fill(msg, values, "")
    return filler.stamp_setters
