"""BagWriter -> files -> BagReader and the plain mcap reader (round trips through tmp_path)."""

from __future__ import annotations

import pytest
import yaml
from mcap.reader import make_reader

from leaf_bag import BagError, BagReader, BagWriter, TopicInfo
from leaf_bag import metadata as md

QOS = [
    {
        "history": "unknown",
        "depth": 0,
        "reliability": "reliable",
        "durability": "volatile",
        "deadline": {"sec": 9223372036, "nsec": 854775807},
        "lifespan": {"sec": 0, "nsec": 0},
        "liveliness": "automatic",
        "liveliness_lease_duration": {"sec": 0, "nsec": 0},
        "avoid_ros_namespace_conventions": False,
    }
]


def _write(path, string_cdr, n=100, **kw):
    with BagWriter(path, **kw) as bag:
        bag.add_topic(
            TopicInfo(
                "/chatter",
                "std_msgs/msg/String",
                offered_qos_profiles=QOS,
                type_description_hash="RIHS01_" + "ab" * 32,
            )
        )
        for i in range(n):
            bag.write(
                "/chatter",
                string_cdr(f"m{i}"),
                1_000_000_000 + i * 10_000_000,
                999_000_000 + i * 10_000_000,
            )
    return path


def test_layout_metadata_and_channel(tmp_path, string_cdr):
    bag = _write(tmp_path / "wind_test_01", string_cdr)
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "wind_test_01_0.mcap"]
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["message_count"] == 100
    assert info["starting_time"]["nanoseconds_since_epoch"] == 1_000_000_000
    assert info["duration"]["nanoseconds"] == 99 * 10_000_000
    topic = info["topics_with_message_count"][0]
    assert topic["message_count"] == 100
    assert topic["topic_metadata"]["offered_qos_profiles"] == QOS
    with open(bag / "wind_test_01_0.mcap", "rb") as fh:
        reader = make_reader(fh)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        (channel,) = summary.channels.values()
        assert channel.message_encoding == "cdr"
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"]) == QOS
        assert channel.metadata["topic_type_hash"] == "RIHS01_" + "ab" * 32
        (schema,) = summary.schemas.values()
        assert (schema.name, schema.encoding) == ("std_msgs/msg/String", "ros2msg")
        records = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        assert len(records) == 2  # at open and at close
        final = md.BagMetadata.from_yaml(records[-1].metadata["serialized_metadata"], "rec")
        assert final.message_count == 100
        msgs = list(reader.iter_messages())
        assert [m.publish_time - m.log_time for _, _, m in msgs] == [-1_000_000] * 100


def test_metadata_written_at_open(tmp_path, string_cdr):
    bag = BagWriter(tmp_path / "b")
    meta = md.load(tmp_path / "b" / "metadata.yaml")
    assert meta.relative_file_paths == ["b_0.mcap"] and meta.message_count == 0
    bag.close()


def test_split_by_size_files_open_alone_and_replay_in_order(tmp_path, string_cdr):
    bag = _write(
        tmp_path / "s", string_cdr, n=400, max_bag_size=4096, chunk_size=1024, fsync=False
    )  # layout, not durability, is tested here
    files = sorted(bag.glob("*.mcap"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))
    assert len(files) >= 3
    seen = []
    for f in files:
        with open(f, "rb") as fh:  # each file opens alone, fully indexed
            reader = make_reader(fh)
            # The split is decided on the data written so far (as rosbag2), not counting the
            # rosbag2 metadata records (one at open, one at close) and the summary.
            summary = reader.get_summary()
            fh.seek(-8 - 29 + 9, 2)
            summary_start = int.from_bytes(fh.read(8), "little")
            records = sum(m.length for m in summary.metadata_indexes)
            # tolerance 256 B: the writer estimates, rather than knows, the chunk and index
            # headers and the schema/channel records of a chunk not yet written
            assert summary_start - records <= 4096 + 256
            assert reader.get_summary() is not None
            seen += [m.data for _, _, m in reader.iter_messages()]
    assert seen == [string_cdr(f"m{i}") for i in range(400)]
    together = [m.data for m in BagReader(bag).messages()]
    assert together == seen
    meta = md.load(bag / "metadata.yaml")
    assert [f.path for f in meta.files] == [f.name for f in files]
    assert sum(f.message_count for f in meta.files) == 400


def test_split_by_duration_and_on_request(tmp_path, string_cdr):
    with BagWriter(tmp_path / "d", max_bag_duration_s=0.25) as bag:
        bag.add_topic(TopicInfo("/c", "std_msgs/msg/String"))
        for i in range(100):  # 10 ms apart: a new file every ~0.25 s of log time
            bag.write("/c", string_cdr(str(i)), i * 10_000_000)
        assert bag.split() == "d_4.mcap"
        assert md.load(tmp_path / "d" / "metadata.yaml").relative_file_paths[-1] == "d_4.mcap"
    meta = BagReader(tmp_path / "d").metadata
    assert [f.message_count for f in meta.files] == [26, 26, 26, 22, 0]


@pytest.mark.parametrize("compression", ["lz4", "zstd"])
def test_chunk_compression_round_trip(tmp_path, string_cdr, compression):
    bag = _write(tmp_path / compression, string_cdr, n=50, compression=compression)
    with open(bag / f"{compression}_0.mcap", "rb") as fh:
        idx = make_reader(fh).get_summary().chunk_indexes
        assert {c.compression for c in idx} == {compression}
    assert [m.data for m in BagReader(bag).messages()] == [string_cdr(f"m{i}") for i in range(50)]


def test_refuses_existing_output_and_bad_options(tmp_path, string_cdr):
    (tmp_path / "exists").mkdir()
    with pytest.raises(BagError, match="already exists"):
        BagWriter(tmp_path / "exists")
    with pytest.raises(BagError, match="minimum of 1024"):
        BagWriter(tmp_path / "x", max_bag_size=10)
    with pytest.raises(BagError, match="compression 'gzip'"):
        BagWriter(tmp_path / "y", compression="gzip")
    with BagWriter(tmp_path / "z") as bag:
        with pytest.raises(BagError, match="not added"):
            bag.write("/nope", b"", 0)
        bag.add_topic(TopicInfo("/a", "std_msgs/msg/String"))
        with pytest.raises(BagError, match="already recorded as std_msgs/msg/String"):
            bag.add_topic(TopicInfo("/a", "std_msgs/msg/Bool"))


def test_context_manager_closes_on_error(tmp_path, string_cdr):
    with pytest.raises(RuntimeError):
        with BagWriter(tmp_path / "e") as bag:
            bag.add_topic(TopicInfo("/c", "std_msgs/msg/String"))
            bag.write("/c", string_cdr("kept"), 5)
            raise RuntimeError("boom")
    assert [m.data for m in BagReader(tmp_path / "e").messages()] == [string_cdr("kept")]
    assert md.load(tmp_path / "e" / "metadata.yaml").message_count == 1


def test_unknown_type_recorded_without_schema(tmp_path):
    with BagWriter(tmp_path / "u") as bag:
        bag.add_topic(TopicInfo("/t", "nosuch_msgs/msg/Thing"))
        bag.write("/t", b"\x00\x01\x00\x00", 1)
    r = BagReader(tmp_path / "u")
    assert r.topics["/t"].type == "nosuch_msgs/msg/Thing" and r.topics["/t"].schema_text == ""
    assert [m.data for m in r.messages()] == [b"\x00\x01\x00\x00"]


def test_flush_makes_data_readable_without_close(tmp_path, string_cdr):
    bag = BagWriter(tmp_path / "f", flush_interval_s=1.0)
    bag.add_topic(TopicInfo("/c", "std_msgs/msg/String"))
    for i in range(10):
        bag.write("/c", string_cdr(str(i)), i)
    bag.flush()
    r = BagReader(tmp_path / "f")  # file is still open: no footer yet
    assert len(list(r.messages())) == 10 and r.problems
    bag.close()
    assert not BagReader(tmp_path / "f").problems


def test_fast_message_path_writes_the_library_bytes():
    """The writer's fast path for Writer.add_message gives byte-identical files (chunks,
    message indexes, statistics), across several chunks and channels, times out of order."""
    import io
    import random

    from mcap.writer import Writer as McapWriter

    from leaf_bag.writer import _FastMessages

    def build(fast: bool) -> bytes:
        buf = io.BytesIO()
        w = McapWriter(buf, chunk_size=2048)
        w.start(profile="ros2", library="x")
        sid = w.register_schema("s", "ros2msg", b"string data")
        ids = [w.register_channel(f"/t{i}", "cdr", sid, {}) for i in range(3)]
        add = _FastMessages.for_writer(w) if fast else w.add_message
        assert add is not None
        rng = random.Random(3)
        for i in range(500):
            t = 1_000_000 + i * 1000 + rng.randint(-5000, 5000)
            add(ids[i % 3], t, bytes(rng.randint(0, 300)), t - 7)
            if i == 250:
                w.flush()
        w.finish()
        return buf.getvalue()

    assert build(True) == build(False)
