"""``ros2 bag reindex``: rebuild metadata.yaml and complete, indexed MCAP files after a crash.

Unlike rosbag2's reindexer (metadata only, rosbag2#2003), damaged files are rewritten: every
complete message is kept (including those of a chunk cut short), a new summary and index are
written, and the damaged original is kept beside it as ``<name>.mcap.damaged``. An existing
metadata.yaml is kept as ``metadata.yaml.bak``. Nothing is deleted or overwritten.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from mcap.writer import Writer as McapWriter

from leaf_bag import metadata as md
from leaf_bag import scan
from leaf_bag.errors import BagError
from leaf_bag.reader import BagReader
from leaf_bag.writer import COMPRESSIONS, LIBRARY

_STORAGE_FILE = re.compile(r"^(.+)_(\d+)\.mcap$")  # rosbag2 reindexer's `.+_(\d+)\.` pattern


@dataclass
class FileReport:
    name: str
    repaired: bool
    messages_kept: int
    bytes_dropped: int = 0
    salvaged_from_partial_chunk: int = 0
    last_log_time_ns: int = 0
    problem: str = ""


@dataclass
class ReindexReport:
    directory: Path
    files: list[FileReport] = field(default_factory=list)
    backups: list[Path] = field(default_factory=list)

    def text(self) -> str:
        lines = [f"Reindexed {self.directory}:"]
        for f in self.files:
            if f.repaired:
                lines.append(
                    f"  {f.name}: repaired, kept {f.messages_kept} messages "
                    f"({f.salvaged_from_partial_chunk} from a cut chunk), dropped "
                    f"{f.bytes_dropped} unreadable bytes after log time "
                    f"{f.last_log_time_ns} ns; {f.problem}"
                )
            else:
                lines.append(f"  {f.name}: complete, {f.messages_kept} messages")
        for b in self.backups:
            lines.append(f"  kept original as {b.name}")
        return "\n".join(lines)


def _free_name(path: Path) -> Path:
    if not path.exists():
        return path
    for i in range(1, 1000):
        candidate = path.with_name(f"{path.name}.{i}")
        if not candidate.exists():
            return candidate
    raise BagError(f"{path}: too many backups already exist")


def storage_files(directory: Path) -> list[Path]:
    found = []
    for p in directory.iterdir():
        m = _STORAGE_FILE.match(p.name)
        if m and p.is_file():
            found.append((int(m.group(2)), p.name, p))
    return [p for _, _, p in sorted(found)]


def repair_file(path: Path, result: scan.FileScan, backup: Path) -> None:
    """Write the readable content of ``path`` as a complete MCAP, keep the original as backup."""
    tmp = path.with_name(f".{path.name}.reindex")
    compression = COMPRESSIONS.get(result.chunk_compression or "none", COMPRESSIONS["none"])
    with open(tmp, "wb") as fh:
        writer = McapWriter(fh, compression=compression)
        header = result.header
        writer.start(
            profile=header.profile if header else "ros2",
            library=header.library if header else LIBRARY,
        )
        schema_ids = {
            sid: writer.register_schema(s.name, s.encoding, s.data)
            for sid, s in result.schemas.items()
        }
        channel_ids = {
            cid: writer.register_channel(
                c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), c.metadata
            )
            for cid, c in result.channels.items()
        }
        for m in result.messages:
            writer.add_message(
                channel_ids[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence
            )
        for rec in result.metadata:
            writer.add_metadata(rec.name, rec.metadata)
        for a in result.attachments:
            writer.add_attachment(a.log_time, a.create_time, a.name, a.media_type, a.data)
        writer.finish()
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(path, backup)  # rename only: the original bytes stay on disk
    os.replace(tmp, path)


def reindex(directory: str | os.PathLike) -> ReindexReport:
    """Repair the bag directory in place; returns what was kept and dropped."""
    directory = Path(directory)
    if not directory.is_dir():
        raise BagError(f"{directory}: not a directory (reindex takes a bag directory)")
    files = storage_files(directory)
    if not files:
        raise BagError(f"{directory}: no storage files named <name>_<N>.mcap to reindex")
    report = ReindexReport(directory)
    for path in files:
        if scan.is_complete(path):
            report.files.append(FileReport(path.name, False, -1))
            continue
        result = scan.scan(path)
        backup = _free_name(path.with_name(path.name + ".damaged"))
        repair_file(path, result, backup)
        report.backups.append(backup)
        report.files.append(
            FileReport(
                path.name,
                True,
                len(result.messages),
                result.dropped_bytes,
                result.salvaged_from_partial_chunk,
                max((m.log_time for m in result.messages), default=0),
                result.problem or "no footer",
            )
        )
    old_meta = None
    meta_file = directory / md.METADATA_FILE
    if meta_file.exists():
        try:
            old_meta = md.load(meta_file)
        except BagError:
            old_meta = None  # unreadable: rebuilt from the files alone, original kept below
        backup = _free_name(directory / (md.METADATA_FILE + ".bak"))
        os.replace(meta_file, backup)
        report.backups.append(backup)
    # Write a provisional file list so BagReader reads exactly these files.
    provisional = md.BagMetadata(relative_file_paths=[p.name for p in files])
    if old_meta is not None:
        provisional.custom_data, provisional.ros_distro = old_meta.custom_data, old_meta.ros_distro
        provisional.topics = old_meta.topics
        provisional.compression_format = old_meta.compression_format
    md.save(provisional, directory)
    reader = BagReader(directory)
    meta = reader.metadata
    if old_meta is None:
        in_file = reader._in_file_metadata()
        if in_file is not None:
            meta.custom_data, meta.ros_distro = in_file.custom_data, in_file.ros_distro
    meta.version = md.VERSION
    meta.compression_mode = ""
    md.save(meta, directory)
    for rep, f in zip(report.files, meta.files):
        if not rep.repaired:
            rep.messages_kept = f.message_count
    return report
