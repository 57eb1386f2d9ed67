"""The graph and parameter verbs against running nodes, through the installed shim, on a private
ROS_DOMAIN_ID: their output as ros2cli (jazzy) prints it, complete lists, refused values."""

import pytest
import yaml
from ros2cli_helpers import ros2, run

pytestmark = pytest.mark.ros

N_NODES = 5


def test_graph_lists_are_complete(start_process, ros_env):
    # Under load the old fixed 2 s spin missed nodes in 2-3 of 10 runs; the verbs now wait
    # until every participant bound on this machine has been discovered (bounded).
    for i in range(N_NODES):
        start_process(
            [
                ros2(),
                "run",
                "leaf_sim",
                "heartbeat",
                "--ros-args",
                "-r",
                f"__node:=hb{i}",
                "-p",
                "rate_hz:=2.0",
            ]
        )
    want = {f"/hb{i}" for i in range(N_NODES)}
    # the nodes must have started before a list can be complete; echo waits for the last one
    res = run(
        [
            "topic",
            "echo",
            "--once",
            f"/hb{N_NODES - 1}/heartbeat",
            "--spin-time",
            "60",
            "--timeout",
            "60",
        ],
        ros_env,
        timeout=90,
    )
    assert res.returncode == 0, res.stderr
    for _ in range(2):
        res = run(["node", "list"], ros_env)
        assert res.returncode == 0, res.stderr
        assert set(res.stdout.split()) == want, res.stdout + res.stderr
    res = run(["service", "list"], ros_env)
    assert {f"/hb{i}/set_parameters" for i in range(N_NODES)} <= set(res.stdout.split())
    res = run(["topic", "list", "-v"], ros_env)
    out = res.stdout
    assert out.startswith("Published topics:\n"), out
    assert f" * /hb{N_NODES - 1}/heartbeat [leaf_interfaces/msg/Heartbeat] 1 publisher\n" in out
    # + 1: the command's own node logs too (the real command's node as well)
    assert f" * /rosout [rcl_interfaces/msg/Log] {N_NODES + 1} publishers\n" in out
    assert "\n\nSubscribed topics:\n" in out and out.endswith("\n\n")


def test_node_info_and_param_verbs(start_process, ros_env, tmp_path):
    start_process(
        [
            ros2(),
            "run",
            "leaf_sim",
            "heartbeat",
            "--ros-args",
            "-r",
            "__node:=hb",
            "-p",
            "rate_hz:=5.0",
        ]
    )
    # the node must be up first (node info, as ros2node's, does not wait for a name)
    res = run(["param", "get", "/hb", "rate_hz", "--timeout", "60"], ros_env, timeout=90)
    assert res.stdout == "Double value is: 5.0\n", res.stderr
    res = run(["node", "info", "/hb"], ros_env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("/hb\n  Subscribers:\n\n  Publishers:\n"), res.stdout
    assert "    /hb/heartbeat: leaf_interfaces/msg/Heartbeat\n" in res.stdout
    assert (
        "  Service Servers:\n    /hb/describe_parameters: "
        "rcl_interfaces/srv/DescribeParameters\n" in res.stdout
    )
    assert res.stdout.endswith("  Action Servers:\n\n  Action Clients:\n\n")

    res = run(["param", "list", "/hb", "--param-type"], ros_env)
    assert res.returncode == 0, res.stderr
    assert "  rate_hz (type: double)\n" in res.stdout
    res = run(["param", "dump", "/hb"], ros_env)
    dumped = yaml.safe_load(res.stdout)
    assert dumped["/hb"]["ros__parameters"]["rate_hz"] == 5.0
    params = tmp_path / "p.yaml"
    params.write_text("/hb:\n  ros__parameters:\n    rate_hz: 4.0\n")
    res = run(["param", "load", "/hb", str(params)], ros_env)
    assert (res.returncode, res.stdout) == (0, "Set parameter rate_hz successful\n"), res.stderr
    res = run(["param", "get", "/hb", "rate_hz"], ros_env)
    assert res.stdout == "Double value is: 4.0\n"
    res = run(["service", "type", "/hb/get_parameters"], ros_env)
    assert (res.returncode, res.stdout) == (0, "rcl_interfaces/srv/GetParameters\n")
    res = run(["topic", "find", "leaf_interfaces/msg/Heartbeat"], ros_env)
    assert res.stdout == "/hb/heartbeat\n"


@pytest.mark.parametrize(
    ("args", "reason"),
    [
        (
            ["topic", "pub", "--once", "/y", "std_msgs/msg/Float64", "{data: abc}"],
            "could not convert string to float: 'abc'",
        ),
        (
            [
                "service",
                "call",
                "/sim_node/set_wind",
                "leaf_interfaces/srv/SetWind",
                "{speed_mps: fast}",
            ],
            "could not convert string to float: 'fast'",
        ),
        (
            ["topic", "pub", "-r", "5", "/y", "std_msgs/msg/Header", "{stamp: {sec: 1.5}}"],
            "expected an integer",
        ),
    ],
)
def test_wrong_values_are_refused_before_anything_is_sent(ros_env, args, reason):
    # used to publish 1.5e-323 with exit 0, or abort with an assertion (exit 134)
    res = run(args, ros_env, timeout=60)
    assert res.returncode == 1, res.stdout + res.stderr
    assert res.stderr.startswith("Failed to populate field: ") and reason in res.stderr
    assert res.stderr.count("\n") == 1
    assert "publishing #" not in res.stdout and "requester:" not in res.stdout
