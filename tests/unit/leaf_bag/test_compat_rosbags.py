"""Both directions with independent libraries: rosbags (AnyReader, rosbag2 Writer) and
mcap + mcap_ros2 (reader with decoder, plain mcap writer)."""

from __future__ import annotations

from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from leaf_bag import BagReader, BagWriter, TopicInfo, msgdef


def _wind_type(typestore):
    from rosbags.typesys import get_types_from_msg

    text = (msgdef._definition_file("leaf_interfaces/msg/WindSpeed")).read_text()
    typestore.register(get_types_from_msg(text, "leaf_interfaces/msg/WindSpeed"))
    return typestore.types["leaf_interfaces/msg/WindSpeed"]


def _our_bag(tmp_path: Path, typestore):
    wind = _wind_type(typestore)
    header = typestore.types["std_msgs/msg/Header"]
    stamp = typestore.types["builtin_interfaces/msg/Time"]
    string = typestore.types["std_msgs/msg/String"]
    with BagWriter(tmp_path / "ours") as bag:
        bag.add_topic(TopicInfo("/wind", "leaf_interfaces/msg/WindSpeed"))
        bag.add_topic(TopicInfo("/chatter", "std_msgs/msg/String"))
        for i in range(20):
            w = wind(
                header=header(stamp=stamp(sec=i, nanosec=0), frame_id="fan"),
                speed_mps=2.5 + i,
                direction_rad=0.1 * i,
            )
            bag.write("/wind", bytes(typestore.serialize_cdr(w, w.__msgtype__)), 1000 + i)
            s = string(data=f"hello {i}")
            bag.write("/chatter", bytes(typestore.serialize_cdr(s, s.__msgtype__)), 1000 + i)
    return tmp_path / "ours"


def test_rosbags_anyreader_reads_our_bag(tmp_path, typestore):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    bag = _our_bag(tmp_path, typestore)
    fresh = get_typestore(Stores.ROS2_JAZZY)  # types come from the bag's own schemas
    with AnyReader([bag], default_typestore=fresh) as reader:
        speeds, texts = [], []
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/wind":
                speeds.append((msg.speed_mps, msg.header.frame_id))
            else:
                texts.append(msg.data)
    assert speeds == [(2.5 + i, "fan") for i in range(20)]
    assert texts == [f"hello {i}" for i in range(20)]


def test_mcap_ros2_decodes_our_bag(tmp_path, typestore):
    bag = _our_bag(tmp_path, typestore)
    with open(bag / "ours_0.mcap", "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        got = [(c.topic, m) for _, c, _, m in reader.iter_decoded_messages()]
    winds = [m.direction_rad for t, m in got if t == "/wind"]
    assert winds == [0.1 * i for i in range(20)]
    assert [m.data for t, m in got if t == "/chatter"][-1] == "hello 19"


def test_we_read_a_rosbags_written_bag(tmp_path, typestore):
    from rosbags.rosbag2 import StoragePlugin, Writer

    wind = _wind_type(typestore)
    header = typestore.types["std_msgs/msg/Header"]
    stamp = typestore.types["builtin_interfaces/msg/Time"]
    text = msgdef._definition_file("leaf_interfaces/msg/WindSpeed").read_text()
    with Writer(tmp_path / "rb", version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection("/wind", "leaf_interfaces/msg/WindSpeed", typestore=typestore)
        for i in range(5):
            m = wind(
                header=header(stamp=stamp(sec=i, nanosec=0), frame_id=""),
                speed_mps=float(i),
                direction_rad=0.0,
            )
            w.write(conn, 10_000 + i * 1000, bytes(typestore.serialize_cdr(m, m.__msgtype__)))
    del text
    reader = BagReader(tmp_path / "rb")
    assert reader.metadata.message_count == 5 and not reader.problems
    assert [m.log_time_ns for m in reader.messages()] == [10_000 + i * 1000 for i in range(5)]
    assert reader.topics["/wind"].schema_encoding == "ros2msg"


def test_we_read_a_plain_mcap_file(tmp_path, string_cdr):
    from mcap.writer import Writer

    path = tmp_path / "plain.mcap"
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data\n")
        cid = w.register_channel("/chatter", "cdr", sid)  # no QoS metadata at all
        for i in range(4):
            w.add_message(cid, 5 + i, string_cdr(str(i)), 5 + i)
        w.finish()
    reader = BagReader(path)
    assert [m.data for m in reader.messages()] == [string_cdr(str(i)) for i in range(4)]
    assert reader.topics["/chatter"].offered_qos_profiles == []
