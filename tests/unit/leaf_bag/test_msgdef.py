"""Schema text: rosbag2's algorithm (oracle from rosbag2_cpp's own test) on installed types."""

from __future__ import annotations

import pytest

from leaf_bag import msgdef
from leaf_bag.errors import BagError


@pytest.fixture
def fake_share(tmp_path, monkeypatch):
    def write(pkg: str, name: str, text: str) -> None:
        d = tmp_path / "share" / pkg / "msg"
        d.mkdir(parents=True, exist_ok=True)
        (d / f"{name}.msg").write_text(text)

    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    msgdef._definition_file.cache_clear()
    yield write
    msgdef._definition_file.cache_clear()


def test_rosbag2_oracle(fake_share):
    # rosbag2_cpp/test/.../test_local_message_definition_source.cpp, "can_find_msg_deps"
    fake_share("rosbag2_test_msgdefs", "ComplexMsg", "rosbag2_test_msgdefs/BasicMsg b\n")
    fake_share("rosbag2_test_msgdefs", "BasicMsg", "float32 c\n")
    text = msgdef.message_definition("rosbag2_test_msgdefs/msg/ComplexMsg")
    assert text == (
        "rosbag2_test_msgdefs/BasicMsg b\n\n"
        + "=" * 80
        + "\nMSG: rosbag2_test_msgdefs/BasicMsg\nfloat32 c\n"
    )


def test_dependencies_sorted_once_depth_first_relative_names(fake_share):
    fake_share("p", "Root", "# comment Zed z\nZed z\nq/Alpha a[]\nAlpha b[3]\nuint8 X=1\n")
    fake_share("p", "Zed", "q/Alpha inner\n")
    fake_share("p", "Alpha", "int32 v\n")
    fake_share("q", "Alpha", "string s\n")
    text = msgdef.message_definition("p/msg/Root")
    parts = text.split("\n" + "=" * 80 + "\n")
    # std::set order: "p/Alpha" < "p/Zed" < "q/Alpha"; q/Alpha first met under p/Zed
    assert [p.splitlines()[0] for p in parts[1:]] == ["MSG: p/Alpha", "MSG: p/Zed", "MSG: q/Alpha"]
    assert parts[0] == "# comment Zed z\nZed z\nq/Alpha a[]\nAlpha b[3]\nuint8 X=1\n"


def test_unknown_type_names_type_and_directories(fake_share):
    with pytest.raises(BagError, match=r"nosuch_msgs/msg/Thing.*Thing\.msg"):
        msgdef.message_definition("nosuch_msgs/msg/Thing")
    with pytest.raises(BagError, match="not of the form"):
        msgdef.message_definition("Thing")


def test_installed_types_decode_with_mcap_ros2(typestore):
    """Image and our own HybridState: text built from share/, bytes decoded by mcap_ros2."""
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.typesys import get_types_from_msg

    text = msgdef.message_definition("sensor_msgs/msg/Image")
    assert text.startswith(open(msgdef._definition_file("sensor_msgs/msg/Image")).read())
    assert "MSG: std_msgs/Header" in text and "MSG: builtin_interfaces/Time" in text
    image = typestore.types["sensor_msgs/msg/Image"]
    header = typestore.types["std_msgs/msg/Header"]
    stamp = typestore.types["builtin_interfaces/msg/Time"](sec=3, nanosec=4)
    import numpy as np

    msg = image(
        header=header(stamp=stamp, frame_id="cam"),
        height=2,
        width=3,
        encoding="mono8",
        is_bigendian=0,
        step=3,
        data=np.arange(6, dtype=np.uint8),
    )
    raw = bytes(typestore.serialize_cdr(msg, "sensor_msgs/msg/Image"))
    dec = DecoderFactory().decoder_for(
        "cdr", Schema(id=1, name="sensor_msgs/msg/Image", encoding="ros2msg", data=text.encode())
    )
    out = dec(raw)
    assert (out.header.stamp.sec, out.header.frame_id, out.width, list(out.data)) == (
        3,
        "cam",
        3,
        [0, 1, 2, 3, 4, 5],
    )

    hybrid = msgdef.message_definition("leaf_interfaces/msg/HybridState")
    assert "MSG: leaf_interfaces/" in hybrid or "leaf_interfaces" not in hybrid
    # registering our text in an independent parser must succeed for every sub-message
    store = typestore
    types = {}
    for part in hybrid.split("\n" + "=" * 80 + "\n")[1:]:
        first, _, body = part.partition("\n")
        name = first.removeprefix("MSG: ")
        pkg, _, base = name.rpartition("/")
        types.update(get_types_from_msg(body, f"{pkg.split('/')[0]}/msg/{base}"))
    types.update(
        get_types_from_msg(
            hybrid.split("\n" + "=" * 80 + "\n")[0], "leaf_interfaces/msg/HybridState"
        )
    )
    store.register(types)
    assert "leaf_interfaces/msg/HybridState" in store.types
