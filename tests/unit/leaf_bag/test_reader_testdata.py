"""Bags written by rosbag2 itself (metadata versions 4, 7, 8, split files) and bad inputs."""

from __future__ import annotations

import shutil

import pytest
import yaml
from mcap.reader import make_reader

from leaf_bag import BagError, BagReader
from leaf_bag import metadata as md

BAGS = ["talker", "wbag", "cdr_test", "bag_with_topics_and_service_events"]


def _independent_count(paths) -> dict[str, int]:
    counts: dict[str, int] = {}
    for p in paths:
        with open(p, "rb") as fh:
            for _, channel, _ in make_reader(fh).iter_messages(log_time_order=False):
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


@pytest.mark.parametrize("name", BAGS)
def test_rosbag2_bags_read_with_true_counts(testdata, name):
    bag = testdata / name
    reader = BagReader(bag)
    raw = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert reader.metadata.version == raw["version"]
    expected = _independent_count(reader.files)
    got = {t.name: t.message_count for t in reader.metadata.topics if t.message_count}
    assert got == expected
    assert reader.metadata.message_count == raw["message_count"] == sum(expected.values())
    times = [m.log_time_ns for m in reader.messages()]
    assert len(times) == sum(expected.values()) and times == sorted(times)
    for t in reader.metadata.topics:  # QoS strings with integer enums became v9 dicts
        for p in t.offered_qos_profiles:
            assert p["reliability"] in ("reliable", "best_effort")


def test_bare_mcap_file(testdata):
    reader = BagReader(testdata / "talker" / "talker.mcap")
    assert reader.metadata.message_count == 20
    assert {t.name for t in reader.metadata.topics} == {"/topic", "/rosout", "/parameter_events"}


def test_directory_without_metadata_says_reindex(testdata, tmp_path):
    with pytest.raises(BagError, match="no metadata.yaml.*ros2 bag reindex"):
        BagReader(testdata / "multiple_files")


def test_bad_inputs_name_file_and_problem(tmp_path, testdata):
    with pytest.raises(BagError, match=r"nothere.*no such"):
        BagReader(tmp_path / "nothere")
    (tmp_path / "empty.mcap").write_bytes(b"")
    with pytest.raises(BagError, match=r"empty\.mcap: file is empty"):
        BagReader(tmp_path / "empty.mcap")
    (tmp_path / "text.mcap").write_text("hello, not a bag")
    with pytest.raises(BagError, match=r"text\.mcap: not an MCAP file"):
        BagReader(tmp_path / "text.mcap")
    bad = tmp_path / "badmeta"
    bad.mkdir()
    (bad / "metadata.yaml").write_text("just: [a, list")
    with pytest.raises(BagError, match=r"badmeta/metadata\.yaml: not valid YAML"):
        BagReader(bad)
    (bad / "metadata.yaml").write_text("other_key: 1\n")
    with pytest.raises(BagError, match="no 'rosbag2_bagfile_information' key"):
        BagReader(bad)
    missing = tmp_path / "missing"
    shutil.copytree(testdata / "talker", missing)
    (missing / "talker.mcap").unlink()
    with pytest.raises(BagError, match=r"talker\.mcap: no such file"):
        BagReader(missing)
    half = tmp_path / "half.mcap"
    data = (testdata / "talker" / "talker.mcap").read_bytes()
    half.write_bytes(data[:3000])  # inside its only chunk (bytes 45..3010, one zstd block)
    reader = BagReader(half)  # readable up to the cut, and it says so
    assert len(reader.problems) == 1 and "half.mcap: truncated" in reader.problems[0]
    assert reader.metadata.message_count == 0  # a cut zstd block yields nothing
    half.write_bytes(data[:4000])  # the chunk complete, the summary cut
    assert BagReader(half).metadata.message_count == 20


def test_metadata_v9_round_trip(testdata):
    meta = md.load(testdata / "cdr_test" / "metadata.yaml")
    again = md.BagMetadata.from_yaml(meta.to_yaml(), "round trip")
    assert again.to_dict() == meta.to_dict()
    text = meta.to_yaml()
    assert text.startswith("rosbag2_bagfile_information:\n  version: 9\n")
    assert "\n  custom_data: ~\n" in text and '\n  compression_format: ""\n' in text
