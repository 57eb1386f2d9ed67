"""rosbag2's BagMetadata: metadata.yaml (versions 1..9 read, 9 written) and the in-file record.

Field order and names follow rosbag2_storage/yaml.hpp (Jazzy). ``custom_data`` maps strings to
strings. Reading is lenient about versions (older bags lack fields) and strict about types:
a metadata.yaml that is not a map, or lacks ``rosbag2_bagfile_information``, is a BagError.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from leaf_bag import qos, yamlout
from leaf_bag.errors import BagError

VERSION = 9
TOP_KEY = "rosbag2_bagfile_information"
METADATA_FILE = "metadata.yaml"
NO_START = 2**63 - 1  # rosbag2's starting_time of a bag without messages (time_point::max)


@dataclass
class TopicInfo:
    """One topic of a bag: what rosbag2 calls TopicMetadata, plus the schema and the count."""

    name: str
    type: str
    serialization_format: str = "cdr"
    offered_qos_profiles: list[dict[str, Any]] = field(default_factory=list)
    type_description_hash: str = ""
    message_count: int = 0
    schema_encoding: str = ""  # "ros2msg", "ros2idl", ... ("" when unknown)
    schema_text: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "topic_metadata": {
                "name": self.name,
                "type": self.type,
                "serialization_format": self.serialization_format,
                "offered_qos_profiles": [
                    {k: p[k] for k in qos.KEYS} for p in self.offered_qos_profiles
                ],
                "type_description_hash": self.type_description_hash,
            },
            "message_count": self.message_count,
        }


@dataclass
class FileInfo:
    path: str
    starting_time_ns: int = NO_START
    duration_ns: int = 0
    message_count: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "path": self.path,
            "starting_time": {"nanoseconds_since_epoch": self.starting_time_ns},
            "duration": {"nanoseconds": self.duration_ns},
            "message_count": self.message_count,
        }


@dataclass
class BagMetadata:
    version: int = VERSION
    storage_identifier: str = "mcap"
    duration_ns: int = 0
    starting_time_ns: int = NO_START
    message_count: int = 0
    topics: list[TopicInfo] = field(default_factory=list)
    compression_format: str = ""
    compression_mode: str = ""
    relative_file_paths: list[str] = field(default_factory=list)
    files: list[FileInfo] = field(default_factory=list)
    custom_data: dict[str, str] = field(default_factory=dict)
    ros_distro: str = ""

    @property
    def end_time_ns(self) -> int:
        return self.starting_time_ns + self.duration_ns

    def to_dict(self) -> dict[str, Any]:
        """The map under ``rosbag2_bagfile_information`` (version 9 layout)."""
        return {
            "version": VERSION,
            "storage_identifier": self.storage_identifier,
            "duration": {"nanoseconds": self.duration_ns},
            "starting_time": {"nanoseconds_since_epoch": self.starting_time_ns},
            "message_count": self.message_count,
            "topics_with_message_count": [t.to_dict() for t in self.topics],
            "compression_format": self.compression_format,
            "compression_mode": self.compression_mode,
            "relative_file_paths": list(self.relative_file_paths),
            "files": [f.to_dict() for f in self.files],
            "custom_data": dict(self.custom_data) or None,
            "ros_distro": self.ros_distro,
        }

    def to_yaml(self, top_key: bool = True) -> str:
        """metadata.yaml text (``top_key``) or the in-file record's ``serialized_metadata``."""
        body = self.to_dict()
        return yamlout.dump({TOP_KEY: body} if top_key else body)

    @classmethod
    def from_dict(cls, data: Any, where: str) -> BagMetadata:
        if not isinstance(data, dict):
            raise BagError(f"{where}: bag metadata must be a map, got {type(data).__name__}")
        try:
            topics = []
            for i, entry in enumerate(data.get("topics_with_message_count") or []):
                tm = entry["topic_metadata"]
                topics.append(
                    TopicInfo(
                        name=tm["name"],
                        type=tm["type"],
                        serialization_format=tm.get("serialization_format", "cdr"),
                        offered_qos_profiles=qos.parse_profiles(
                            tm.get("offered_qos_profiles"),
                            f"{where}: topic #{i} {tm['name']} offered_qos_profiles",
                        ),
                        type_description_hash=tm.get("type_description_hash") or "",
                        message_count=int(entry.get("message_count", 0)),
                    )
                )
            files = [
                FileInfo(
                    path=f["path"],
                    starting_time_ns=int(f["starting_time"]["nanoseconds_since_epoch"]),
                    duration_ns=int(f["duration"]["nanoseconds"]),
                    message_count=int(f.get("message_count", 0)),
                )
                for f in data.get("files") or []
            ]
            custom = data.get("custom_data") or {}
            return cls(
                version=int(data.get("version", 1)),
                storage_identifier=str(data.get("storage_identifier", "")),
                duration_ns=int(data.get("duration", {}).get("nanoseconds", 0)),
                starting_time_ns=int(
                    data.get("starting_time", {}).get("nanoseconds_since_epoch", NO_START)
                ),
                message_count=int(data.get("message_count", 0)),
                topics=topics,
                compression_format=str(data.get("compression_format") or ""),
                compression_mode=str(data.get("compression_mode") or ""),
                relative_file_paths=[str(p) for p in data.get("relative_file_paths") or []],
                files=files,
                custom_data={str(k): str(v) for k, v in custom.items()},
                ros_distro=str(data.get("ros_distro") or ""),
            )
        except (KeyError, TypeError, AttributeError, ValueError) as exc:
            if isinstance(exc, BagError):
                raise
            raise BagError(
                f"{where}: malformed bag metadata ({type(exc).__name__}: {exc})"
            ) from None

    @classmethod
    def from_yaml(cls, text: str, where: str) -> BagMetadata:
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise BagError(f"{where}: not valid YAML ({exc})") from None
        if isinstance(data, dict) and TOP_KEY in data:
            data = data[TOP_KEY]
        return cls.from_dict(data, where)


def load(path: Path) -> BagMetadata:
    """Read ``path`` (a metadata.yaml); BagError naming the file if it is absent or malformed."""
    path = Path(path)
    if not path.is_file():
        raise BagError(f"{path}: no such metadata file")
    text = path.read_text(encoding="utf-8")
    if not text.strip():
        raise BagError(f"{path}: metadata file is empty")
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise BagError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(data, dict) or TOP_KEY not in data:
        raise BagError(f"{path}: no '{TOP_KEY}' key; not a rosbag2 metadata file")
    return BagMetadata.from_dict(data[TOP_KEY], str(path))


def save(meta: BagMetadata, directory: Path, fsync: bool = True) -> Path:
    """Write ``directory/metadata.yaml`` atomically (a kill mid-write leaves the old file)."""
    target = Path(directory) / METADATA_FILE
    tmp = target.with_name(f".{METADATA_FILE}.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(meta.to_yaml() + "\n")
        fh.flush()
        if fsync:
            os.fsync(fh.fileno())
    os.replace(tmp, target)
    return target
