"""``ros2 bag info`` text, in the layout of rosbag2 Jazzy (rosbag2_py/format_bag_metadata.cpp)."""

from __future__ import annotations

import time

from leaf_bag.metadata import NO_START, BagMetadata
from leaf_bag.reader import BagReader

_INDENT = " " * 19  # the longest label ("Topic information: ")
SERVICE_EVENT_SUFFIX = "/_service_event"


def format_size(size: int) -> str:
    """1024-based, 0 decimals in B, else 1 (rosbag2's format_file_size)."""
    value, units, i = float(size), ["B", "KiB", "MiB", "GiB", "TiB"], 0
    while value >= 1024 and i < 4:
        value /= 1024
        i += 1
    return f"{value:.0f} {units[i]}" if i == 0 else f"{value:.1f} {units[i]}"


def _seconds(ns: int) -> str:
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def format_time_point(ns: int) -> str:
    """``Nov 28 2018 18:02:18.600000000 (1543456938.600000000)`` in local time."""
    tm = time.localtime(ns // 1_000_000_000)
    return (
        f"{time.strftime('%b %e %Y', tm)} {time.strftime('%H:%M:%S', tm)}"
        f".{ns % 1_000_000_000:09d} ({_seconds(ns)})"
    )


def _lines(label: str, items: list[str]) -> list[str]:
    if not items:
        return [label]
    return [label + items[0]] + [_INDENT + item for item in items[1:]]


def format_info(meta: BagMetadata, bag_size: int) -> str:
    """The text ``ros2 bag info`` prints (starts with an empty line, ends without a newline)."""
    topics = [t for t in meta.topics if not t.name.endswith(SERVICE_EVENT_SUFFIX)]
    services = [t for t in meta.topics if t.name.endswith(SERVICE_EVENT_SUFFIX)]
    start = meta.starting_time_ns if meta.starting_time_ns != NO_START else 0
    out = [""]
    out += _lines("Files:             ", list(meta.relative_file_paths))
    out.append(f"Bag size:          {format_size(bag_size)}")
    out.append(f"Storage id:        {meta.storage_identifier}")
    out.append(f"ROS Distro:        {meta.ros_distro or 'unknown'}")
    out.append(f"Duration:          {_seconds(meta.duration_ns)}s")
    out.append(f"Start:             {format_time_point(start)}")
    out.append(f"End:               {format_time_point(start + meta.duration_ns)}")
    out.append(f"Messages:          {sum(t.message_count for t in topics)}")
    out += _lines(
        "Topic information: ",
        [
            f"Topic: {t.name} | Type: {t.type} | Count: {t.message_count} | "
            f"Serialization Format: {t.serialization_format}"
            for t in topics
        ],
    )
    out.append(f"Service:           {len(services)}")
    service_lines = [
        f"Service: {t.name[: -len(SERVICE_EVENT_SUFFIX)]} | Type: "
        f"{t.type.removesuffix('_Event')} | Event Count: {t.message_count} | "
        f"Serialization Format: {t.serialization_format}"
        for t in services
    ]
    label = "Service information: "
    if service_lines:
        out.append(label + service_lines[0])
        out += [" " * len(label) + s for s in service_lines[1:]]
    else:
        out.append(label)
    return "\n".join(out)


def info(path: str, topic_names_only: bool = False) -> str:
    """Info text of the bag at ``path`` (a directory or a bare ``.mcap``)."""
    return info_and_warnings(path, topic_names_only)[0]


def info_and_warnings(path: str, topic_names_only: bool = False) -> tuple[str, list[str]]:
    """Info text and what is wrong with the files (truncated, without index, ...), each
    warning saying how to repair it."""
    reader = BagReader(path)
    warnings = list(reader.problems)
    if topic_names_only:
        return "\n".join(
            t.name for t in reader.metadata.topics if not t.name.endswith(SERVICE_EVENT_SUFFIX)
        ), warnings
    return format_info(reader.metadata, reader.size_bytes), warnings
