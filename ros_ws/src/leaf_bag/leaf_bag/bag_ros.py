"""The rclpy side of bags shared by the recorder and the player: types and QoS conversion.

Bag-format code (leaf_bag) works on plain dicts; this module maps them to rclpy objects.
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import Any, TypeVar

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from leaf_bag import qos
from leaf_bag.errors import BagError
from leaf_common.node.params import declare_params
from leaf_common.node.spec import Param, ParamTable

_POLICIES = {
    "history": HistoryPolicy,
    "reliability": ReliabilityPolicy,
    "durability": DurabilityPolicy,
    "liveliness": LivelinessPolicy,
}
_NAMES = {  # rclpy enum member name -> rosbag2 short key
    "SYSTEM_DEFAULT": "system_default",
    "KEEP_LAST": "keep_last",
    "KEEP_ALL": "keep_all",
    "UNKNOWN": "unknown",
    "RELIABLE": "reliable",
    "BEST_EFFORT": "best_effort",
    "BEST_AVAILABLE": "best_available",
    "TRANSIENT_LOCAL": "transient_local",
    "VOLATILE": "volatile",
    "AUTOMATIC": "automatic",
    "MANUAL_BY_TOPIC": "manual_by_topic",
}


def message_class(type_name: str) -> Any:
    """The Python class of ``pkg/msg/Name`` (also ``pkg/srv/Name_Event``); BagError if absent."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3:
        raise BagError(f"message type {type_name!r} is not of the form package/msg/Name")
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise BagError(
            f"message type {type_name!r} is not installed (no Python module "
            f"{pkg}.{kind} with {name})"
        ) from None


def profile_to_dict(profile: QoSProfile) -> dict[str, Any]:
    """rclpy QoSProfile -> rosbag2 v9 dict (string enums, {sec, nsec} durations)."""
    out: dict[str, Any] = {}
    for key in ("history", "reliability", "durability", "liveliness"):
        member = getattr(profile, key)
        out[key] = _NAMES.get(member.name, "unknown")
    out["depth"] = int(profile.depth)
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        out[key] = qos.duration(getattr(profile, key).nanoseconds)
    out["avoid_ros_namespace_conventions"] = bool(profile.avoid_ros_namespace_conventions)
    return qos.normalize(out)


def dict_to_profile(d: dict[str, Any]) -> QoSProfile:
    """rosbag2 dict -> rclpy QoSProfile ('unknown' enums fall back to system defaults)."""
    d = qos.normalize(d)
    kwargs: dict[str, Any] = {}
    for key, enum in _POLICIES.items():
        value = d[key]
        if value == "unknown":
            value = "keep_last" if key == "history" else "system_default"
        kwargs[key] = getattr(enum, value.upper())
    kwargs["depth"] = max(1, int(d["depth"]))
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        ns = qos.duration_ns(d[key])
        if ns > 0 and d[key] != qos.INFINITE:
            kwargs[key] = Duration(nanoseconds=ns)
    kwargs["avoid_ros_namespace_conventions"] = bool(d["avoid_ros_namespace_conventions"])
    return QoSProfile(**kwargs)


Options = TypeVar("Options")


def declare_options(
    node: Node,
    opts: Options,
    verb: str,
    skip: tuple[str, ...] = (),
    extra: dict[str, Param] | None = None,
) -> Options:
    """Declare every field of ``opts`` as a read-only parameter (leaf_common's table) whose
    default is the parsed command-line value, so ``--ros-args -p name:=value`` overrides it
    and a misspelt ``-p`` key is refused; ``extra``: the node's other parameters. Returns
    the result."""
    fields = dataclasses.asdict(opts)
    table = ParamTable(
        node.get_name(),
        {
            **{
                key: Param(
                    default,
                    f"ros2 bag {verb} option {key}",
                    kind="str[]" if isinstance(default, list) and not default else "",
                )
                for key, default in fields.items()
                if key not in skip
            },
            **(extra or {}),
        },
    )
    params = declare_params(node, table)
    return type(opts)(**{k: (v if k in skip else params[k]) for k, v in fields.items()})
