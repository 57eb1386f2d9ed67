"""The message -> YAML printer against text written out by hand (ros2 topic echo's format)."""

import numpy as np
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import ByteMultiArray, String

from leaf_interfaces.msg import Heartbeat, Marker, SampleBlock, TrackedMarkers
from leafwind_ros2.msg_yaml import to_yaml
from leafwind_ros2.topic_echo import select_field


def test_nested_message_with_array_of_messages():
    msg = TrackedMarkers(frame_index=12, dropped_before=1)
    msg.header.stamp.sec = 5
    msg.header.stamp.nanosec = 250
    msg.header.frame_id = "cam0"
    msg.markers = [
        Marker(
            name="natural_tip",
            x_px=10.5,
            y_px=0.1,
            x_mm=float("nan"),
            y_mm=-1e-06,
            quality=0.25,
            valid=True,
        )
    ]
    assert to_yaml(msg) == (
        "header:\n"
        "  stamp:\n"
        "    sec: 5\n"
        "    nanosec: 250\n"
        "  frame_id: cam0\n"
        "frame_index: 12\n"
        "dropped_before: 1\n"
        "markers:\n"
        "- name: natural_tip\n"
        "  x_px: 10.5\n"
        "  y_px: 0.1\n"
        "  x_mm: .nan\n"
        "  y_mm: -1.0e-06\n"
        "  quality: 0.25\n"
        "  valid: true\n"
    )


def test_uint8_arrays_print_as_ints_and_strings_are_quoted_when_needed():
    img = Image(height=1, width=3, encoding="mono8", step=3, data=bytes([0, 7, 255]))
    assert to_yaml(img).endswith(
        "height: 1\nwidth: 3\nencoding: mono8\nis_bigendian: 0\nstep: 3\ndata:\n- 0\n- 7\n- 255\n"
    )
    assert to_yaml(String(data="yes")) == "data: 'yes'\n"  # would read back as a bool
    assert to_yaml(String(data="a: b")) == "data: 'a: b'\n"
    assert to_yaml(String(data="")) == "data: ''\n"
    # byte[] holds bytes objects: printed as characters, like rosidl_runtime_py does.
    assert to_yaml(ByteMultiArray(data=[b"A", b"\x01"])).endswith('data:\n- A\n- "\\x01"\n')


def test_float_sequences_fixed_arrays_and_empty_lists():
    js = JointState(
        name=["natural_leaf", "artificial_leaf"], position=[0.1, 1e17], velocity=[-2.0, 3.0]
    )
    assert to_yaml(js).endswith(
        "name:\n- natural_leaf\n- artificial_leaf\n"
        "position:\n- 0.1\n- 1.0e+17\n"
        "velocity:\n- -2.0\n- 3.0\n"
        "effort: []\n"
    )
    info = CameraInfo()
    info.k = np.arange(9, dtype=float)  # double[9]: a numpy array in rclpy
    text = to_yaml(info)
    assert "k:\n- 0.0\n- 1.0\n- 2.0\n- 3.0\n- 4.0\n- 5.0\n- 6.0\n- 7.0\n- 8.0\n" in text


def test_truncate_no_arr_no_str_and_flow_style():
    block = SampleBlock(source="6517B", values=[1.0, 2.0, 3.0], flags=[0, 1, 0])
    text = to_yaml(block, truncate_length=2)
    assert "source: 65...\n" in text  # strings are truncated too
    assert "values:\n- 1.0\n- 2.0\n- '...'\n" in text
    assert to_yaml(String(data="abcdef"), truncate_length=3) == "data: abc...\n"
    text = to_yaml(block, no_arr=True, no_str=True)
    assert "values: '<sequence type: double, length: 3>'\n" in text
    assert "flags: '<sequence type: uint8, length: 3>'\n" in text
    assert "source: '<string length: <5>>'\n" in text
    assert to_yaml(CameraInfo(), no_arr=True).count("'<array type: double[9]>'") == 2
    # --flow-style: sequences inline; mappings stay block, as ros2cli's representer makes them.
    flow = to_yaml(block, flow_style=True)
    assert "values: [1.0, 2.0, 3.0]\nflags: [0, 1, 0]\n" in flow
    assert flow.startswith("header:\n  stamp:\n    sec: 0\n")


def test_field_selection():
    hb = Heartbeat(node_name="/hb", count=4)
    hb.header.stamp.sec = 9
    assert to_yaml(select_field(hb, "header.stamp")) == "sec: 9\nnanosec: 0\n"
    assert to_yaml(select_field(hb, "count")) == "4\n"
    assert to_yaml(select_field(hb, "node_name")) == "/hb\n"
    import pytest

    from leafwind_ros2.errors import CliError

    with pytest.raises(
        CliError, match="header has no field 'stmp'; valid fields there: stamp, frame_id"
    ):
        select_field(hb, "header.stmp")
