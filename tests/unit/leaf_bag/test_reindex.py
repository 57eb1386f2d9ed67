"""Reindex: a bag whose recorder died (truncated last file, stale metadata) becomes complete."""

from __future__ import annotations

import shutil

import pytest
from mcap.reader import make_reader

from leaf_bag import BagError, BagReader, BagWriter, TopicInfo
from leaf_bag import metadata as md
from leaf_bag.cli import main
from leaf_bag.reindex import reindex


def _killed_bag(path, string_cdr, compression="none", n=300, flushed=200):
    """A bag as a SIGKILL leaves it: `flushed` messages flushed, the rest in an open chunk."""
    bag = BagWriter(path, compression=compression, chunk_size=64 * 1024, flush_interval_s=1000.0)
    bag.add_topic(TopicInfo("/c", "std_msgs/msg/String"))
    for i in range(n):
        bag.write("/c", string_cdr(f"m{i}"), 1_000 + i)
        if i + 1 == flushed:
            bag.flush()
            flushed_size = bag._fh.tell()
    bag._mcap.flush()  # the unflushed tail reaches the file as one more chunk ...
    bag._fh.flush()
    return bag, path / f"{path.name}_0.mcap", flushed_size


@pytest.mark.parametrize("compression", ["none", "zstd"])
def test_truncated_last_file_repaired(tmp_path, string_cdr, compression):
    bag, f, flushed_size = _killed_bag(tmp_path / "k", string_cdr, compression)
    data = f.read_bytes()
    cut = (flushed_size + len(data)) // 2  # ... and is cut in the middle of that chunk
    f.write_bytes(data[:cut])
    bag._fh.close()
    report = reindex(tmp_path / "k")
    (rep,) = report.files
    assert rep.repaired and rep.bytes_dropped > 0
    with open(f, "rb") as fh:  # complete and indexed now
        reader = make_reader(fh)
        assert reader.get_summary() is not None
        got = [m.data for _, _, m in reader.iter_messages()]
    # every flushed message is kept; from the cut chunk an uncompressed prefix is salvaged
    assert got[:200] == [string_cdr(f"m{i}") for i in range(200)]
    assert got == [string_cdr(f"m{i}") for i in range(len(got))]
    if compression == "none":
        assert rep.salvaged_from_partial_chunk == len(got) - 200 > 20
    assert (tmp_path / "k" / "k_0.mcap.damaged").read_bytes() == data[:cut]
    assert (tmp_path / "k" / "metadata.yaml.bak").exists()
    meta = md.load(tmp_path / "k" / "metadata.yaml")
    assert meta.message_count == len(got) and meta.topics[0].message_count == len(got)
    assert rep.last_log_time_ns == 1_000 + len(got) - 1


def test_multiple_files_without_metadata(testdata, tmp_path, capsys):
    bag = tmp_path / "multiple_files"
    shutil.copytree(testdata / "multiple_files", bag)
    assert main(["reindex", str(bag)]) == 0
    assert "multiple_files_2.mcap: complete" in capsys.readouterr().out
    meta = md.load(bag / "metadata.yaml")
    assert meta.relative_file_paths == [f"multiple_files_{i}.mcap" for i in range(3)]
    independent = 0
    for p in meta.relative_file_paths:
        with open(bag / p, "rb") as fh:
            independent += sum(1 for _ in make_reader(fh).iter_messages())
    assert meta.message_count == independent == 3177
    assert len(list(BagReader(bag).messages())) == independent


def test_reindex_bad_input(tmp_path, capsys):
    with pytest.raises(BagError, match="not a directory"):
        reindex(tmp_path / "none")
    (tmp_path / "empty").mkdir()
    assert main(["reindex", str(tmp_path / "empty")]) == 1
    assert "no storage files named <name>_<N>.mcap" in capsys.readouterr().err
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "junk_0.mcap").write_text("not mcap")
    with pytest.raises(BagError, match=r"junk_0\.mcap: not an MCAP file"):
        reindex(tmp_path / "junk")


def test_complete_bag_untouched(tmp_path, string_cdr):
    with BagWriter(tmp_path / "ok") as bag:
        bag.add_topic(TopicInfo("/c", "std_msgs/msg/String"))
        bag.write("/c", string_cdr("a"), 1)
    before = (tmp_path / "ok" / "ok_0.mcap").read_bytes()
    report = reindex(tmp_path / "ok")
    assert not report.files[0].repaired and report.files[0].messages_kept == 1
    assert (tmp_path / "ok" / "ok_0.mcap").read_bytes() == before
