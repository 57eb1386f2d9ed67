"""Topics of a bag to CSV (one column per field) for analysis outside ROS.

Messages are decoded with ``mcap_ros2``'s decoder from the schema stored in the bag, so any bag
with ``ros2msg`` schemas exports, whether or not its types are installed. Arrays are
``flatten``-ed (``values[0]``, ``values[1]``, ... columns), ``expand``-ed (one row per array
element, scalars repeated: a SampleBlock becomes one row per sample) or kept as ``json``.
Columns are the union over all messages (a first pass collects them), in first-seen order.
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Iterator
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from leaf_bag.errors import BagError
from leaf_bag.reader import BagReader
from leaf_common.atomic import atomic_open, output_dir

ARRAY_MODES = ("flatten", "expand", "json")


def _is_message(value: Any) -> bool:
    return hasattr(value, "__slots__") and not isinstance(value, str | bytes)


def _plain(value: Any) -> Any:
    if _is_message(value):
        return {k: _plain(getattr(value, k)) for k in value.__slots__}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, bytes | bytearray):
        return list(value)
    return value


def flatten(value: Any, prefix: str = "", arrays: str = "flatten") -> dict[str, Any]:
    """{column: scalar} of one decoded message (arrays as ``name[i]`` or one JSON cell)."""
    out: dict[str, Any] = {}

    def walk(v: Any, name: str) -> None:
        if _is_message(v):
            for key in v.__slots__:
                walk(getattr(v, key), f"{name}.{key}" if name else key)
        elif isinstance(v, list | tuple | bytes | bytearray):
            if arrays == "json":
                out[name] = json.dumps(_plain(v))
            else:
                for i, item in enumerate(v):
                    walk(item, f"{name}[{i}]")
        else:
            out[name] = v

    walk(value, prefix)
    return out


def expand(value: Any) -> list[dict[str, Any]]:
    """Rows of one message: the top-level arrays indexed together, scalars repeated.

    Nested arrays inside an array element are flattened; arrays of different lengths leave
    empty cells where the shorter ones end.
    """
    scalars: dict[str, Any] = {}
    arrays: dict[str, list] = {}
    for key in value.__slots__:
        v = getattr(value, key)
        if isinstance(v, list | tuple | bytes | bytearray):
            arrays[key] = list(v)
        else:
            scalars.update(flatten(v, key))
    if not arrays:
        return [scalars]
    rows = []
    for i in range(max(len(a) for a in arrays.values())):
        row = dict(scalars)
        row["index"] = i
        for key, items in arrays.items():
            if i < len(items):
                row.update(flatten(items[i], key))
        rows.append(row)
    return rows


def _csv_name(topic: str) -> str:
    return topic.strip("/").replace("/", "__") + ".csv"


def export_csv(
    bag_path: str | os.PathLike,
    topics: list[str],
    out_dir: str | os.PathLike,
    arrays: str = "flatten",
    progress: bool = True,
) -> list[Path]:
    """Write ``<out_dir>/<topic>.csv`` for each topic; returns the files written.

    BagError when a topic is absent, has no ``ros2msg`` schema, or a CSV file already exists.
    """
    if arrays not in ARRAY_MODES:
        raise BagError(f"arrays={arrays!r} is not one of {ARRAY_MODES}")
    reader = BagReader(bag_path)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise BagError(f"{out}: exists and is not a directory")
    selected = topics or [t.name for t in reader.metadata.topics if t.message_count]
    decoders = {}
    factory = DecoderFactory()
    for i, name in enumerate(selected, start=1):
        topic = reader.topics.get(name)
        if topic is None:
            raise BagError(f"{bag_path}: no topic {name!r} (topics: {sorted(reader.topics)})")
        if topic.schema_encoding != "ros2msg":
            raise BagError(
                f"{bag_path}: topic {name} has no ros2msg schema (encoding "
                f"{topic.schema_encoding!r}); cannot decode it"
            )
        schema = Schema(id=i, name=topic.type, encoding="ros2msg", data=topic.schema_text.encode())
        decoders[name] = factory.decoder_for(topic.serialization_format, schema)
        if decoders[name] is None:
            raise BagError(
                f"{bag_path}: topic {name}: no decoder for {topic.serialization_format!r}"
            )
        target = out / _csv_name(name)
        if target.exists():
            raise BagError(f"{target}: already exists (nothing is overwritten)")
    output_dir(out)
    total = sum(reader.topics[n].message_count for n in selected)
    bar = _progress(2 * total, progress)

    def rows() -> Iterator[tuple[str, dict[str, Any]]]:
        for m in reader.messages(selected):
            msg = decoders[m.topic](m.data)
            base = {"log_time_ns": m.log_time_ns, "publish_time_ns": m.publish_time_ns}
            parts = expand(msg) if arrays == "expand" else [flatten(msg, "", arrays)]
            for part in parts:
                yield m.topic, {**base, **part}
            bar.update(1)

    columns: dict[str, dict[str, None]] = {n: {} for n in selected}
    for topic, row in rows():
        columns[topic].update(dict.fromkeys(row))
    writers = {}
    # Each CSV under a temporary name until all are complete: an interrupted export leaves
    # no file that looks complete.
    with ExitStack() as files:
        try:
            for name in selected:
                fh = files.enter_context(atomic_open(out / _csv_name(name), "x", newline=""))
                writers[name] = csv.DictWriter(
                    fh, fieldnames=list(columns[name]) or ["log_time_ns", "publish_time_ns"]
                )
                writers[name].writeheader()
            for topic, row in rows():
                writers[topic].writerow(row)
        finally:
            bar.close()
    return [out / _csv_name(n) for n in selected]


def _progress(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, unit="msg", desc="export", disable=not enabled)
