"""The node layer on a private ROS domain: start-up refusals (one line, exit 2), integers for
floats, unknown keys, signals (exit 0, no traceback, second signal during shutdown), one
validation path at run time, atomic multi-parameter sets, side effects after the set."""

import os
import signal
import subprocess
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
HEARTBEAT = ROOT / "ros_ws" / "install" / "leaf_sim" / "lib" / "leaf_sim" / "heartbeat"
pytestmark = pytest.mark.ros


def _run(args, env, timeout=30):
    return subprocess.run(
        [str(HEARTBEAT), "--ros-args", *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.parametrize(
    "args, line",
    [
        (["-p", "rate_hz:=500.0"], "leaf_sim_heartbeat: rate_hz=500.0 is outside 0.1..100"),
        (
            ["-p", "rate_hz:=fast"],
            "leaf_sim_heartbeat: rate_hz='fast' is a string; expected a number in 0.1..100",
        ),
        (["-p", "rate_hz:=1000"], "leaf_sim_heartbeat: rate_hz=1000.0 is outside 0.1..100"),
        (
            ["-p", "rate:=5.0"],
            "leaf_sim_heartbeat: unknown parameter 'rate' for "
            "leaf_sim_heartbeat; did you mean rate_hz?",
        ),
    ],
)
def test_bad_start_up_value_is_one_line_and_exit_2(ros_env, args, line):
    res = _run(args, ros_env)
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip() == line
    assert "Traceback" not in res.stdout + res.stderr


def test_unknown_key_in_a_params_file_is_named(ros_env, tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text(
        textwrap.dedent("""\
        leaf_sim_heartbeat:
          ros__parameters:
            rate_hz: 4.0
            rate_hzz: 5.0
        """)
    )
    res = _run(["--params-file", str(f)], ros_env)
    assert res.returncode == 2
    assert res.stderr.strip().endswith(
        "unknown parameter 'rate_hzz' for leaf_sim_heartbeat; did you mean rate_hz?"
    )


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_cleanly_with_exit_0(rclpy_node, start_process, sig):
    from leaf_interfaces.msg import Heartbeat

    got = []
    rclpy_node.create_subscription(Heartbeat, "/leaf_sim_heartbeat/heartbeat", got.append, 10)
    # an integer for the float rate is accepted (-p rate_hz:=20)
    proc = start_process([str(HEARTBEAT), "--ros-args", "-p", "rate_hz:=20"])
    assert rclpy_node.spin_until(lambda: len(got) >= 2, timeout=30), proc.output()
    os.kill(proc.p.pid, sig)
    assert proc.p.wait(15) == 0, proc.output()
    out = proc.output()
    assert "Traceback" not in out and "KeyboardInterrupt" not in out, out
    assert "ExternalShutdownException" not in out, out


def test_second_signal_during_shutdown_lets_it_finish(ros_env, tmp_path):
    # A node whose on_shutdown takes 1 s writing a file: a second SIGINT meanwhile must not
    # cut it short.
    script = tmp_path / "slow.py"
    out = tmp_path / "written.txt"
    script.write_text(
        textwrap.dedent(f"""\
        import sys, time
        from rclpy.node import Node
        from leaf_common.node.main import run_node

        class Slow(Node):
            def __init__(self):
                super().__init__("slow")
                self.create_timer(0.05, lambda: print("up", flush=True))

            def on_shutdown(self):
                time.sleep(1.0)
                open({str(out)!r}, "w").write("complete")

        sys.exit(run_node(Slow, name="slow"))
        """)
    )
    p = subprocess.Popen(
        [str(ROOT / ".venv" / "bin" / "python"), str(script)],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert p.stdout.readline().strip() == "up"
        p.send_signal(signal.SIGINT)
        time.sleep(0.4)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=15)
    finally:
        p.kill()
    assert p.returncode == 0, err
    assert out.read_text() == "complete"
    assert "SIGINT during shutdown: finishing what must be written first" in err
    assert "Traceback" not in err


def test_run_time_values_take_the_same_path(rclpy_context):
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from leaf_common.node.params import declare_params
    from leaf_common.node.spec import Param, ParamError, ParamTable

    table = ParamTable(
        "probe",
        {
            "wind_speed": Param(6.0, "U [m/s]", 0.0, 30.0, dynamic=True),
            "gust_amplitude": Param(0.2, "a [-]", 0.0, 1.0, dynamic=True),
            "seed": Param(0, "seed", 0, 100),
        },
    )
    applied = []

    def validate(v):
        if v["wind_speed"] * v["gust_amplitude"] > 10.0:
            return f"wind_speed*gust_amplitude={v['wind_speed'] * v['gust_amplitude']:g} > 10"
        return None

    with pytest.raises(ParamError, match=r"^wind_speed=50.0 is outside 0..30$"):
        declare_params(
            Node(
                "bad",
                context=rclpy_context,
                parameter_overrides=[Parameter("wind_speed", value=50.0)],
            ),
            table,
        )
    node = Node(
        "probe", context=rclpy_context, parameter_overrides=[Parameter("wind_speed", value=7)]
    )
    p = declare_params(node, table, validate=validate, on_change=applied.append)
    assert p["wind_speed"] == 7.0 and isinstance(node.get_parameter("wind_speed").value, float)
    d = node.describe_parameter("wind_speed")
    assert d.description == "U [m/s]"
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0, 30)
    assert node.describe_parameter("seed").read_only

    # run time: an integer is accepted as a float, a string is refused naming all three
    r = node.set_parameters([Parameter("wind_speed", value=9)])[0]
    assert r.successful and p["wind_speed"] == 9.0 and applied == [{"wind_speed": 9.0}]
    r = node.set_parameters([Parameter("wind_speed", value="fast")])[0]
    assert not r.successful
    assert r.reason == "wind_speed='fast' is a string; expected a number in 0..30"

    # atomic: one refused value (cross-check) leaves every value unchanged, no side effect
    ok, reason = p.set_many({"wind_speed": 20.0, "gust_amplitude": 0.9})
    assert not ok and reason == "wind_speed*gust_amplitude=18 > 10"
    assert (p["wind_speed"], p["gust_amplitude"]) == (9.0, 0.2)
    assert node.get_parameter("wind_speed").value == 9.0
    assert applied == [{"wind_speed": 9.0}]
    ok, _ = p.set_many({"wind_speed": 10.0, "gust_amplitude": 0.5})
    assert ok and applied[-1] == {"wind_speed": 10.0, "gust_amplitude": 0.5}
    node.destroy_node()
