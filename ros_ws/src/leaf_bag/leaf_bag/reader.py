"""BagReader: a rosbag2 bag directory or a bare ``.mcap`` (ours, rosbag2's, rosbags', mcap's).

metadata.yaml (any version) gives the file list, QoS and custom data; message counts, start and
duration are taken from the files themselves, as rosbag2's reader does, so a bag whose recorder
was killed reads with true figures. Damaged files are read up to the damage (see ``scan``) and
the damage is listed in ``problems``.
"""

from __future__ import annotations

import heapq
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from mcap.reader import SeekingReader

from leaf_bag import metadata as md
from leaf_bag import qos, scan
from leaf_bag.errors import BagError
from leaf_bag.metadata import BagMetadata, FileInfo, TopicInfo


@dataclass(frozen=True)
class BagMessage:
    topic: str
    data: bytes  # serialized (CDR) bytes as recorded
    log_time_ns: int  # reception time
    publish_time_ns: int  # source time


@dataclass
class _File:
    path: Path
    complete: bool
    scanned: scan.FileScan | None  # only for damaged files
    channels: dict[int, object]
    schemas: dict[int, object]
    counts: dict[int, int]
    start_ns: int
    end_ns: int
    metadata_records: list


def _open_file(path: Path) -> _File:
    if scan.is_complete(path):  # (raises BagError for a missing, empty or non-MCAP file)
        with open(path, "rb") as fh:
            reader = SeekingReader(fh)
            summary = reader.get_summary()
            stats = summary.statistics
            counts = dict(stats.channel_message_counts) if stats else {}
            if stats is None:  # a file without statistics: count from the chunk indexes
                counts = {}
                for _, channel, _ in reader.iter_messages(log_time_order=False):
                    counts[channel.id] = counts.get(channel.id, 0) + 1
            start = stats.message_start_time if stats and stats.message_count else 0
            end = stats.message_end_time if stats and stats.message_count else 0
            metas = list(reader.iter_metadata())
        return _File(
            path,
            True,
            None,
            dict(summary.channels),
            dict(summary.schemas),
            counts,
            start,
            end,
            metas,
        )
    result = scan.scan(path)
    counts: dict[int, int] = {}
    for m in result.messages:
        counts[m.channel_id] = counts.get(m.channel_id, 0) + 1
    times = [m.log_time for m in result.messages]
    return _File(
        path,
        False,
        result,
        result.channels,
        result.schemas,
        counts,
        min(times, default=0),
        max(times, default=0),
        result.metadata,
    )


class BagReader:
    """Open ``path`` (bag directory or ``.mcap`` file); BagError if it is not a readable bag."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.problems: list[str] = []
        yaml_meta: BagMetadata | None = None
        if self.path.is_dir():
            meta_file = self.path / md.METADATA_FILE
            if not meta_file.exists():
                found = sorted(p.name for p in self.path.glob("*.mcap"))
                raise BagError(
                    f"{self.path}: no metadata.yaml in this bag directory (MCAP "
                    f"files: {found or 'none'}); rebuild it with "
                    f"`ros2 bag reindex {self.path}`"
                )
            yaml_meta = md.load(meta_file)
            if yaml_meta.storage_identifier not in ("mcap", ""):
                raise BagError(
                    f"{meta_file}: storage_identifier "
                    f"{yaml_meta.storage_identifier!r} is not supported (mcap only)"
                )
            if yaml_meta.compression_mode.upper() in ("FILE", "MESSAGE"):
                raise BagError(
                    f"{meta_file}: compression_mode "
                    f"{yaml_meta.compression_mode!r} is not supported; decompress "
                    "the files first"
                )
            names = yaml_meta.relative_file_paths or [f.path for f in yaml_meta.files]
            if not names:
                raise BagError(f"{meta_file}: lists no files (relative_file_paths is empty)")
            paths = [self.path / n for n in names]
        elif self.path.exists() or self.path.suffix == ".mcap":
            paths = [self.path]
        else:
            raise BagError(f"{self.path}: no such bag directory or .mcap file")
        self._files = [_open_file(p) for p in paths]
        for f in self._files:
            if not f.complete:
                s = f.scanned
                where = self.path if self.path.is_dir() else f"<a directory holding {f.path.name}>"
                self.problems.append(
                    f"{f.path}: truncated or without index ({s.problem or 'no footer'}); read "
                    f"{len(s.messages)} messages by scanning, {s.dropped_bytes} bytes "
                    f"unreadable; repair it with `ros2 bag reindex {where}` (other readers "
                    "need the index)"
                )
        self.metadata = self._build_metadata(yaml_meta)
        self.topics: dict[str, TopicInfo] = {t.name: t for t in self.metadata.topics}

    def _build_metadata(self, yaml_meta: BagMetadata | None) -> BagMetadata:
        meta = yaml_meta or self._in_file_metadata() or BagMetadata(version=0)
        by_name = {t.name: t for t in meta.topics}
        for t in by_name.values():
            t.message_count = 0
        ordered: list[TopicInfo] = list(meta.topics)
        files: list[FileInfo] = []
        for f in self._files:
            info = FileInfo(
                path=os.path.relpath(f.path, self.path) if self.path.is_dir() else f.path.name
            )
            for cid, channel in f.channels.items():
                topic = by_name.get(channel.topic)
                schema = f.schemas.get(channel.schema_id)
                if topic is None:
                    topic = TopicInfo(
                        name=channel.topic,
                        type=schema.name if schema else "",
                        serialization_format=channel.message_encoding,
                        offered_qos_profiles=qos.parse_profiles(
                            channel.metadata.get("offered_qos_profiles"),
                            f"{f.path}: channel {channel.topic} offered_qos_profiles",
                        ),
                        type_description_hash=channel.metadata.get("topic_type_hash", ""),
                    )
                    by_name[channel.topic] = topic
                    ordered.append(topic)
                if schema is not None and not topic.schema_text:
                    topic.schema_encoding = schema.encoding
                    topic.schema_text = schema.data.decode("utf-8", "replace")
                topic.message_count += f.counts.get(cid, 0)
                info.message_count += f.counts.get(cid, 0)
            if info.message_count:
                info.starting_time_ns, info.duration_ns = f.start_ns, f.end_ns - f.start_ns
            files.append(info)
        meta.topics = ordered
        meta.files = files
        meta.relative_file_paths = [f.path for f in files]
        meta.message_count = sum(f.message_count for f in files)
        with_msgs = [f for f in files if f.message_count]
        if with_msgs:
            meta.starting_time_ns = min(f.starting_time_ns for f in with_msgs)
            end = max(f.starting_time_ns + f.duration_ns for f in with_msgs)
            meta.duration_ns = end - meta.starting_time_ns
        else:
            meta.starting_time_ns, meta.duration_ns = md.NO_START, 0
        return meta

    def _in_file_metadata(self) -> BagMetadata | None:
        for f in self._files:
            for rec in reversed(f.metadata_records):
                if rec.name == "rosbag2" and "serialized_metadata" in rec.metadata:
                    try:
                        return BagMetadata.from_yaml(
                            rec.metadata["serialized_metadata"],
                            f"{f.path}: rosbag2 metadata record",
                        )
                    except BagError as exc:
                        self.problems.append(str(exc))
        return None

    @property
    def files(self) -> list[Path]:
        return [f.path for f in self._files]

    @property
    def size_bytes(self) -> int:
        """Bag size as rosbag2 reports it (the directory's files, metadata.yaml included)."""
        if self.path.is_dir():
            return sum(p.stat().st_size for p in self.path.iterdir() if p.is_file())
        return self.path.stat().st_size

    def messages(
        self,
        topics: Iterable[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[BagMessage]:
        """Messages in log-time order over all files; ``end_ns`` is exclusive."""
        wanted = set(topics) if topics is not None else None
        streams = [self._file_messages(f, wanted, start_ns, end_ns) for f in self._files]
        if len(streams) == 1:
            yield from streams[0]
            return
        yield from heapq.merge(*streams, key=lambda m: m.log_time_ns)

    def _file_messages(
        self, f: _File, wanted: set[str] | None, start_ns: int | None, end_ns: int | None
    ) -> Iterator[BagMessage]:
        if f.complete:
            with open(f.path, "rb") as fh:
                reader = SeekingReader(fh)
                topics = None if wanted is None else sorted(wanted)
                for _, channel, m in reader.iter_messages(
                    topics=topics, start_time=start_ns, end_time=end_ns
                ):
                    yield BagMessage(channel.topic, m.data, m.log_time, m.publish_time)
            return
        # A damaged file is read in file order; sort so that playback stays in time order.
        records = sorted(enumerate(f.scanned.messages), key=lambda im: (im[1].log_time, im[0]))
        for _, m in records:
            topic = f.channels[m.channel_id].topic
            if wanted is not None and topic not in wanted:
                continue
            if start_ns is not None and m.log_time < start_ns:
                continue
            if end_ns is not None and m.log_time >= end_ns:
                continue
            yield BagMessage(topic, m.data, m.log_time, m.publish_time)
