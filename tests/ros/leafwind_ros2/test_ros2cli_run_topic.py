"""`ros2 run`, `ros2 topic echo/pub/info`, `ros2 node list`, `ros2 interface show`, end to end
through the installed shim, on a private ROS_DOMAIN_ID."""

import re

import pytest
from ros2cli_helpers import ros2, run, wait_for_output

pytestmark = pytest.mark.ros

PACKAGES = ("leaf_sim", "leaf_tracking", "leaf_electrometer", "leaf_lab")


def test_run_each_package_and_echo_once(start_process, ros_env):
    for pkg in PACKAGES:
        start_process([ros2(), "run", pkg, "heartbeat", "--ros-args", "-p", "rate_hz:=5.0"])
    for pkg in PACKAGES:
        res = run(
            [
                "topic",
                "echo",
                "--once",
                f"/{pkg}_heartbeat/heartbeat",
                "--spin-time",
                "30",
                "--timeout",
                "30",
            ],
            ros_env,
        )
        assert res.returncode == 0, res.stderr
        doc = res.stdout
        assert doc.endswith("---\n")
        assert f"node_name: /{pkg}_heartbeat\npackage: {pkg}\ncount: " in doc
        assert doc.startswith("header:\n  stamp:\n    sec: ")
    res = run(["node", "list", "--spin-time", "5"], ros_env)
    assert res.returncode == 0
    assert {f"/{pkg}_heartbeat" for pkg in PACKAGES} <= set(res.stdout.split())
    res = run(["topic", "info", "/leaf_sim_heartbeat/heartbeat"], ros_env)
    assert res.stdout == (
        "Type: leaf_interfaces/msg/Heartbeat\nPublisher count: 1\nSubscription count: 0\n"
    ), res.stderr


def test_param_and_service_verbs(start_process, ros_env):
    start_process([ros2(), "run", "leaf_sim", "heartbeat", "--ros-args", "-p", "rate_hz:=5.0"])
    res = run(["param", "get", "/leaf_sim_heartbeat", "rate_hz", "--timeout", "30"], ros_env)
    assert (res.returncode, res.stdout) == (0, "Double value is: 5.0\n"), res.stderr
    res = run(["param", "set", "/leaf_sim_heartbeat", "rate_hz", "500.0"], ros_env)
    # the node's refusal (its range check) on stderr, exit code 0: as ros2param does
    assert (res.returncode, res.stdout) == (0, ""), res.stderr
    assert res.stderr.startswith("Setting parameter failed: ")
    res = run(["param", "set", "/leaf_sim_heartbeat", "rate_hz", "3.0"], ros_env)
    assert (res.returncode, res.stdout) == (0, "Set parameter successful\n"), res.stderr
    res = run(
        [
            "service",
            "call",
            "/leaf_sim_heartbeat/get_parameters",
            "rcl_interfaces/srv/GetParameters",
            "{names: [rate_hz]}",
        ],
        ros_env,
    )
    assert res.returncode == 0, res.stderr
    assert "response:\nrcl_interfaces.srv.GetParameters_Response(values=[" in res.stdout
    assert "double_value=3.0" in res.stdout
    res = run(["service", "list", "-t", "--spin-time", "5"], ros_env)
    assert (
        "/leaf_sim_heartbeat/get_parameters [rcl_interfaces/srv/GetParameters]"
        in res.stdout.splitlines()
    )


def test_run_passes_ros_args(start_process, ros_env):
    start_process(
        [
            ros2(),
            "run",
            "leaf_sim",
            "heartbeat",
            "--ros-args",
            "-r",
            "__node:=renamed",
            "-r",
            "__ns:=/lw",
        ]
    )
    res = run(
        [
            "topic",
            "echo",
            "/lw/renamed/heartbeat",
            "--once",
            "--field",
            "node_name",
            "--spin-time",
            "30",
            "--timeout",
            "30",
        ],
        ros_env,
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout == "/lw/renamed\n---\n"
    res = run(
        ["topic", "hz", "/lw/renamed/heartbeat", "--max-reports", "1", "--spin-time", "30"],
        ros_env,
    )
    assert res.returncode == 0, res.stderr
    # The format of ros2topic's hz; the numbers are not checked (no timing assertions).
    assert re.fullmatch(
        r"average rate: \d+\.\d{3}\n\tmin: \d+\.\d{3}s max: \d+\.\d{3}s "
        r"std dev: \d+\.\d{5}s window: \d+\n",
        res.stdout,
    ), res.stdout


def test_unknown_executable_lists_valid_ones(ros_env):
    res = run(["run", "leaf_sim", "no_such_node"], ros_env)
    assert res.returncode != 0
    assert "No executable 'no_such_node' found in package 'leaf_sim'" in res.stderr
    assert "heartbeat" in res.stderr.split("its executables are:")[1]


def test_pub_once_reaches_echo(start_process, ros_env):
    echo = start_process(
        [
            ros2(),
            "topic",
            "echo",
            "/lw_cli_test",
            "std_msgs/msg/String",
            "--once",
            "--timeout",
            "60",
        ]
    )
    # A single message can be lost while the two processes still discover each other (the
    # publisher sees the reader before the reader sees it); repeat at 5 Hz until echo has one.
    pub = start_process(
        [
            ros2(),
            "topic",
            "pub",
            "-r",
            "5",
            "/lw_cli_test",
            "std_msgs/msg/String",
            "{data: 'hello: leaf'}",
        ]
    )
    wait_for_output(echo, r"data: 'hello: leaf'\n---\n", timeout=60)
    assert echo.p.wait(30) == 0
    wait_for_output(pub, r"publishing #1: std_msgs.msg.String\(data='hello: leaf'\)", timeout=10)
    res = run(
        [
            "topic",
            "pub",
            "--once",
            "--max-wait-time-secs",
            "1",
            "/lw_cli_test_once",
            "std_msgs/msg/String",
            "{data: 'x'}",
        ],
        ros_env,
    )
    # --once with nobody listening waits --max-wait-time-secs for a subscriber, then says so
    assert res.returncode == 1
    assert res.stderr.startswith(
        "Timed out waiting for subscribers: expected 1 matching "
        "subscription(s) on '/lw_cli_test_once'"
    )


def test_interface_show_expands_nested_types(ros_env):
    res = run(["interface", "show", "leaf_interfaces/msg/HybridState"], ros_env)
    assert res.returncode == 0, res.stderr
    out = res.stdout
    assert out.startswith("# Full state of the modelled leaf pair")
    assert (
        "std_msgs/Header header\n\tbuiltin_interfaces/Time stamp\n\t\tint32 sec\n"
        "\t\tuint32 nanosec\n\tstring frame_id\n"
    ) in out
    assert "LeafState natural\n\tfloat64 phi_rad\n\tfloat64 phi_dot_rad_s\n" in out
    assert "float64 t_model_s             # model time since the last reset [s]\n" in out
    res = run(["interface", "show", "leaf_interfaces/msg/NoSuchThing"], ros_env)
    assert (
        res.returncode == 1 and "Unknown interface 'leaf_interfaces/msg/NoSuchThing'" in res.stderr
    )
