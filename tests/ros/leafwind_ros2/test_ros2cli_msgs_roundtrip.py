"""Every leaf_interfaces message (and service request/response) survives rclpy serialization.

The types are enumerated from the installed msg/ and srv/ folders, so a new message is covered
without editing this test. Fields get non-default values, different per field.
"""

import importlib
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory
from rclpy.serialization import deserialize_message, serialize_message

SHARE = Path(get_package_share_directory("leaf_interfaces"))
MSGS = sorted(p.stem for p in (SHARE / "msg").glob("*.msg"))
SRVS = sorted(p.stem for p in (SHARE / "srv").glob("*.srv"))


def _value(t, k: int):
    """A non-default value for a rosidl_parser.definition type; k varies it per field."""
    kind = type(t).__name__
    if kind == "BasicType":
        name = t.typename
        if name == "boolean":
            return True
        if name == "octet":
            return bytes([k % 256])
        if name == "char":
            return chr(ord("a") + k % 26)
        if name in ("float", "double"):
            return 1.5 + k
        return 7 + k  # every integer type holds this (k stays small)
    if kind in ("UnboundedString", "BoundedString"):
        text = f"v{k} ü: 'q'"
        return text[: t.maximum_size] if kind == "BoundedString" else text
    if kind == "NamespacedType":
        return fill(getattr(importlib.import_module(".".join(t.namespaces)), t.name)(), k)
    if kind == "Array":
        return [_value(t.value_type, k + i) for i in range(t.size)]
    if kind in ("UnboundedSequence", "BoundedSequence"):
        n = 2 if kind == "UnboundedSequence" else min(2, t.maximum_size)
        return [_value(t.value_type, k + i) for i in range(n)]
    raise AssertionError(f"unhandled field type {kind}")


def fill(msg, k: int = 0):
    for i, (slot, t) in enumerate(zip(msg.__slots__, msg.SLOT_TYPES)):
        setattr(msg, slot[1:], _value(t, k + i))
    return msg


def test_every_message_type_is_listed():
    # Guards the enumeration itself: the types DESIGN.md names must be found.
    for name in (
        "HybridState",
        "ContactEvent",
        "TrackedMarkers",
        "SampleBlock",
        "ComparisonMetrics",
        "Heartbeat",
    ):
        assert name in MSGS


@pytest.mark.parametrize("name", MSGS)
def test_message_round_trip(name):
    cls = getattr(importlib.import_module("leaf_interfaces.msg"), name)
    msg = fill(cls())
    assert msg != cls(), "filled message must differ from the default one"
    data = serialize_message(msg)
    back = deserialize_message(data, cls)
    assert back == msg
    # Not the bytes: Fast CDR leaves alignment padding uncleared (a full run failed on one
    # padding byte of ContactEvent). Same length, and the second trip gives the same message.
    again = serialize_message(back)
    assert len(again) == len(data)
    assert deserialize_message(again, cls) == msg


@pytest.mark.parametrize("name", SRVS)
def test_service_round_trip(name):
    srv = getattr(importlib.import_module("leaf_interfaces.srv"), name)
    for cls in (srv.Request, srv.Response):
        msg = fill(cls())
        assert msg != cls()
        assert deserialize_message(serialize_message(msg), cls) == msg
