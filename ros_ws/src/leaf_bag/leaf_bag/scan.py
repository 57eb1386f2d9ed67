"""Tolerant reading of one MCAP file: complete files through their index, damaged ones linearly.

The ``mcap`` library reads complete files well but raises on a file that ends mid-record (a
recorder killed with SIGKILL, a power cut). ``scan()`` walks the records with the library's
``StreamReader`` and stops cleanly at the first incomplete record; the messages of a chunk that
was cut in the middle are salvaged from its readable prefix (the library has no partial-chunk
reader, hence the few lines of chunk parsing here).
"""

from __future__ import annotations

import io
import struct
from dataclasses import dataclass, field
from pathlib import Path

import lz4.frame
import zstandard
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import SeekingReader
from mcap.records import Attachment, Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from leaf_bag.errors import BagError

MAGIC = b"\x89MCAP0\r\n"
_CHUNK_OPCODE = 0x06


class _Strict:
    """A stream whose short reads raise: the library accepts a short read as the record's data."""

    def __init__(self, stream: io.IOBase) -> None:
        self._stream = stream

    def read(self, size: int = -1) -> bytes:
        data = self._stream.read(size)
        if size is not None and size > 0 and len(data) < size:
            raise EndOfFile()
        return data

    def tell(self) -> int:
        return self._stream.tell()


@dataclass
class FileScan:
    """What could be read from one MCAP file."""

    path: Path
    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    metadata: list[Metadata] = field(default_factory=list)
    attachments: list[Attachment] = field(default_factory=list)
    chunk_compression: str = ""
    complete: bool = False  # footer and closing magic present
    good_bytes: int = 0  # offset just past the last complete top-level record
    size: int = 0
    salvaged_from_partial_chunk: int = 0
    problem: str = ""  # why reading stopped early ("" if complete)

    @property
    def dropped_bytes(self) -> int:
        return self.size - self.good_bytes


def check_magic(path: Path) -> int:
    """Size of ``path`` after checking that it exists, is not empty and starts as MCAP."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such file")
    if path.is_dir():
        raise BagError(f"{path}: is a directory, expected an .mcap file")
    size = path.stat().st_size
    if size == 0:
        raise BagError(f"{path}: file is empty (0 bytes)")
    with open(path, "rb") as fh:
        head = fh.read(len(MAGIC))
    if head != MAGIC:
        raise BagError(f"{path}: not an MCAP file (starts with {head[:8]!r}, expected {MAGIC!r})")
    return size


def is_complete(path: Path) -> bool:
    """True when the file ends with the MCAP magic and its summary can be read."""
    size = check_magic(path)
    if size < 2 * len(MAGIC) + 29:
        return False
    with open(path, "rb") as fh:
        fh.seek(-len(MAGIC), io.SEEK_END)
        if fh.read() != MAGIC:
            return False
        fh.seek(0)
        try:
            return SeekingReader(fh).get_summary() is not None
        except (McapError, struct.error, ValueError, KeyError):
            return False


def scan(path: Path) -> FileScan:
    """Read every complete record of ``path`` in file order (chunks opened)."""
    path = Path(path)
    result = FileScan(path=path, size=check_magic(path))
    with open(path, "rb") as fh:
        reader = StreamReader(_Strict(fh), emit_chunks=True, record_size_limit=result.size)
        records = reader.records
        while True:
            try:
                record = next(records)
            except StopIteration:
                result.complete = True
                result.good_bytes = result.size
                break
            except (McapError, struct.error, ValueError, EOFError, MemoryError) as exc:
                if result.good_bytes == result.size:
                    result.problem = (
                        "file ends after a complete record without summary and "
                        "footer (the writer did not close it)"
                    )
                else:
                    result.problem = (
                        f"file ends inside a record at byte {result.good_bytes} "
                        f"of {result.size} ({type(exc).__name__}: {exc})"
                    )
                break
            if isinstance(record, Chunk):
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except (
                    McapError,
                    ValueError,
                    struct.error,
                    zstandard.ZstdError,
                    RuntimeError,
                ) as exc:
                    result.problem = (
                        f"chunk at byte {result.good_bytes} is damaged "
                        f"({type(exc).__name__}: {exc})"
                    )
                    break
                result.chunk_compression = result.chunk_compression or record.compression
                for rec in inner:
                    _take(result, rec)
            else:
                _take(result, record)
            result.good_bytes = fh.tell()
            if isinstance(record, Footer):
                result.complete = True
                result.good_bytes = result.size  # the closing magic follows
                break
        if not result.complete:
            fh.seek(result.good_bytes)
            _salvage_partial_chunk(result, fh.read())
    return result


def _take(result: FileScan, rec: object) -> None:
    if isinstance(rec, Message):
        if rec.channel_id in result.channels:
            result.messages.append(rec)
    elif isinstance(rec, Channel):
        result.channels[rec.id] = rec
    elif isinstance(rec, Schema):
        result.schemas[rec.id] = rec
    elif isinstance(rec, Header):
        result.header = rec
    elif isinstance(rec, Metadata):
        result.metadata.append(rec)
    elif isinstance(rec, Attachment):
        result.attachments.append(rec)


def _salvage_partial_chunk(result: FileScan, tail: bytes) -> None:
    """Messages from the readable prefix of a chunk cut short (the usual SIGKILL case)."""
    try:
        if len(tail) < 9 or tail[0] != _CHUNK_OPCODE:
            return
        pos = 9 + 8 + 8 + 8 + 4  # opcode, length, start/end time, uncompressed size, crc
        (name_len,) = struct.unpack_from("<I", tail, pos)
        compression = tail[pos + 4 : pos + 4 + name_len].decode()
        pos += 4 + name_len + 8  # records length
        data = tail[pos:]
        if compression == "zstd":
            data = zstandard.ZstdDecompressor().decompressobj().decompress(data)
        elif compression == "lz4":
            data = lz4.frame.LZ4FrameDecompressor().decompress(data)
        elif compression:
            return
    except (struct.error, UnicodeDecodeError, zstandard.ZstdError, RuntimeError):
        return
    before = len(result.messages)
    records = StreamReader(_Strict(io.BytesIO(data)), skip_magic=True).records
    while True:
        try:
            _take(result, next(records))
        except (StopIteration, McapError, struct.error, ValueError, EOFError):
            break
    result.salvaged_from_partial_chunk = len(result.messages) - before
