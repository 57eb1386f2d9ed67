"""Filling messages from YAML for `topic pub` / `service call`: every value checked.

The generated classes of the wheels store anything unless ROS_PYTHON_CHECK_FIELDS=1, so a
wrong value used to be published as garbage (`{data: abc}` -> 1.5e-323) or abort the process.
The refusals follow rosidl_runtime_py's set_message_fields where it refuses (its conversions
`float(value)`, `int(value)`, a mapping for a nested message), with its message prefix
`Failed to populate field: ` and exit code 1.
"""

import array

import numpy as np
import pytest
import yaml
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import ParameterValue
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Byte, Float32, Float64, Header, String, UInt8
from visualization_msgs.msg import MarkerArray

from leaf_interfaces.srv import SetWind
from leafwind_ros2.errors import CliError
from leafwind_ros2.msg_types import set_fields, type_name_of
from leafwind_ros2.topic_pub import build_message
from leafwind_ros2.verb_service import build_request


def fill(cls, text, **kw):
    msg = cls()
    setters = set_fields(msg, yaml.safe_load(text), **kw)
    return msg, setters


def refusal(cls, text) -> str:
    with pytest.raises(CliError) as info:
        fill(cls, text)
    assert info.value.exit_code == 1 and not info.value.prefix
    message = str(info.value)
    assert message.startswith("Failed to populate field: ")
    assert "\n" not in message
    return message


def test_the_two_values_of_the_issue_are_refused():
    # `{data: abc}` on Float64 used to publish 1.5e-323; `{speed_mps: fast}` aborted (134).
    assert refusal(Float64, "{data: abc}") == (
        "Failed to populate field: could not convert string to float: 'abc' "
        "(field 'data' is float64, got 'abc')"
    )
    with pytest.raises(CliError) as info:
        build_request(SetWind, "{speed_mps: fast}")
    assert str(info.value).startswith(
        "Failed to populate field: could not convert string to float: 'fast' "
        "(field 'speed_mps' is float64"
    )


def test_lossless_conversions_the_real_tool_makes_are_kept():
    assert fill(Float64, "{data: 1}")[0].data == 1.0  # int for a float
    assert type(fill(Float64, "{data: 1}")[0].data) is float
    assert fill(Float64, "{data: '2.5'}")[0].data == 2.5  # float('2.5')
    assert np.isnan(fill(Float64, "{data: .nan}")[0].data)  # the README's SetWind call
    assert fill(UInt8, "{data: '7'}")[0].data == 7  # int('7')
    assert fill(UInt8, "{data: 7.0}")[0].data == 7  # integral float
    assert fill(String, "{data: 5}")[0].data == "5"  # str(5)
    assert fill(Byte, "{data: 255}")[0].data == b"\xff"


@pytest.mark.parametrize(
    ("cls", "text", "reason"),
    [
        (UInt8, "{data: 300}", "out of range: uint8 holds 0 .. 255"),
        (UInt8, "{data: -1}", "out of range: uint8 holds 0 .. 255"),
        (UInt8, "{data: 1.5}", "expected an integer (a fraction would be cut off)"),
        (UInt8, "{data: fast}", "invalid literal for int() with base 10: 'fast'"),
        (UInt8, "{data: true}", "expected an integer"),
        (Float32, "{data: 1.0e+39}", "out of range: float32 holds at most"),
        (Float64, "{data: [1, 2]}", "expected a number"),
        (Float64, "{data: true}", "expected a number"),
        (String, "{data: [a]}", "expected a string"),
        (String, "{data: null}", "expected a string"),
        (Byte, "{data: 256}", "expected one byte"),
    ],
)
def test_wrong_scalars_are_refused_with_the_field_and_value(cls, text, reason):
    message = refusal(cls, text)
    assert reason in message
    assert "(field 'data' is " in message


def test_bool_field_refuses_text_that_bool_would_turn_true():
    # rosidl_runtime_py would store bool('false') == True; a wrong value is refused instead.
    from std_msgs.msg import Bool

    assert "expected true or false" in refusal(Bool, "{data: 'false'}")
    assert fill(Bool, "{data: false}")[0].data is False


def test_nested_paths_and_unknown_fields_are_named():
    assert refusal(Header, "{stamp: {sec: x}}") == (
        "Failed to populate field: invalid literal for int() with base 10: 'x' "
        "(field 'stamp.sec' is int32, got 'x')"
    )
    message = refusal(Header, "{stmp: 1}")
    assert message.startswith("Failed to populate field: 'Header' object has no attribute 'stmp'")
    assert "the fields of std_msgs/msg/Header are: stamp, frame_id" in message
    assert "must be a YAML mapping, not int" in refusal(Header, "{stamp: 5}")
    assert "field 'markers[1].scale.x' is float64, got 'big'" in refusal(
        MarkerArray, "{markers: [{id: 1}, {scale: {x: big}}]}"
    )


def test_arrays_keep_the_container_and_check_length_and_elements():
    info, _ = fill(CameraInfo, "{k: [1, 0, 0, 0, 1, 0, 0, 0, 1], d: [0.1, 2]}")
    assert isinstance(info.k, np.ndarray) and info.k.dtype == np.float64
    assert list(info.k) == [1, 0, 0, 0, 1, 0, 0, 0, 1]
    assert isinstance(info.d, array.array) and info.d.typecode == "d"
    assert "expected exactly 9 elements, got 2" in refusal(CameraInfo, "{k: [1, 2]}")
    assert "field 'd[1]' is float64" in refusal(CameraInfo, "{d: [1, x]}")
    assert "expected a YAML list" in refusal(CameraInfo, "{d: 1.0}")
    img, _ = fill(Image, "{data: [0, 255]}")
    assert list(img.data) == [0, 255]
    assert "field 'data[0]' is uint8" in refusal(Image, "{data: [256]}")
    js, _ = fill(JointState, "{name: [a, b]}")
    assert js.name == ["a", "b"]
    assert "field 'name[0]' is string" in refusal(JointState, "{name: [[x]]}")
    pv, _ = fill(ParameterValue, "{byte_array_value: [1, 2]}")
    assert pv.byte_array_value == [b"\x01", b"\x02"]


def test_now_and_auto_are_stamped_by_the_returned_setters_only_for_pub():
    msg, setters = fill(JointState, "{header: auto}", expand_stamps=True)
    assert len(setters) == 1
    setters[0](Time(sec=7, nanosec=8))
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 8)
    msg, setters = fill(Header, "{stamp: now, frame_id: f}", expand_stamps=True)
    setters[0](Time(sec=3))
    assert (msg.stamp.sec, msg.frame_id) == (3, "f")
    # service call does not expand them (neither does ros2service): 'now' is not a mapping
    assert "must be a YAML mapping" in refusal(Header, "{stamp: now}")


def test_pub_values_must_be_a_mapping_and_valid_yaml():
    with pytest.raises(CliError, match="must be a YAML mapping"):
        build_message(Float64, "[1, 2]")
    with pytest.raises(CliError, match="not valid YAML"):
        build_message(Float64, "{data: [1")
    msg, _ = build_message(Float64, "{data: 2}")
    assert msg.data == 2.0


def test_type_names_are_spelled_as_in_msg_files():
    names = [type_name_of(t) for t in CameraInfo.SLOT_TYPES]
    assert names == [
        "std_msgs/msg/Header",
        "uint32",
        "uint32",
        "string",
        "float64[]",
        "float64[9]",
        "float64[9]",
        "float64[12]",
        "uint32",
        "uint32",
        "sensor_msgs/msg/RegionOfInterest",
    ]
