"""``--qos-*`` options of topic echo / hz / pub and the QoS they choose."""

from __future__ import annotations

import argparse
from typing import Any

PROFILES = (
    "sensor_data",
    "system_default",
    "services_default",
    "parameters",
    "parameter_events",
    "default",
)


def add_qos_arguments(p: argparse.ArgumentParser, default_profile: str) -> None:
    p.add_argument(
        "--qos-profile",
        choices=PROFILES,
        default=None,
        help=f"Quality of service preset profile (default: {default_profile})",
    )
    p.add_argument(
        "--qos-depth",
        type=int,
        metavar="N",
        help="Queue size setting (overrides the depth of --qos-profile)",
    )
    p.add_argument("--qos-history", choices=("system_default", "keep_last", "keep_all"))
    p.add_argument(
        "--qos-reliability",
        choices=("system_default", "reliable", "best_effort"),
        help="default: compatible with the running publishers",
    )
    p.add_argument(
        "--qos-durability",
        choices=("system_default", "transient_local", "volatile"),
        help="default: compatible with the running publishers",
    )
    p.add_argument("--qos-liveliness", choices=("system_default", "automatic", "manual_by_topic"))
    p.add_argument("--qos-liveliness-lease-duration-seconds", type=float, metavar="S")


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


def has_overrides(args: argparse.Namespace) -> bool:
    return any(
        getattr(args, name, None) is not None
        for name in (
            "qos_depth",
            "qos_history",
            "qos_reliability",
            "qos_durability",
            "qos_liveliness",
            "qos_liveliness_lease_duration_seconds",
        )
    )


def choose_qos(args: argparse.Namespace, default_profile: str, publishers: list | None) -> Any:
    """The QoS as ros2topic chooses it: the preset with the given overrides; without overrides
    (and ``publishers`` given: echo), the preset adapted to the running publishers (reliable /
    transient_local only if every publisher is)."""
    from rclpy.duration import Duration
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        LivelinessPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )

    base = _profile(args.qos_profile or default_profile)
    prof = QoSProfile(
        history=base.history,
        depth=base.depth,
        reliability=base.reliability,
        durability=base.durability,
        liveliness=base.liveliness,
    )
    if not has_overrides(args):
        if publishers:
            reliable = [
                p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers
            ]
            durable = [
                p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers
            ]
            if any(reliable) and not all(reliable):
                print(
                    "Some, but not all, publishers are offering QoSReliabilityPolicy.RELIABLE. "
                    "Falling back to QoSReliabilityPolicy.BEST_EFFORT as it will connect to "
                    "all publishers"
                )
            if any(durable) and not all(durable):
                print(
                    "Some, but not all, publishers are offering "
                    "QoSDurabilityPolicy.TRANSIENT_LOCAL. Falling back to "
                    "QoSDurabilityPolicy.VOLATILE as it will connect to all publishers"
                )
            prof.reliability = (
                ReliabilityPolicy.RELIABLE if all(reliable) else ReliabilityPolicy.BEST_EFFORT
            )
            prof.durability = (
                DurabilityPolicy.TRANSIENT_LOCAL if all(durable) else DurabilityPolicy.VOLATILE
            )
        return prof
    if args.qos_history:
        prof.history = HistoryPolicy.get_from_short_key(args.qos_history)
    if args.qos_durability:
        prof.durability = DurabilityPolicy.get_from_short_key(args.qos_durability)
    if args.qos_reliability:
        prof.reliability = ReliabilityPolicy.get_from_short_key(args.qos_reliability)
    if args.qos_liveliness:
        prof.liveliness = LivelinessPolicy.get_from_short_key(args.qos_liveliness)
    lease = args.qos_liveliness_lease_duration_seconds
    if lease is not None and lease >= 0:
        prof.liveliness_lease_duration = Duration(seconds=lease)
    if args.qos_depth and args.qos_depth >= 0:  # ros2topic ignores a depth of 0
        prof.depth = args.qos_depth
    elif prof.durability == DurabilityPolicy.TRANSIENT_LOCAL and prof.depth == 0:
        prof.depth = 1
    return prof
