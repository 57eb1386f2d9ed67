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
            ["-p", "executor:=fast"],
            "leaf_sim_heartbeat: executor='fast' is not allowed; one of events, single_threaded",
        ),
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


def test_the_executor_is_the_nodes_parameter_default_events(rclpy_context):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from leaf_common.node.main import executor_kind, make_executor
    from leaf_common.node.params import declare_params
    from leaf_common.node.spec import ParamTable

    node = Node("probe_default", context=rclpy_context)
    declare_params(node, ParamTable("probe_default", {}))
    assert executor_kind(node, None) == "events"
    assert executor_kind(node, "single_threaded") == "single_threaded"  # run_node's argument
    chosen = Node(
        "probe_chosen",
        context=rclpy_context,
        parameter_overrides=[Parameter("executor", value="single_threaded")],
    )
    declare_params(chosen, ParamTable("probe_chosen", {}))
    assert executor_kind(chosen, None) == "single_threaded"
    assert chosen.describe_parameter("executor").read_only
    ex = make_executor("events", rclpy_context)
    assert type(ex).__name__ == "EventsExecutor"
    ex.shutdown(timeout_sec=1.0)
    ex = make_executor("single_threaded", rclpy_context)
    assert isinstance(ex, SingleThreadedExecutor)
    ex.shutdown(timeout_sec=1.0)
    for n in (node, chosen):
        n.destroy_node()


@pytest.mark.parametrize("kind", ["events", "single_threaded"])
def test_both_executors_serve_timers_and_parameter_services(rclpy_node, start_process, kind):
    from rcl_interfaces.msg import Parameter as ParamMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    from leaf_interfaces.msg import Heartbeat

    got = []
    rclpy_node.create_subscription(Heartbeat, "/leaf_sim_heartbeat/heartbeat", got.append, 10)
    proc = start_process([str(HEARTBEAT), "--ros-args", "-p", f"executor:={kind}"])
    assert rclpy_node.spin_until(lambda: len(got) >= 2, timeout=30), proc.output()
    cli = rclpy_node.create_client(SetParameters, "/leaf_sim_heartbeat/set_parameters")
    assert cli.wait_for_service(timeout_sec=20.0)
    value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=5.0)
    fut = cli.call_async(SetParameters.Request(parameters=[ParamMsg(name="rate_hz", value=value)]))
    assert rclpy_node.spin_until(fut.done, timeout=20), proc.output()
    assert fut.result().results[0].successful
    n = len(got)  # the timer re-created by the change beats on
    assert rclpy_node.spin_until(lambda: len(got) >= n + 3, timeout=30), proc.output()
    os.kill(proc.p.pid, signal.SIGINT)
    assert proc.p.wait(15) == 0, proc.output()
    assert "Traceback" not in proc.output()


@pytest.mark.parametrize(
    "raise_, code, line",
    [
        ("SystemExit(0)", 0, ""),  # an offline run that is done
        ("CommonError('source gone')", 2, "ender: source gone"),  # the subsystem's error
    ],
)
def test_a_callback_ends_the_node_under_the_events_executor(ros_env, tmp_path, raise_, code, line):
    # The EventsExecutor logs an exception out of a callback as FATAL with the raising lines;
    # the node layer takes it instead and ends the node as single_threaded does.
    script = tmp_path / "ender.py"
    script.write_text(
        textwrap.dedent(f"""\
        import sys
        from rclpy.node import Node
        from leaf_common.errors import CommonError
        from leaf_common.node.main import run_node

        class Ender(Node):
            def __init__(self):
                super().__init__("ender")
                self.n = 0
                self.create_timer(0.01, self.tick)

            def tick(self):
                self.n += 1
                if self.n == 5:
                    raise {raise_}
                if self.n > 5:
                    print("a callback ran after the end", flush=True)

            def on_shutdown(self):
                print("shutdown after", self.n, flush=True)

        sys.exit(run_node(Ender, name="ender"))
        """)
    )
    res = subprocess.run(
        [str(ROOT / ".venv" / "bin" / "python"), str(script)],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert res.returncode == code, res.stdout + res.stderr
    assert res.stdout.strip() == "shutdown after 5"
    assert res.stderr.strip() == line


def test_a_subscription_taking_the_message_info_is_refused_under_events(ros_env, tmp_path):
    # rclpy 7.1's EventsExecutor would hand such a callback the message alone
    script = tmp_path / "info.py"
    script.write_text(
        textwrap.dedent("""\
        import sys
        from rclpy.node import Node
        from std_msgs.msg import String
        from leaf_common.node.main import run_node

        class Info(Node):
            def __init__(self):
                super().__init__("info")
                self.create_subscription(String, "chatter", lambda msg, info: None, 10)

        sys.exit(run_node(Info, name="info"))
        """)
    )
    res = subprocess.run(
        [str(ROOT / ".venv" / "bin" / "python"), str(script)],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert res.returncode == 2, res.stdout + res.stderr
    assert res.stderr.strip() == (
        "info: executor=events cannot serve the subscription to /chatter: its callback takes "
        "the message info, which rclpy 7.1's EventsExecutor does not pass; run the node with "
        "-p executor:=single_threaded"
    )
