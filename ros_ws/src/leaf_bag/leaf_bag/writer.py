"""BagWriter: a rosbag2 bag directory of MCAP files, safe against kills.

Layout as rosbag2 (Jazzy): ``<dir>/<basename(dir)>_<N>.mcap`` + ``metadata.yaml`` (v9), header
profile ``ros2``, ``ros2msg`` schemas, channel metadata ``offered_qos_profiles`` and
``topic_type_hash``, an in-file ``rosbag2`` metadata record at each file's open and close. Unlike
rosbag2, metadata.yaml is written at open, at every flush, at every split and at close, and chunks
are flushed (and fsynced) at least every ``flush_interval_s``, so a killed recorder loses at most
that much and its metadata.yaml counts what the files hold up to the last flush.
The MCAP container itself is written by the ``mcap`` library.
"""

from __future__ import annotations

import io
import os
import struct
import threading
import time
from pathlib import Path
from typing import Any

import mcap
from mcap.opcode import Opcode
from mcap.records import MessageIndex
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from leaf_bag import metadata as md
from leaf_bag import msgdef, qos
from leaf_bag.errors import BagError
from leaf_bag.metadata import BagMetadata, FileInfo, TopicInfo

LIBRARY = f"leaf_lab-0.1.0 mcap-python/{getattr(mcap, '__version__', '?')}"
COMPRESSIONS = {
    "none": CompressionType.NONE,
    "lz4": CompressionType.LZ4,
    "zstd": CompressionType.ZSTD,
}
MIN_SPLIT_SIZE = 1024  # rosbag2_storage_mcap's get_minimum_split_file_size
# Bytes a message adds to the file beyond its data: the record (opcode, length, channel id,
# sequence, log and publish time: 31) and its entry in the chunk's message index (16).
_MESSAGE_OVERHEAD = 31 + 16
_CHUNK_OVERHEAD = 80  # chunk record fields + one message index record header, roughly


class BagWriter:
    """Write a rosbag2 bag directory. Use as a context manager so that ``close()`` always runs.

    >>> with BagWriter("wind_test_01") as bag:
    ...     bag.add_topic(TopicInfo("/wind", "leaf_interfaces/msg/WindSpeed"))
    ...     bag.write("/wind", cdr_bytes, log_time_ns=t, publish_time_ns=t)
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        compression: str = "none",
        chunk_size: int = 768 * 1024,
        max_bag_size: int = 0,
        max_bag_duration_s: float = 0.0,
        flush_interval_s: float = 0.5,
        fsync: bool = True,
        custom_data: dict[str, str] | None = None,
        ros_distro: str | None = None,
    ) -> None:
        self.path = Path(path)
        if compression not in COMPRESSIONS:
            raise BagError(
                f"{self.path}: compression {compression!r} is not one of {sorted(COMPRESSIONS)}"
            )
        if max_bag_size and max_bag_size < MIN_SPLIT_SIZE:
            raise BagError(
                f"{self.path}: max_bag_size={max_bag_size} B is below the MCAP "
                f"minimum of {MIN_SPLIT_SIZE} B (0 disables splitting)"
            )
        if max_bag_duration_s < 0 or max_bag_size < 0:
            raise BagError(
                f"{self.path}: max_bag_size={max_bag_size} and max_bag_duration_s="
                f"{max_bag_duration_s} must be >= 0"
            )
        if chunk_size <= 0 or flush_interval_s <= 0:
            raise BagError(
                f"{self.path}: chunk_size={chunk_size} and flush_interval_s="
                f"{flush_interval_s} must be > 0"
            )
        if self.path.exists():
            raise BagError(
                f"{self.path}: output already exists; choose another name (nothing is overwritten)"
            )
        self._compression = compression
        self._chunk_size = chunk_size
        self._max_size = max_bag_size
        self._max_duration_ns = int(max_bag_duration_s * 1e9)
        self._splits = bool(max_bag_size or self._max_duration_ns)
        self._flush_interval = flush_interval_s
        self._fsync = fsync
        self._lock = threading.Lock()  # internal methods never take it again
        self._topics: dict[str, TopicInfo] = {}
        self._channel_ids: dict[str, int] = {}
        self._file: FileInfo | None = None
        self._fh: Any = None
        self._mcap: McapWriter | None = None
        self._closed = False
        self._syncer = _Syncer()
        self.meta = BagMetadata(
            storage_identifier="mcap",
            custom_data=dict(custom_data or {}),
            ros_distro=ros_distro if ros_distro is not None else os.environ.get("ROS_DISTRO", ""),
        )
        if compression != "none":
            # rosbag2 reports chunk compression through the storage preset, not these fields.
            self.meta.custom_data.setdefault("mcap_chunk_compression", compression)
        self.path.mkdir(parents=True)
        self._open_file()

    # -- public API -----------------------------------------------------------------------

    def add_topic(self, topic: TopicInfo) -> None:
        """Declare a topic (idempotent for an identical name and type).

        Fills ``schema_text`` from the installed ``.msg`` files when it is empty; a type whose
        definition cannot be found is still recorded, without a schema (readers that need one
        will say so), as rosbag2 does with encoding ``unknown``.
        """
        with self._lock:
            self._check_open()
            old = self._topics.get(topic.name)
            if old is not None:
                if old.type != topic.type:
                    raise BagError(
                        f"{self.path}: topic {topic.name} is already recorded as "
                        f"{old.type}, not {topic.type}"
                    )
                return
            if not topic.schema_text and not topic.schema_encoding:
                try:
                    topic.schema_text = msgdef.message_definition(topic.type)
                    topic.schema_encoding = msgdef.ENCODING
                except BagError:
                    topic.schema_encoding = ""
            topic.message_count = 0
            self._topics[topic.name] = topic
            self.meta.topics.append(topic)
            self._register(topic)

    @property
    def topics(self) -> dict[str, TopicInfo]:
        return dict(self._topics)

    def write(
        self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None
    ) -> None:
        """Append one serialized message; splits and flushes as configured."""
        # This runs for every recorded message: kept to plain attribute and dict accesses.
        with self._lock:
            info = self._topics.get(topic)
            if info is None or self._closed:
                self._check_open()
                raise BagError(
                    f"{self.path}: topic {topic!r} was not added before writing "
                    f"(known: {sorted(self._topics)})"
                )
            file = self._file
            if self._splits and file.message_count and self._should_split(log_time_ns, len(data)):
                self._split()
                file = self._file
            self._add(
                self._channel_ids[topic],
                log_time_ns,
                data,
                log_time_ns if publish_time_ns is None else publish_time_ns,
            )
            if self._max_size:
                # The file's size: what is written (tell, a syscall, so only when splitting by
                # size) plus an estimate of what the chunk being built will add.
                size = len(data) + _MESSAGE_OVERHEAD
                self._pending += size if self._pending else size + _CHUNK_OVERHEAD
                tell = self._fh.tell()
                if tell != self._file_bytes:  # the library wrote a chunk: nothing pending
                    self._file_bytes, self._pending = tell, 0
            info.message_count += 1
            # the time range is kept here and written into the metadata when it is saved
            if log_time_ns > self._tmax:
                self._tmax = log_time_ns
            if log_time_ns < self._tmin:
                self._tmin = log_time_ns
            file.message_count += 1
            self.meta.message_count += 1
            if time.monotonic() - self._last_flush >= self._flush_interval:
                self._flush()

    def flush_due(self) -> bool:
        """Whether the next ``flush_if_due`` would flush (no lock: a hint for the caller)."""
        return not self._closed and time.monotonic() - self._last_flush >= self._flush_interval

    def add_offered_profiles(self, topic: str, profiles: list[dict[str, Any]]) -> None:
        """Profiles of publishers that appeared after the topic was added (metadata.yaml and
        the channels of later files list them; the current file's channel cannot change)."""
        with self._lock:
            info = self._topics[topic]
            for p in profiles:
                p = qos.normalize(p)
                if p not in info.offered_qos_profiles:
                    info.offered_qos_profiles.append(p)

    def flush_if_due(self) -> bool:
        """Flush when the last flush is older than the interval (call from an idle timer)."""
        with self._lock:
            if self._closed or time.monotonic() - self._last_flush < self._flush_interval:
                return False
            self._flush()
            return True

    def flush(self) -> None:
        with self._lock:
            self._check_open()
            self._flush()

    def split(self) -> str:
        """Close the current file and continue in the next; returns the new file's name."""
        with self._lock:
            self._check_open()
            self._split()
            return self._file.path

    def set_custom_data(self, key: str, value: str) -> None:
        with self._lock:
            self.meta.custom_data[str(key)] = str(value)

    @property
    def current_file(self) -> Path:
        return self.path / self._file.path

    def close(self) -> BagMetadata:
        """Finish the last file and write the final metadata.yaml (idempotent)."""
        with self._lock:
            if self._closed:
                return self.meta
            self._finish_file()
            md.save(self.meta, self.path, self._fsync)
            self._syncer.stop()
            self._closed = True
            return self.meta

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- internals -------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(f"{self.path}: bag is closed")

    def _open_file(self) -> None:
        name = f"{self.path.name}_{len(self.meta.files)}.mcap"
        self._fh = open(self.path / name, "xb")
        self._mcap = McapWriter(
            self._fh, chunk_size=self._chunk_size, compression=COMPRESSIONS[self._compression]
        )
        self._mcap.start(profile="ros2", library=LIBRARY)
        self._add = _FastMessages.for_writer(self._mcap) or self._mcap.add_message
        self._file = FileInfo(path=name)
        self.meta.files.append(self._file)
        self.meta.relative_file_paths.append(name)
        self._channel_ids = {}
        self._schema_ids: dict[str, int] = {}
        for topic in self._topics.values():
            self._register(topic)  # rosbag2 re-creates every topic in each new file
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": self.meta.to_yaml(False)})
        self._last_flush = time.monotonic()
        self._pending = 0
        self._tmin, self._tmax = md.NO_START, -1
        self._flush()
        if self._fsync:
            md.save(self.meta, self.path, True)

    def _register(self, topic: TopicInfo) -> None:
        schema_id = 0
        if topic.schema_encoding:
            schema_id = self._schema_ids.get(topic.type, 0)
            if not schema_id:
                schema_id = self._mcap.register_schema(
                    topic.type, topic.schema_encoding, topic.schema_text.encode("utf-8")
                )
                self._schema_ids[topic.type] = schema_id
        self._channel_ids[topic.name] = self._mcap.register_channel(
            topic.name,
            topic.serialization_format,
            schema_id,
            {
                "offered_qos_profiles": qos.dump_profiles(topic.offered_qos_profiles),
                "topic_type_hash": topic.type_description_hash,
            },
        )

    def _should_split(self, log_time_ns: int, size: int) -> bool:
        if self._max_size and self._file_bytes + self._pending + size >= self._max_size:
            return True
        return bool(self._max_duration_ns and log_time_ns - self._tmin > self._max_duration_ns)

    def _resync(self) -> None:
        self._file_bytes, self._pending = self._fh.tell(), 0

    def _sync_times(self) -> None:
        """The current file's and the bag's time range from what was written."""
        f = self._file
        if f.message_count:
            f.starting_time_ns, f.duration_ns = self._tmin, self._tmax - self._tmin
        files = [x for x in self.meta.files if x.message_count]
        if files:
            start = min(x.starting_time_ns for x in files)
            end = max(x.starting_time_ns + x.duration_ns for x in files)
            self.meta.starting_time_ns, self.meta.duration_ns = start, end - start

    def _flush(self) -> None:
        self._sync_times()
        self._mcap.flush()
        if self._fsync:
            self._syncer.request(self._fh)
        # metadata.yaml with the counts and times of what is now in the files: after a kill
        # it tells the truth up to the last flush (rosbag2's reader trusts it). Replaced
        # atomically; not fsynced here (a kill keeps the page cache; see _Syncer).
        md.save(self.meta, self.path, fsync=False)
        self._last_flush = time.monotonic()
        self._resync()

    def _finish_file(self) -> None:
        if self._fsync:
            self._syncer.wait()
        self._mcap.flush()  # the last chunk first, so that the final record follows all data
        self._sync_times()
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": self.meta.to_yaml(False)})
        self._mcap.finish()
        self._fh.flush()
        if self._fsync:
            os.fsync(self._fh.fileno())
        self._fh.close()

    def _split(self) -> None:
        self._finish_file()
        md.save(self.meta, self.path, self._fsync)
        self._open_file()


_OP_MESSAGE = int(Opcode.MESSAGE)


class _FastIndex(MessageIndex):
    """A chunk's message index written in one pack (the library writes 2 fields per entry)."""

    def write(self, stream) -> None:
        records = self.records
        n = len(records)
        stream.write(
            struct.pack(
                f"<BQHI{2 * n}Q",
                Opcode.MESSAGE_INDEX,
                6 + 16 * n,
                self.channel_id,
                16 * n,
                *[v for record in records for v in record],
            )
        )


class _FastMessages:
    """``Writer.add_message`` of the pinned mcap library (1.6.0) in two buffer writes.

    The library builds each message record with ~10 small writes and two seeks (3-4 us per
    message, most of what recording a small message costs). This appends the same bytes to the
    same chunk and updates the same index and statistics, so the files are byte-identical
    (tested against ``add_message``); used only when the writer has the expected internals,
    else ``add_message`` is used.
    """

    _HEADER = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, times

    def __init__(self, writer: McapWriter) -> None:
        self._writer = writer
        self._stats = writer._Writer__statistics
        self._chunk = writer._Writer__chunk_builder
        self._buffer = self._chunk.record_writer._buffer
        self._finalize = writer._Writer__maybe_finalize_chunk
        self._chunk_size = writer._Writer__chunk_size
        self._pack = self._HEADER.pack

    @classmethod
    def for_writer(cls, writer: McapWriter):
        try:
            fast = cls(writer)
            if not (
                isinstance(fast._buffer, io.BytesIO)
                and hasattr(fast._chunk, "message_indices")
                and hasattr(fast._stats, "channel_message_counts")
            ):
                return None
        except AttributeError:
            return None
        return fast.add_message

    def add_message(
        self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0
    ) -> None:
        stats, chunk = self._stats, self._chunk
        if stats.message_count == 0:
            stats.message_start_time = log_time
        elif log_time < stats.message_start_time:
            stats.message_start_time = log_time
        if log_time > stats.message_end_time:
            stats.message_end_time = log_time
        stats.channel_message_counts[channel_id] += 1
        stats.message_count += 1
        if chunk.num_messages == 0:
            chunk.message_start_time = log_time
        elif log_time < chunk.message_start_time:
            chunk.message_start_time = log_time
        if log_time > chunk.message_end_time:
            chunk.message_end_time = log_time
        index = chunk.message_indices.get(channel_id)
        if not index:
            index = chunk.message_indices[channel_id] = _FastIndex(
                channel_id=channel_id, records=[]
            )
        buffer = self._buffer
        if buffer.closed:
            buffer = self._rebind()
        offset = buffer.tell()
        index.records.append((log_time, offset))
        chunk.num_messages += 1
        size = len(data)
        buffer.write(
            self._pack(_OP_MESSAGE, 22 + size, channel_id, sequence, log_time, publish_time)
        )
        buffer.write(data)
        if offset + 31 + size > self._chunk_size:
            self._finalize()

    def _rebind(self) -> io.BytesIO:
        # the library replaces the chunk's buffer each time it finishes a chunk
        self._buffer = self._chunk.record_writer._buffer
        return self._buffer


class _Syncer:
    """fsync in a thread: a flush must not stall the recording while the disk catches up.

    A SIGKILL loses nothing that was flushed (the page cache survives the process); fsync
    bounds what a power cut loses to about one flush interval plus the disk's own delay.
    """

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._pending: Any = None
        self._busy = False
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name="bag-fsync", daemon=True)
        self._thread.start()

    def request(self, fh: Any) -> None:
        with self._cond:
            self._pending = fh
            self._cond.notify_all()

    def wait(self) -> None:
        with self._cond:
            while self._pending is not None or self._busy:
                self._cond.wait(timeout=1.0)

    def stop(self) -> None:
        self.wait()
        with self._cond:
            self._stopped = True
            self._cond.notify_all()
        self._thread.join(timeout=5.0)

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._stopped:
                    self._cond.wait()
                if self._stopped:
                    return
                fh, self._pending, self._busy = self._pending, None, True
            try:
                os.fsync(fh.fileno())
            except (OSError, ValueError):
                pass  # the file was closed meanwhile; its close fsynced it
            with self._cond:
                self._busy = False
                self._cond.notify_all()
