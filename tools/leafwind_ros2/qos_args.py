"""``--qos-*`` options of topic echo / hz / pub and the QoS they choose."""

from __future__ import annotations

import argparse
from typing import Any

PROFILES = ("sensor_data", "system_default", "services_default", "parameters",
            "parameter_events", "default")


def add_qos_arguments(p: argparse.ArgumentParser, default_profile: str) -> None:
    p.add_argument("--qos-profile", choices=PROFILES, default=None,
                   help=f"Quality of service preset profile (default: {default_profile}, "
                        "adapted to the publishers when subscribing)")
    p.add_argument("--qos-depth", type=int, metavar="N", help="Queue size setting")
    p.add_argument("--qos-history", choices=("system_default", "keep_last", "keep_all"))
    p.add_argument("--qos-reliability", choices=("system_default", "reliable", "best_effort"))
    p.add_argument("--qos-durability", choices=("system_default", "transient_local", "volatile"))


def _profile(name: str) -> Any:
    from rclpy import qos

    return {
        "sensor_data": qos.qos_profile_sensor_data,
        "system_default": qos.qos_profile_system_default,
        "services_default": qos.qos_profile_services_default,
        "parameters": qos.qos_profile_parameters,
        "parameter_events": qos.qos_profile_parameter_events,
        "default": qos.QoSProfile(depth=10),
    }[name]


def choose_qos(args: argparse.Namespace, default_profile: str, publishers: list | None) -> Any:
    """The profile, adapted like ros2topic: reliable / transient_local only if all pubs are."""
    import copy

    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )

    base = copy.copy(_profile(args.qos_profile or default_profile))
    prof = QoSProfile(history=base.history, depth=base.depth, reliability=base.reliability,
                      durability=base.durability)
    if publishers and args.qos_profile is None:
        if all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers):
            prof.reliability = ReliabilityPolicy.RELIABLE
        else:
            prof.reliability = ReliabilityPolicy.BEST_EFFORT
        if all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers):
            prof.durability = DurabilityPolicy.TRANSIENT_LOCAL
        else:
            prof.durability = DurabilityPolicy.VOLATILE
    if args.qos_depth is not None:
        prof.depth = args.qos_depth
    if args.qos_history:
        prof.history = HistoryPolicy.get_from_short_key(args.qos_history)
    if args.qos_reliability:
        prof.reliability = ReliabilityPolicy.get_from_short_key(args.qos_reliability)
    if args.qos_durability:
        prof.durability = DurabilityPolicy.get_from_short_key(args.qos_durability)
    return prof
