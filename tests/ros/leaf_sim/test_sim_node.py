"""sim_node on a private ROS domain: rates, contact events, parameter checks, sim time."""

import time
from pathlib import Path

import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters

ROOT = Path(__file__).resolve().parents[3]
EXE = ROOT / "ros_ws" / "install" / "leaf_sim" / "lib" / "leaf_sim" / "sim_node"
pytestmark = pytest.mark.ros


def _collect(node, msg_type, topic, store, depth=1000):
    return node.create_subscription(msg_type, topic, lambda m: store.append(m), depth)


def test_publishes_states_at_the_configured_rate(rclpy_node, start_process):
    from sensor_msgs.msg import JointState

    from leaf_interfaces.msg import HybridState

    js, hs = [], []
    _collect(rclpy_node, JointState, "/model/joint_states", js)
    _collect(rclpy_node, HybridState, "/model/state", hs)
    proc = start_process([str(EXE), "--ros-args", "-p", "rate_hz:=200.0"])
    assert rclpy_node.spin_until(lambda: len(js) > 20, timeout=30), proc.output()
    n0, t0 = len(js), time.monotonic()
    rclpy_node.spin_until(lambda: time.monotonic() - t0 > 2.0, timeout=2.5)
    rate = (len(js) - n0) / (time.monotonic() - t0)
    assert 180 <= rate <= 220, f"{rate:.1f} Hz for 200 Hz"  # +-10 % (issue 4)
    m = js[-1]
    assert list(m.name) == ["natural_leaf", "artificial_leaf"]
    assert len(m.position) == 2 and len(m.velocity) == 2
    s = hs[-1]
    assert s.wind_speed_mps > 0 and s.mu == 1.0 and s.kappa == 1.0
    assert s.header.stamp.sec > 0


def test_contact_events_of_an_impacting_design(rclpy_node, start_process):
    from leaf_interfaces.msg import ContactEvent, HybridState
    from leaf_sim.params import load_pair
    from leaf_sim.solver import simulate

    ref = simulate(load_pair(overrides={"mu": 0.6, "wind.speed_mps": 5.0}), 6.0)
    assert len(ref.events) >= 3, "precondition: the core predicts repeated impacts here"
    events, states = [], []
    _collect(rclpy_node, ContactEvent, "/model/contacts", events)
    _collect(rclpy_node, HybridState, "/model/state", states, depth=5000)
    # Let discovery finish before the fast run starts publishing.
    proc = start_process([str(EXE), "--ros-args", "-p", "mu:=0.6", "-p", "wind_speed:=5.0",
                          "-p", "realtime:=false", "-p", "duration_s:=6.0",
                          "-p", "rate_hz:=100.0", "-p", "fast_chunk_s:=0.02",
                          "-p", "wait_for_subscribers_s:=30.0"])
    assert rclpy_node.spin_until(lambda: proc.p.poll() is not None, timeout=60), proc.output()
    rclpy_node.spin_until(lambda: len(events) >= len(ref.events), timeout=2)
    assert proc.p.returncode == 0, proc.output()
    kinds = ["impact" if e.kind == ContactEvent.IMPACT else "separation" for e in events]
    # the node waited for our subscriptions: every predicted event arrives, in order
    assert kinds == [e.kind for e in ref.events]
    assert all(e.source == ContactEvent.SOURCE_MODEL for e in events)
    impacts = [e for e in events if e.kind == ContactEvent.IMPACT]
    assert impacts and all(e.relative_velocity_rad_s > 0 for e in impacts)


def _set(node, name, value):
    cli = node.create_client(SetParameters, "/sim_node/set_parameters")
    assert cli.wait_for_service(timeout_sec=20)
    pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    req = SetParameters.Request(parameters=[ParameterMsg(name=name, value=pv)])
    for _ in range(3):  # a response can be lost right after discovery (DDS race): ask again
        fut = cli.call_async(req)
        if node.spin_until(fut.done, timeout=10):
            break
    assert fut.done()
    return fut.result().results[0]


def test_out_of_range_parameter_is_rejected_and_node_keeps_running(rclpy_node, start_process):
    from leaf_interfaces.msg import HybridState

    hs = []
    _collect(rclpy_node, HybridState, "/model/state", hs)
    proc = start_process([str(EXE), "--ros-args", "-p", "rate_hz:=50.0"])
    assert rclpy_node.spin_until(lambda: len(hs) > 5, timeout=30), proc.output()
    res = _set(rclpy_node, "wind_speed", 80.0)
    assert not res.successful
    assert "wind_speed" in res.reason or "80" in res.reason, res.reason
    res = _set(rclpy_node, "mu", 0.6)
    assert res.successful, res.reason
    n = len(hs)
    assert rclpy_node.spin_until(lambda: len(hs) > n + 20 and hs[-1].mu == 0.6, timeout=10)
    assert proc.p.poll() is None


def test_use_sim_time_follows_clock(rclpy_node, start_process):
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock

    from leaf_interfaces.msg import HybridState

    hs = []
    _collect(rclpy_node, HybridState, "/model/state", hs)
    clock_pub = rclpy_node.create_publisher(Clock, "/clock", 10)
    proc = start_process([str(EXE), "--ros-args", "-p", "use_sim_time:=true",
                          "-p", "rate_hz:=100.0"])
    # no /clock yet: nothing may be published
    rclpy_node.spin_until(lambda: False, timeout=3.0)
    assert not hs, proc.output()
    sim_t = 1000.0
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and (not hs or hs[-1].t_model_s < 0.5):
        sim_t += 0.01
        clock_pub.publish(Clock(clock=Time(sec=int(sim_t), nanosec=int(sim_t % 1 * 1e9))))
        rclpy_node.spin_until(lambda: False, timeout=0.01)
    assert hs, proc.output()
    last = hs[-1]
    stamp = last.header.stamp.sec + last.header.stamp.nanosec * 1e-9
    # stamps are sim time (1000 s + ...), not wall time, and model time tracks the clock
    assert 1000.0 <= stamp <= sim_t + 1e-6
    first = hs[0]
    t_first = first.header.stamp.sec + first.header.stamp.nanosec * 1e-9
    # model time advances with the clock: stamp - t_model is the same start time throughout
    assert abs((stamp - last.t_model_s) - (t_first - first.t_model_s)) < 1e-6
    assert last.t_model_s >= 0.5
