"""``info`` text: rosbag2 Jazzy's layout (format_bag_metadata.cpp), exact bytes."""

from __future__ import annotations

import time

import pytest

from leaf_bag import BagWriter, TopicInfo
from leaf_bag.cli import main
from leaf_bag.info import format_size, info


@pytest.fixture
def utc(monkeypatch):
    monkeypatch.setenv("TZ", "UTC")
    time.tzset()
    yield
    monkeypatch.undo()
    time.tzset()


def test_sizes_like_rosbag2():
    assert [format_size(n) for n in (0, 1023, 1024, 45568, 3 * 1024**3)] == [
        "0 B",
        "1023 B",
        "1.0 KiB",
        "44.5 KiB",
        "3.0 GiB",
    ]


def test_exact_layout(tmp_path, string_cdr, utc, monkeypatch):
    monkeypatch.setenv("ROS_DISTRO", "jazzy")
    with BagWriter(tmp_path / "mybag", max_bag_size=2048) as bag:
        bag.add_topic(TopicInfo("/chatter", "std_msgs/msg/String"))
        bag.add_topic(TopicInfo("/my_chatter", "std_msgs/msg/String"))
        t0 = 1543456938_600000000
        for i in range(27):
            bag.write(
                "/chatter" if i % 3 == 0 else "/my_chatter",
                string_cdr("x" * 40),
                t0 + i * 8501000000 // 26,
            )
    files = sorted(p.name for p in (tmp_path / "mybag").glob("*.mcap"))
    size = sum(p.stat().st_size for p in (tmp_path / "mybag").iterdir())
    from leaf_bag.info import format_size as fs

    expected = "\n".join(
        [
            "",
            "Files:             " + files[0],
            *["                   " + f for f in files[1:]],
            f"Bag size:          {fs(size)}",
            "Storage id:        mcap",
            "ROS Distro:        jazzy",
            "Duration:          8.501000000s",
            "Start:             Nov 29 2018 02:02:18.600000000 (1543456938.600000000)",
            "End:               Nov 29 2018 02:02:27.101000000 (1543456947.101000000)",
            "Messages:          27",
            "Topic information: Topic: /chatter | Type: std_msgs/msg/String | Count: 9 | "
            "Serialization Format: cdr",
            "                   Topic: /my_chatter | Type: std_msgs/msg/String | Count: 18 | "
            "Serialization Format: cdr",
            "Service:           0",
            "Service information: ",
        ]
    )
    assert len(files) > 1
    assert info(str(tmp_path / "mybag")) == expected
    assert info(str(tmp_path / "mybag"), topic_names_only=True) == "/chatter\n/my_chatter"


def test_service_events_listed_as_services(testdata, capsys):
    assert main(["info", str(testdata / "bag_with_topics_and_service_events")]) == 0
    out = capsys.readouterr().out
    assert "Messages:          2\n" in out  # service events are not counted as messages
    assert "Service:           2\n" in out
    assert "Service information: Service: /test_service1 | Type: test_msgs/srv/BasicTypes" in out
    assert "ROS Distro:        unknown" in out


def test_info_errors_return_1(tmp_path, capsys):
    assert main(["info", str(tmp_path / "none")]) == 1
    assert "none: no such bag directory" in capsys.readouterr().err
