"""Options of ``record`` and ``play`` with rosbag2's flag names (argparse; no ROS imports).

``ros2 bag record|play`` (via ``cli.main``) and ``ros2 run leaf_lab recorder|player`` parse the
same flags into these dataclasses; the nodes declare each option as a read-only parameter whose
default is the parsed value, so ``--ros-args -p name:=value`` works as well.
"""

from __future__ import annotations

import argparse
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from leaf_bag.errors import BagError


@dataclass
class RecordOptions:
    output: str = ""
    all_topics: bool = False
    topics: list[str] = field(default_factory=list)
    regex: str = ""
    exclude_regex: str = ""
    exclude_topics: list[str] = field(default_factory=list)
    include_hidden_topics: bool = False
    include_unpublished_topics: bool = False
    compression: str = "none"  # MCAP chunk compression: none | lz4 | zstd
    chunk_size: int = 768 * 1024
    max_bag_size: int = 0
    max_bag_duration: float = 0.0
    polling_interval_ms: int = 100
    start_paused: bool = False
    use_sim_time: bool = False
    node_name: str = "rosbag2_recorder"
    custom_data: list[str] = field(default_factory=list)  # K=V
    queue_depth: int = 1000
    flush_interval_s: float = 0.5


@dataclass
class PlayOptions:
    bag_path: str = ""
    rate: float = 1.0
    loop: bool = False
    start_offset: float = 0.0
    delay: float = 0.0
    playback_duration: float = -1.0
    topics: list[str] = field(default_factory=list)
    exclude_topics: list[str] = field(default_factory=list)
    regex: str = ""
    exclude_regex: str = ""
    remap: list[str] = field(default_factory=list)  # old:=new
    clock_hz: float = 0.0  # 0 = no /clock
    start_paused: bool = False
    node_name: str = "rosbag2_player"
    qos_profile_overrides_path: str = ""


def add_record_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "topics_positional",
        nargs="*",
        metavar="topics",
        help="topics to record (deprecated in rosbag2, use --topics)",
    )
    p.add_argument(
        "-a",
        "--all",
        "--all-topics",
        dest="all_topics",
        action="store_true",
        help="record all topics (hidden topics excluded)",
    )
    p.add_argument("--topics", nargs="+", default=[], help="topics to record")
    p.add_argument("-e", "--regex", default="", help="record topics matching this regex")
    p.add_argument("--exclude-regex", "-x", default="", help="exclude topics matching this")
    p.add_argument("--exclude-topics", nargs="+", default=[], help="topics not to record")
    p.add_argument("--include-hidden-topics", action="store_true")
    p.add_argument(
        "--include-unpublished-topics",
        action="store_true",
        help="also subscribe to topics that have no publisher yet (as rosbag2: "
        "their QoS is then the default, re-adapted when publishers appear)",
    )
    p.add_argument(
        "-o",
        "--output",
        default="",
        help="bag directory (default rosbag2_YYYY_MM_DD-HH_MM_SS); must not exist",
    )
    p.add_argument("-s", "--storage", default="mcap", choices=["mcap"])
    p.add_argument(
        "-b",
        "--max-bag-size",
        type=int,
        default=0,
        help="split at this size in bytes (0 = never; min 1024)",
    )
    p.add_argument(
        "-d",
        "--max-bag-duration",
        type=float,
        default=0.0,
        help="split after this many seconds (0 = never)",
    )
    p.add_argument(
        "--storage-preset-profile",
        default="",
        choices=["", "none", "fastwrite", "zstd_fast", "zstd_small"],
    )
    p.add_argument(
        "--storage-config-file",
        default="",
        help="YAML with rosbag2 mcap keys: compression (None|Lz4|Zstd), chunkSize",
    )
    p.add_argument(
        "--chunk-compression",
        default="",
        choices=["", "none", "lz4", "zstd"],
        help="MCAP chunk compression (leaf_lab flag; same as a preset)",
    )
    p.add_argument("--compression-mode", default="none", choices=["none", "file", "message"])
    p.add_argument("--compression-format", default="", choices=["", "zstd", "lz4"])
    p.add_argument(
        "-p", "--polling-interval", type=int, default=100, help="topic discovery period [ms]"
    )
    p.add_argument("--start-paused", action="store_true")
    p.add_argument(
        "--use-sim-time",
        action="store_true",
        help="log_time from /clock; nothing is written before the first /clock",
    )
    p.add_argument("--node-name", default="rosbag2_recorder")
    p.add_argument("--custom-data", nargs="+", default=[], metavar="KEY=VALUE")
    p.add_argument(
        "--max-cache-size",
        type=int,
        default=0,
        help="accepted for compatibility; the MCAP chunk is the cache",
    )
    p.add_argument(
        "--disable-keyboard-controls",
        action="store_true",
        help="accepted for compatibility (there are no keyboard controls)",
    )
    p.add_argument(
        "--queue-depth",
        type=int,
        default=1000,
        help="subscription queue depth (leaf_lab; rosbag2 uses its QoS depth)",
    )
    p.add_argument(
        "--flush-interval",
        type=float,
        default=0.5,
        help="seconds between chunk flushes (<= 1 s loses at most 1 s on a kill)",
    )


def record_options(ns: argparse.Namespace) -> RecordOptions:
    compression = "none"
    chunk_size = 768 * 1024
    if ns.compression_mode != "none":
        raise BagError(
            f"--compression-mode {ns.compression_mode}: rosbag2 file/message "
            "compression is not supported for MCAP here; use chunk compression "
            "(--storage-preset-profile zstd_fast or --chunk-compression zstd|lz4)"
        )
    if ns.storage_preset_profile in ("zstd_fast", "zstd_small"):
        compression = "zstd"
        chunk_size = 4 * 1024 * 1024 if ns.storage_preset_profile == "zstd_small" else chunk_size
    if ns.storage_config_file:
        cfg = _storage_config(Path(ns.storage_config_file))
        compression = cfg.get("compression", compression)
        chunk_size = cfg.get("chunk_size", chunk_size)
    if ns.chunk_compression:
        compression = ns.chunk_compression
    topics = list(ns.topics) + list(ns.topics_positional)
    if not (ns.all_topics or topics or ns.regex):
        raise BagError("record: give one of -a/--all, --topics T.. or -e/--regex")
    for kv in ns.custom_data:
        if "=" not in kv:
            raise BagError(f"--custom-data {kv!r}: expected KEY=VALUE")
    if ns.max_bag_size and ns.max_bag_size < 1024:
        raise BagError(f"--max-bag-size {ns.max_bag_size}: below the MCAP minimum of 1024 B")
    if not 0 < ns.flush_interval <= 1.0:
        raise BagError(f"--flush-interval {ns.flush_interval}: must be in (0, 1] s")
    if ns.polling_interval <= 0 or ns.queue_depth <= 0:
        raise BagError(
            f"--polling-interval {ns.polling_interval} and --queue-depth "
            f"{ns.queue_depth} must be > 0"
        )
    output = ns.output or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
    if Path(output).exists():
        raise BagError(
            f"{output}: output bag directory already exists (nothing is "
            "overwritten); choose another -o"
        )
    return RecordOptions(
        output=output,
        all_topics=ns.all_topics,
        topics=topics,
        regex=ns.regex,
        exclude_regex=ns.exclude_regex,
        exclude_topics=list(ns.exclude_topics),
        include_hidden_topics=ns.include_hidden_topics,
        include_unpublished_topics=ns.include_unpublished_topics,
        compression=compression,
        chunk_size=chunk_size,
        max_bag_size=ns.max_bag_size,
        max_bag_duration=ns.max_bag_duration,
        polling_interval_ms=ns.polling_interval,
        start_paused=ns.start_paused,
        use_sim_time=ns.use_sim_time,
        node_name=ns.node_name,
        custom_data=list(ns.custom_data),
        queue_depth=ns.queue_depth,
        flush_interval_s=ns.flush_interval,
    )


def _storage_config(path: Path) -> dict:
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise BagError(f"{path}: cannot read storage config ({exc})") from None
    if not isinstance(data, dict):
        raise BagError(f"{path}: storage config must be a YAML map")
    out = {}
    if "compression" in data:
        value = str(data["compression"]).lower()
        if value not in ("none", "lz4", "zstd"):
            raise BagError(
                f"{path}: compression={data['compression']!r} is not one of None, Lz4, Zstd"
            )
        out["compression"] = value
    if "chunkSize" in data:
        out["chunk_size"] = int(data["chunkSize"])
    return out


def add_play_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag_path", help="bag directory or .mcap file")
    p.add_argument("-s", "--storage", default="mcap", choices=["mcap"])
    p.add_argument("-r", "--rate", type=float, default=1.0)
    p.add_argument("-l", "--loop", action="store_true")
    p.add_argument("--start-offset", type=float, default=0.0, help="seconds into the bag")
    p.add_argument(
        "-d",
        "--delay",
        type=float,
        default=0.0,
        help="seconds to wait before playing (before each loop)",
    )
    p.add_argument(
        "--playback-duration",
        type=float,
        default=-1.0,
        help="seconds of bag time to play (-1 = all)",
    )
    p.add_argument("--topics", nargs="+", default=[])
    p.add_argument("--exclude-topics", nargs="+", default=[])
    p.add_argument("-e", "--regex", default="")
    p.add_argument("-x", "--exclude-regex", default="")
    p.add_argument("-m", "--remap", nargs="+", default=[], metavar="OLD:=NEW")
    p.add_argument(
        "--clock",
        nargs="?",
        type=float,
        const=40.0,
        default=0.0,
        metavar="HZ",
        help="publish /clock (default 40 Hz)",
    )
    p.add_argument("-p", "--start-paused", action="store_true")
    p.add_argument("--node-name", default="rosbag2_player")
    p.add_argument("--qos-profile-overrides-path", default="")
    p.add_argument(
        "--read-ahead-queue-size",
        type=int,
        default=1000,
        help="accepted for compatibility (reading is streamed)",
    )
    p.add_argument(
        "--disable-keyboard-controls",
        action="store_true",
        help="accepted for compatibility (there are no keyboard controls)",
    )


def play_options(ns: argparse.Namespace) -> PlayOptions:
    if not ns.rate > 0:
        raise BagError(f"--rate {ns.rate}: must be > 0")
    if ns.clock < 0:
        raise BagError(f"--clock {ns.clock}: must be > 0 Hz")
    if ns.start_offset < 0 or ns.delay < 0:
        raise BagError(f"--start-offset {ns.start_offset} and --delay {ns.delay} must be >= 0")
    for r in ns.remap:
        if ":=" not in r:
            raise BagError(f"--remap {r!r}: expected OLD:=NEW")
    return PlayOptions(
        bag_path=ns.bag_path,
        rate=ns.rate,
        loop=ns.loop,
        start_offset=ns.start_offset,
        delay=ns.delay,
        playback_duration=ns.playback_duration,
        topics=list(ns.topics),
        exclude_topics=list(ns.exclude_topics),
        regex=ns.regex,
        exclude_regex=ns.exclude_regex,
        remap=list(ns.remap),
        clock_hz=ns.clock,
        start_paused=ns.start_paused,
        node_name=ns.node_name,
        qos_profile_overrides_path=ns.qos_profile_overrides_path,
    )


def is_hidden(topic: str) -> bool:
    """A topic with a token starting with '_' (rosbag2/ros2cli's topic_or_service_is_hidden)."""
    return any(token.startswith("_") for token in topic.split("/") if token)


class TopicFilter:
    """rosbag2's topic selection: explicit names, -a, -e regex, then the exclusions."""

    def __init__(
        self,
        all_topics: bool = True,
        topics: list[str] | None = None,
        regex: str = "",
        exclude_regex: str = "",
        exclude_topics: list[str] | None = None,
        include_hidden: bool = False,
    ) -> None:
        try:
            self._regex = re.compile(regex) if regex else None
            self._exclude = re.compile(exclude_regex) if exclude_regex else None
        except re.error as exc:
            raise BagError(f"topic regex {regex or exclude_regex!r} is invalid: {exc}") from None
        self._names = {_absolute(t) for t in topics or []}
        self._excluded = {_absolute(t) for t in exclude_topics or []}
        self._all = all_topics or not (self._names or self._regex)
        self._hidden = include_hidden

    def __call__(self, topic: str) -> bool:
        if topic in self._excluded or (self._exclude and self._exclude.search(topic)):
            return False
        if topic in self._names:
            return True
        if self._regex is not None:
            return bool(self._regex.search(topic))
        return self._all and (self._hidden or not is_hidden(topic))


def _absolute(topic: str) -> str:
    return topic if topic.startswith("/") else "/" + topic
