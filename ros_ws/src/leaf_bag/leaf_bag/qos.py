"""QoS profiles as rosbag2 stores them (plain dicts; the node converts to and from rclpy).

metadata.yaml version >= 9 and the MCAP channel metadata hold a list of maps with string
enums; older bags hold a YAML *string* with integer enums (rmw's values). Both are read.
"""

from __future__ import annotations

from typing import Any

import yaml

from leaf_bag.errors import BagError

INFINITE = {"sec": 9223372036, "nsec": 854775807}  # rmw's RMW_DURATION_INFINITE
_ENUMS = {  # rmw_qos_*_policy_e values -> rosbag2's short keys (rosbag2_storage/qos.cpp)
    "history": {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"},
    "reliability": {
        0: "system_default",
        1: "reliable",
        2: "best_effort",
        3: "unknown",
        4: "best_available",
    },
    "durability": {
        0: "system_default",
        1: "transient_local",
        2: "volatile",
        3: "unknown",
        4: "best_available",
    },
    "liveliness": {
        0: "system_default",
        1: "automatic",
        2: "manual_by_node",
        3: "manual_by_topic",
        4: "unknown",
        5: "best_available",
    },
}
_DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")
KEYS = (
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
)


def duration(ns: int) -> dict[str, int]:
    """{sec, nsec} of a duration in nanoseconds, rmw's infinity for int64 max and above."""
    if ns >= 2**63 - 1:
        return dict(INFINITE)
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def duration_ns(value: dict[str, int]) -> int:
    return int(value.get("sec", 0)) * 1_000_000_000 + int(value.get("nsec", 0))


def default_profile() -> dict[str, Any]:
    """rclcpp's default publisher profile: keep_last 10, reliable, volatile."""
    return {
        "history": "keep_last",
        "depth": 10,
        "reliability": "reliable",
        "durability": "volatile",
        "deadline": duration(0),
        "lifespan": duration(0),
        "liveliness": "system_default",
        "liveliness_lease_duration": duration(0),
        "avoid_ros_namespace_conventions": False,
    }


def normalize(profile: dict[str, Any], where: str = "QoS profile") -> dict[str, Any]:
    """One profile with string enums and every key present (missing keys take the defaults)."""
    if not isinstance(profile, dict):
        raise BagError(f"{where}: a QoS profile must be a map, got {profile!r}")
    out = default_profile()
    for key, value in profile.items():
        if key in _ENUMS:
            names = _ENUMS[key]
            if isinstance(value, int):
                if value not in names:
                    raise BagError(f"{where}: {key}={value} is not one of {sorted(names)}")
                value = names[value]
            elif value not in names.values():
                raise BagError(f"{where}: {key}={value!r} is not one of {sorted(names.values())}")
        elif key in _DURATIONS:
            value = {"sec": int(value.get("sec", 0)), "nsec": int(value.get("nsec", 0))}
        elif key == "depth":
            value = int(value)
        out[key] = value
    return out


def parse_profiles(value: Any, where: str = "offered_qos_profiles") -> list[dict[str, Any]]:
    """A list of profiles from either storage form (YAML string of v<9, list of v9), or ''/None."""
    if value is None or value == "":
        return []
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise BagError(f"{where}: not valid YAML ({exc})") from None
        if value is None:
            return []
    if not isinstance(value, list):
        raise BagError(f"{where}: expected a list of QoS profiles, got {type(value).__name__}")
    return [normalize(p, where) for p in value]


def dump_profiles(profiles: list[dict[str, Any]]) -> str:
    """The YAML string rosbag2 puts in the MCAP channel metadata (v9 string enums)."""
    if not profiles:
        return ""
    text = yaml.safe_dump(
        [{k: p[k] for k in KEYS} for p in profiles], sort_keys=False, default_flow_style=False
    )
    return text.rstrip("\n")


def adapt_offer(profiles: list[dict[str, Any]]) -> dict[str, Any]:
    """The publisher profile the player uses (rosbag2 ``adapt_offer_to_recorded_offers``).

    The recorded profile if every publisher offered the same one (history reset to keep_last,
    depth at least 10), else the default profile.
    """
    if not profiles:
        return default_profile()
    first = {k: v for k, v in profiles[0].items() if k not in ("history", "depth")}
    if any(
        {k: v for k, v in p.items() if k not in ("history", "depth")} != first
        for p in profiles[1:]
    ):
        return default_profile()
    out = dict(profiles[0])
    out["history"] = "keep_last"
    out["depth"] = max(10, int(out.get("depth") or 0))
    for key in ("reliability", "durability", "liveliness"):
        if out[key] in ("unknown", "best_available"):
            out[key] = default_profile()[key]
    return out


def adapt_request(profiles: list[dict[str, Any]], depth: int) -> dict[str, Any]:
    """The subscription profile the recorder uses (rosbag2 ``adapt_request_to_offers``).

    Reliable only if every publisher is reliable, transient_local only if every one is;
    keep_last ``depth``.
    """
    out = default_profile()
    out["depth"] = depth
    if not profiles or all(p["reliability"] == "reliable" for p in profiles):
        out["reliability"] = "reliable"
    else:
        out["reliability"] = "best_effort"
    if profiles and all(p["durability"] == "transient_local" for p in profiles):
        out["durability"] = "transient_local"
    return out


def incompatible(request: dict[str, Any], offered: list[dict[str, Any]]) -> list[str]:
    """Why a subscription with ``request`` cannot match some of the ``offered`` publishers
    (empty if it matches them all): a best-effort publisher needs a best-effort subscription,
    a volatile one a volatile subscription (the two policies rosbag2 adapts)."""
    why = []
    if request["reliability"] == "reliable" and any(
        p["reliability"] == "best_effort" for p in offered
    ):
        why.append("reliability")
    if request["durability"] == "transient_local" and any(
        p["durability"] == "volatile" for p in offered
    ):
        why.append("durability")
    return why
