"""Message -> YAML (and CSV) text exactly as ``ros2 topic echo`` prints it.

rosidl_runtime_py (``message_to_yaml``) is missing from the PyPI wheels; this is the same
conversion: fields in .msg order, ``bytes``/``byte`` as characters, ``uint8[]`` (array.array or
numpy) as lists of ints, numpy scalars as Python numbers, dumped by PyYAML with
``allow_unicode=True, width=sys.maxsize`` (so floats are repr-like: ``0.1``, ``1.0e-05``).
No ROS import: it works on any generated message object (``__slots__`` + ``SLOT_TYPES``).
"""

from __future__ import annotations

import array
import sys
from collections import OrderedDict
from typing import Any

import numpy
import yaml


class _Dumper(yaml.SafeDumper):
    """A private dumper so the OrderedDict representer is not registered globally."""


def _represent_ordereddict(dumper: yaml.SafeDumper, data: OrderedDict) -> yaml.Node:
    items = [(dumper.represent_data(k), dumper.represent_data(v)) for k, v in data.items()]
    return yaml.nodes.MappingNode("tag:yaml.org,2002:map", items)


_Dumper.add_representer(OrderedDict, _represent_ordereddict)


def is_message(value: Any) -> bool:
    return hasattr(value, "__slots__") and hasattr(value, "SLOT_TYPES")


def _type_name(value_type: Any) -> str:
    # Duck-typed on rosidl_parser.definition classes (BasicType, strings, NamespacedType).
    cls = type(value_type).__name__
    if hasattr(value_type, "typename"):
        return value_type.typename
    if cls in ("UnboundedString", "BoundedString"):
        return "string"
    if cls in ("UnboundedWString", "BoundedWString"):
        return "wstring"
    if hasattr(value_type, "namespaced_name"):
        return "/".join(value_type.namespaced_name())
    if hasattr(value_type, "name"):
        return value_type.name
    return "unknown"


def _abbreviate(value: Any, field_type: Any) -> str:
    cls = type(field_type).__name__
    name = _type_name(field_type.value_type)
    if cls == "Array":
        return f"<array type: {name}[{field_type.size}]>"
    if cls == "BoundedSequence":
        return f"<sequence type: {name}[{field_type.maximum_size}], length: {len(value)}>"
    if cls == "UnboundedSequence":
        return f"<sequence type: {name}, length: {len(value)}>"
    return "unknown"


def convert_value(
    value: Any,
    *,
    field_type: Any = None,
    truncate_length: int | None = None,
    no_arr: bool = False,
    no_str: bool = False,
) -> Any:
    """One field value -> plain YAML-able data (the rules of rosidl_runtime_py)."""
    kw = dict(truncate_length=truncate_length, no_arr=no_arr, no_str=no_str)
    if isinstance(value, bytes):
        cut = truncate_length is not None and len(value) > truncate_length
        text = "".join(chr(c) for c in (value[:truncate_length] if cut else value))
        return text + "..." if cut else text
    if isinstance(value, str):
        if no_str:
            return f"<string length: <{len(value)}>>"
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + "..."
        return value
    if isinstance(value, (list, tuple, array.array, numpy.ndarray)):
        typename = tuple if isinstance(value, tuple) else list
        if no_arr and field_type is not None:
            return _abbreviate(value, field_type)
        if truncate_length is not None and len(value) > truncate_length:
            return typename([convert_value(v, **kw) for v in value[:truncate_length]] + ["..."])
        return typename([convert_value(v, **kw) for v in value])
    if isinstance(value, dict):
        return OrderedDict((convert_value(k), convert_value(v, **kw)) for k, v in value.items())
    if isinstance(value, numpy.generic):
        return value.item()
    if isinstance(value, (bool, float, int)) or value is None:
        return value
    return message_to_ordereddict(value, **kw)


def message_to_ordereddict(
    msg: Any, *, truncate_length: int | None = None, no_arr: bool = False, no_str: bool = False
) -> OrderedDict:
    out: OrderedDict = OrderedDict()
    # __slots__ keeps the order of the .msg file; slot names carry a leading underscore.
    for slot, field_type in zip(msg.__slots__, msg.SLOT_TYPES):
        out[slot[1:]] = convert_value(
            getattr(msg, slot, None),
            field_type=field_type,
            truncate_length=truncate_length,
            no_arr=no_arr,
            no_str=no_str,
        )
    return out


def to_yaml(
    value: Any,
    *,
    truncate_length: int | None = None,
    no_arr: bool = False,
    no_str: bool = False,
    flow_style: bool = False,
) -> str:
    """A message (or a field selected from one) as YAML text, ending in a newline."""
    data = convert_value(value, truncate_length=truncate_length, no_arr=no_arr, no_str=no_str)
    text = yaml.dump(
        data, Dumper=_Dumper, allow_unicode=True, width=sys.maxsize, default_flow_style=flow_style
    )
    # A bare scalar (``--field data``) is dumped as a document ending in "...": keep the value.
    if text.endswith("\n...\n"):
        text = text[: -len("...\n")]
    return text


def _csv_value(
    value: Any, field_type: Any, truncate_length: int | None, no_arr: bool, no_str: bool
) -> str:
    if isinstance(value, (list, tuple, array.array, numpy.ndarray)):
        if no_arr and field_type is not None:
            return _abbreviate(value, field_type)
        parts = []
        for i, item in enumerate(value):
            if truncate_length is not None and i >= truncate_length:
                parts.append("...")
                break
            parts.append(_csv_value(item, None, truncate_length, no_arr, no_str))
        return ",".join(parts)
    if isinstance(value, (bool, bytes, float, int, str, numpy.number)):
        if isinstance(value, str) and no_str:
            return f"<string length: <{len(value)}>>"
        if (
            isinstance(value, (bytes, str))
            and truncate_length is not None
            and len(value) > truncate_length
        ):
            value = value[:truncate_length] + (b"..." if isinstance(value, bytes) else "...")
        return str(value)
    return to_csv(value, truncate_length=truncate_length, no_arr=no_arr, no_str=no_str)


def to_csv(
    msg: Any, *, truncate_length: int | None = None, no_arr: bool = False, no_str: bool = False
) -> str:
    """One message as ``ros2 topic echo --csv`` prints it (rosidl_runtime_py.message_to_csv):
    every leaf field in .msg order, comma-separated, values as ``str()`` gives them (``True``,
    ``0.1``, ``b'x'``), arrays flattened in place and cut after ``truncate_length`` with
    ``...``; no quoting, so a comma inside a string is not escaped (as in the real tool)."""
    fields = zip(msg.get_fields_and_field_types().keys(), msg.SLOT_TYPES)
    return ",".join(
        _csv_value(getattr(msg, name), ftype, truncate_length, no_arr, no_str)
        for name, ftype in fields
    )
