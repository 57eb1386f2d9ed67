"""--ros-args splitting/validation and the node command lines launch builds."""

import pytest

from leafwind_ros2.errors import CliError
from leafwind_ros2.ros_args import build_ros_args, split_ros_args


def test_split_keeps_user_args_and_collects_ros_args(tmp_path):
    params = tmp_path / "p.yaml"
    params.write_text("/**:\n  ros__parameters: {a: 1}\n")
    argv = [
        "--count",
        "3",
        "--ros-args",
        "-p",
        "rate_hz:=2.0",
        "-r",
        "/a:=/b",
        "--params-file",
        str(params),
        "--log-level",
        "debug",
        "--",
        "tail",
        "--ros-args",
        "--param",
        "x:=[1, 2]",
    ]
    out = split_ros_args(argv)
    assert out.user_args == ["--count", "3", "tail"]
    assert out.params == [("rate_hz", "2.0"), ("x", "[1, 2]")]
    assert out.remaps == [("/a", "/b")]
    assert out.params_files == [str(params)]
    assert out.other == ["--log-level", "debug"]


def test_value_with_colon_equals_keeps_rhs():
    assert split_ros_args(["--ros-args", "-p", "s:=a:=b"]).params == [("s", "a:=b")]


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--ros-args", "-p", "rate_hz=2"], "expected name:=value"),
        (["--ros-args", "-r", "/a"], "expected from:=to"),
        (["--ros-args", "-p"], "needs a value"),
        (["--ros-args", "--bogus"], "Unknown --ros-args option '--bogus'"),
        (["--ros-args", "--params-file", "/nonexistent/p.yaml"], "does not exist"),
    ],
)
def test_bad_ros_args_are_named(argv, fragment):
    with pytest.raises(CliError, match=fragment.replace("(", r"\(").replace("[", r"\[")):
        split_ros_args(argv)


def test_build_ros_args_orders_name_ns_files_params_remaps():
    cmd = build_ros_args(
        params=[("rate_hz", "2.0")],
        remaps=[("/a", "/b")],
        params_files=["/f.yaml"],
        node_name="hb",
        namespace="rig",
    )
    assert cmd == [
        "--ros-args",
        "-r",
        "__node:=hb",
        "-r",
        "__ns:=/rig",
        "--params-file",
        "/f.yaml",
        "-p",
        "rate_hz:=2.0",
        "-r",
        "/a:=/b",
    ]
    assert build_ros_args() == []
    # What launch builds is accepted by the validator (round trip).
    back = split_ros_args(cmd, check_files=False)
    assert back.params == [("rate_hz", "2.0")]
    assert back.remaps == [("__node", "hb"), ("__ns", "/rig"), ("/a", "/b")]
