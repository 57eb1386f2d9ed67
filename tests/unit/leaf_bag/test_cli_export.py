"""CLI option handling without ROS, and CSV export against known values."""

from __future__ import annotations

import csv

import pytest

from leaf_bag import BagWriter, TopicInfo
from leaf_bag.cli import main
from leaf_bag.errors import BagError
from leaf_bag.export import export_csv
from leaf_bag.options import TopicFilter


@pytest.mark.parametrize(
    "args,message",
    [
        (["record", "-o", "x"], "give one of -a/--all"),
        (["record", "-a", "--compression-mode", "file"], "--compression-mode file"),
        (["record", "-a", "-b", "100"], "below the MCAP minimum"),
        (["record", "-a", "--custom-data", "novalue"], "expected KEY=VALUE"),
        (["play", "bag", "-r", "0"], "--rate 0.0: must be > 0"),
        (["play", "bag", "--remap", "a:b"], "expected OLD:=NEW"),
    ],
)
def test_bad_options_fail_before_ros(args, message, capsys):
    assert main(args) == 1
    assert message in capsys.readouterr().err


def test_record_refuses_existing_output(tmp_path, capsys):
    (tmp_path / "wind_test_01").mkdir()
    assert main(["record", "-a", "-o", str(tmp_path / "wind_test_01")]) == 1
    assert "wind_test_01: output bag directory already exists" in capsys.readouterr().err


def test_play_missing_bag(tmp_path, capsys):
    assert main(["play", str(tmp_path / "nope")]) == 1
    assert "nope: no such bag" in capsys.readouterr().err


def test_topic_filter_rules():
    f = TopicFilter(all_topics=True, exclude_topics=["/rosout"], exclude_regex="debug")
    assert f("/wind") and not f("/rosout") and not f("/tracking/debug_image")
    assert not f("/_hidden/x")
    g = TopicFilter(all_topics=False, topics=["wind"], regex="^/model/")
    assert g("/wind") and g("/model/state") and not g("/camera/image_raw")
    with pytest.raises(BagError, match="regex"):
        TopicFilter(regex="(")


def test_export_flatten_expand_json(tmp_path, typestore):
    js = typestore.types["sensor_msgs/msg/JointState"]
    header = typestore.types["std_msgs/msg/Header"]
    time_cls = typestore.types["builtin_interfaces/msg/Time"]
    import numpy as np

    with BagWriter(tmp_path / "b") as bag:
        bag.add_topic(TopicInfo("/model/joint_states", "sensor_msgs/msg/JointState"))
        for i in range(3):
            msg = js(
                header=header(stamp=time_cls(sec=i, nanosec=5), frame_id=""),
                name=["natural_leaf", "artificial_leaf"],
                position=np.array([0.1 * i, -0.2 * i]),
                velocity=np.array([1.0, 2.0]),
                effort=np.array([], dtype=np.float64),
            )
            bag.write(
                "/model/joint_states",
                bytes(typestore.serialize_cdr(msg, "sensor_msgs/msg/JointState")),
                10 + i,
            )
    (flat,) = export_csv(tmp_path / "b", ["/model/joint_states"], tmp_path / "f", progress=False)
    rows = list(csv.DictReader(open(flat)))
    assert len(rows) == 3 and rows[2]["position[1]"] == repr(-0.4)
    assert rows[2]["name[0]"] == "natural_leaf" and rows[1]["header.stamp.sec"] == "1"
    assert rows[0]["log_time_ns"] == "10"
    (exp,) = export_csv(
        tmp_path / "b", ["/model/joint_states"], tmp_path / "e", "expand", progress=False
    )
    rows = list(csv.DictReader(open(exp)))
    assert len(rows) == 6 and [r["name"] for r in rows[:2]] == ["natural_leaf", "artificial_leaf"]
    assert rows[5]["position"] == repr(-0.4) and rows[5]["index"] == "1"
    (js_file,) = export_csv(
        tmp_path / "b", ["/model/joint_states"], tmp_path / "j", "json", progress=False
    )
    assert list(csv.DictReader(open(js_file)))[1]["velocity"] == "[1.0, 2.0]"
    with pytest.raises(BagError, match="already exists"):
        export_csv(tmp_path / "b", ["/model/joint_states"], tmp_path / "f", progress=False)
    with pytest.raises(BagError, match="no topic '/nope'"):
        export_csv(tmp_path / "b", ["/nope"], tmp_path / "n", progress=False)


def test_bag_export_command(tmp_path, string_cdr, capsys):
    from leaf_bag.export_cli import main as export_main

    with BagWriter(tmp_path / "b") as bag:
        bag.add_topic(TopicInfo("/chatter", "std_msgs/msg/String"))
        bag.write("/chatter", string_cdr("hello, wind"), 7)
    assert export_main([str(tmp_path / "b"), "-o", str(tmp_path / "out"), "--no-progress"]) == 0
    assert capsys.readouterr().out.strip().endswith("chatter.csv")
    rows = list(csv.DictReader(open(tmp_path / "out" / "chatter.csv")))
    assert rows == [{"log_time_ns": "7", "publish_time_ns": "7", "data": "hello, wind"}]
    assert export_main([str(tmp_path / "b"), "-o", str(tmp_path / "out"), "--no-progress"]) == 1
    assert "chatter.csv: already exists" in capsys.readouterr().err


def test_export_is_atomic_and_an_unwritable_output_is_one_line(
    tmp_path, string_cdr, capsys, monkeypatch
):
    from leaf_bag import export
    from leaf_bag.export_cli import main as export_main

    with BagWriter(tmp_path / "b") as bag:
        bag.add_topic(TopicInfo("/chatter", "std_msgs/msg/String"))
        for i in range(3):
            bag.write("/chatter", string_cdr(f"m{i}"), 7 + i)
    assert export_main([str(tmp_path / "b"), "-o", "/proc/forbidden", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(
        "bag_export: error: cannot create output folder /proc/forbidden"
    ), err
    # interrupted while writing rows: no CSV is left that looks complete
    calls = []
    real = export.flatten

    def failing(msg, prefix, arrays):
        calls.append(1)
        if len(calls) > 4:  # in the writing pass (the first pass collects the columns)
            raise KeyboardInterrupt
        return real(msg, prefix, arrays)

    monkeypatch.setattr(export, "flatten", failing)
    with pytest.raises(KeyboardInterrupt):
        export_csv(tmp_path / "b", ["/chatter"], tmp_path / "cut", progress=False)
    assert sorted(p.name for p in (tmp_path / "cut").iterdir()) == []
