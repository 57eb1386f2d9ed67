"""sim_node on a private ROS domain: rates, contact events, parameter checks, sim time."""

import math
import time
from pathlib import Path

import numpy as np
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
    proc = start_process(
        [str(EXE), "--ros-args", "-p", "rate_hz:=200.0", "-p", "joint_states_rate_hz:=40.0"]
    )
    assert rclpy_node.spin_until(lambda: len(hs) > 100 and len(js) > 5, timeout=30), proc.output()
    # the rate is a definition of the stamps, not a wall-clock figure: consecutive states are
    # 1/200 s apart in model time and in their stamps (integer ns: within 1 ns)
    t_model = [m.t_model_s for m in hs]
    assert all(abs(b - a - 0.005) < 1e-9 for a, b in zip(t_model, t_model[1:])), t_model[:5]
    # joint states (display only) every 5th state: 1/40 s apart, at stamps of states
    ns = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in js]
    assert all(abs(b - a - 25_000_000) <= 1 for a, b in zip(ns, ns[1:])), np.diff(ns)[:5]
    # ... of the states 0, 5, 10, ... of the run (t0 = a state's stamp - its model time)
    t0 = hs[0].header.stamp.sec * 10**9 + hs[0].header.stamp.nanosec - round(hs[0].t_model_s * 1e9)
    assert all(min((n - t0) % 25_000_000, -(n - t0) % 25_000_000) <= 1 for n in ns), ns[:3]
    m = js[-1]
    assert list(m.name) == ["natural_leaf", "artificial_leaf"]
    assert len(m.position) == 2 and len(m.velocity) == 2
    s = hs[-1]
    assert s.wind_speed_mps > 0 and s.mu == 1.0 and s.kappa == 1.0
    assert s.header.stamp.sec > 0
    # the rigid model fills the lamina fields from its single gap, and is in its valid range
    assert s.lamina_gap_min_m == s.lamina_gap_mean_m == s.gap_m
    assert s.laminae_in_contact == s.in_contact and not s.petioles_in_contact
    assert s.valid and s.invalid_reason == ""


@pytest.mark.parametrize(
    "arg, line",
    [
        ("wind_speed:=50.0", "sim_node: wind_speed=50.0 is outside 0..30"),
        ("mu:=100", "sim_node: mu=100.0 is outside 0.05..5"),  # an integer: a range refusal
        ("wind_from:=side", "sim_node: wind_from='side' is not allowed; one of tip, stem"),
        ("lamina:=bendy", "sim_node: lamina='bendy' is not allowed; one of rigid, flexible"),
        ("lamina_segments:=1", "sim_node: lamina_segments=1 is outside 2..12"),
        ("mu:=heavy", "sim_node: mu='heavy' is a string; expected a number in 0.05..5"),
        (
            "wind_sped:=4.0",
            "sim_node: unknown parameter 'wind_sped' for sim_node; did you mean wind_speed?",
        ),
    ],
)
def test_bad_start_up_parameter_is_one_line_and_exit_2(ros_env, arg, line):
    import subprocess

    res = subprocess.run(
        [str(EXE), "--ros-args", "-p", arg],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2, res.stdout + res.stderr
    assert res.stderr.strip() == line
    assert "Traceback" not in res.stdout + res.stderr


def test_integer_for_a_float_parameter_and_atomic_set_wind(rclpy_node, start_process):
    from leaf_interfaces.msg import HybridState
    from leaf_interfaces.srv import SetWind

    hs = []
    _collect(rclpy_node, HybridState, "/model/state", hs)
    proc = start_process(
        [
            str(EXE),
            "--ros-args",
            "-p",
            "wind_speed:=6",
            "-p",
            "rate_hz:=50",
            "-p",
            "gust_amplitude:=0.0",
        ]
    )
    assert rclpy_node.spin_until(lambda: len(hs) > 5, timeout=30), proc.output()
    assert hs[-1].wind_speed_mps == pytest.approx(6.0, abs=1e-12)
    cli = rclpy_node.create_client(SetWind, "/sim_node/set_wind")
    assert cli.wait_for_service(timeout_sec=20)

    def call(**fields):
        req = SetWind.Request(
            speed_mps=math.nan,
            gust_amplitude=math.nan,
            gust_period_s=math.nan,
            direction_rad=math.nan,
        )
        for k, v in fields.items():
            setattr(req, k, v)
        fut = cli.call_async(req)
        assert rclpy_node.spin_until(fut.done, timeout=15)
        return fut.result()

    # one field out of range: nothing changes (the speed stays 6 m/s)
    res = call(speed_mps=9.0, gust_amplitude=5.0)
    assert not res.success
    # at run time rclpy's descriptor check (the table's range) answers first, in its words
    assert res.message == (
        "nothing changed: Parameter gust_amplitude out of range Min: 0.0, Max: 1.0, value: 5.0"
    )
    n = len(hs)
    assert rclpy_node.spin_until(lambda: len(hs) > n + 10, timeout=10)
    assert hs[-1].wind_speed_mps == pytest.approx(6.0, abs=1e-12)
    # omitted (NaN) fields keep their values; given ones apply
    res = call(speed_mps=9.0)
    assert res.success, res.message
    assert rclpy_node.spin_until(lambda: abs(hs[-1].wind_speed_mps - 9.0) < 1e-12, timeout=10), hs[
        -1
    ].wind_speed_mps
    assert _get(rclpy_node, "gust_amplitude") == 0.0


def test_contact_events_of_an_impacting_design(rclpy_node, start_process):
    from leaf_interfaces.msg import ContactEvent, HybridState, SampleBlock
    from leaf_sim.params import load_pair
    from leaf_sim.solver import simulate

    ref = simulate(load_pair(overrides={"mu": 0.6, "wind.speed_mps": 5.0}), 6.0)
    assert len(ref.events) >= 3, "precondition: the core predicts repeated impacts here"
    events, states, blocks = [], [], []
    _collect(rclpy_node, ContactEvent, "/model/contacts", events)
    _collect(rclpy_node, SampleBlock, "/model/electrical", blocks, depth=5000)
    _collect(rclpy_node, HybridState, "/model/state", states, depth=5000)
    # Let discovery finish before the fast run starts publishing.
    proc = start_process(
        [
            str(EXE),
            "--ros-args",
            "-p",
            "mu:=0.6",
            "-p",
            "wind_speed:=5.0",
            "-p",
            "realtime:=false",
            "-p",
            "duration_s:=6.0",
            "-p",
            "rate_hz:=100.0",
            "-p",
            "fast_chunk_s:=0.02",
            "-p",
            "wait_for_subscribers_s:=30.0",
        ]
    )
    assert rclpy_node.spin_until(lambda: proc.p.poll() is not None, timeout=60), proc.output()
    rclpy_node.spin_until(lambda: len(events) >= len(ref.events), timeout=2)
    assert proc.p.returncode == 0, proc.output()
    kinds = ["impact" if e.kind == ContactEvent.IMPACT else "separation" for e in events]
    # the node waited for our subscriptions: every predicted event arrives, in order
    assert kinds == [e.kind for e in ref.events]
    # every state's electrical sample, in one continuous stream (the last block flushed at the
    # end of the run)
    charge = [b for b in blocks if b.quantity == "charge"]
    assert sum(len(b.values) for b in charge) == len(states) == 601
    assert all(a.first_index + len(a.values) == b.first_index for a, b in zip(charge, charge[1:]))
    assert all(e.source == ContactEvent.SOURCE_MODEL for e in events)
    impacts = [e for e in events if e.kind == ContactEvent.IMPACT]
    assert impacts and all(e.relative_velocity_rad_s > 0 for e in impacts)
    # predicted electrical output (leaf_common.teng on the model's gap, the virtual
    # electrometer's defaults): an impact returns charge through the 10 MOhm load
    assert all(e.valid and e.load_ohm == 10e6 and e.energy_j > 0 for e in impacts)
    assert all(-0.9e-9 <= e.charge_c < 0 for e in impacts), [e.charge_c for e in impacts]
    quantities = {(b.quantity, b.unit) for b in blocks}
    # ... and the gap that drives it (the rig's virtual 6517B integrates its TENG from it)
    assert quantities == {("charge", "C"), ("voltage", "V"), ("current", "A"), ("gap", "m")}
    assert all(v >= 0 for b in blocks if b.quantity == "gap" for v in b.values)
    assert all(b.sample_period_s == pytest.approx(0.01) for b in blocks)


def test_electrical_blocks_span_the_block_length_and_are_one_continuous_stream(
    rclpy_node, start_process
):
    from sensor_msgs.msg import JointState

    from leaf_interfaces.msg import HybridState, SampleBlock

    blocks, states, js = [], [], []
    _collect(rclpy_node, SampleBlock, "/model/electrical", blocks, depth=5000)
    _collect(rclpy_node, HybridState, "/model/state", states, depth=5000)
    _collect(rclpy_node, JointState, "/model/joint_states", js, depth=5000)
    # realtime, 50 Hz ticks of 2 states at 100 Hz: blocks of 0.1 s = 5 ticks; joint states off
    args = ["-p", "rate_hz:=100.0", "-p", "electrical_block_s:=0.1"]
    proc = start_process([str(EXE), "--ros-args", *args, "-p", "joint_states_rate_hz:=0.0"])
    assert rclpy_node.spin_until(lambda: len(blocks) >= 4 * 8, timeout=30), proc.output()
    assert not js  # rate 0: none, though subscribed
    by_q = {}
    for b in blocks:
        by_q.setdefault(b.quantity, []).append(b)
    assert set(by_q) == {"charge", "voltage", "current", "gap"}
    stamp0 = states[0].header.stamp.sec * 10**9 + states[0].header.stamp.nanosec
    stamp0 -= round(states[0].t_model_s * 1e9)  # t0 of the run
    for bs in by_q.values():
        bs = bs[:7]
        # whole ticks of >= 0.1 s, the stream continuous: first_index + len = the next one
        assert all(len(b.values) >= 10 for b in bs), [len(b.values) for b in bs]
        assert all(a.first_index + len(a.values) == b.first_index for a, b in zip(bs, bs[1:]))
        for b in bs:
            ns = b.header.stamp.sec * 10**9 + b.header.stamp.nanosec
            # stamp = the acquisition (model) time of values[0], on the states' grid
            k = round((ns - stamp0) / 1e7)
            assert abs(ns - stamp0 - k * 10_000_000) <= 1 and k == b.first_index
    assert sum(len(b.values) for b in by_q["charge"]) >= 70


def test_rows_held_at_shutdown_go_out_as_a_last_block(rclpy_node, start_process):
    """Ctrl-C while a 1 s block is being gathered: the samples since the last block are sent
    on shutdown, so every state published has its electrical sample."""
    import signal

    from leaf_interfaces.msg import HybridState, SampleBlock

    blocks, states = [], []
    _collect(rclpy_node, SampleBlock, "/model/electrical", blocks, depth=5000)
    _collect(rclpy_node, HybridState, "/model/state", states, depth=5000)
    args = ["-p", "rate_hz:=100.0", "-p", "electrical_block_s:=1.0"]
    proc = start_process([str(EXE), "--ros-args", *args])
    assert rclpy_node.spin_until(lambda: len(blocks) >= 4, timeout=30), proc.output()
    rclpy_node.spin_until(lambda: False, timeout=0.5)  # into the next block
    proc.p.send_signal(signal.SIGINT)
    assert rclpy_node.spin_until(lambda: proc.p.poll() is not None, timeout=30), proc.output()
    assert proc.p.returncode == 0, proc.output()
    rclpy_node.spin_until(lambda: False, timeout=1.0)
    charge = [b for b in blocks if b.quantity == "charge"]
    assert len(charge[0].values) >= 100  # whole ticks spanning >= 1 s while running
    assert all(a.first_index + len(a.values) == b.first_index for a, b in zip(charge, charge[1:]))
    # states 0, 1, ... at 100 Hz: the last one's index + 1 = every state published (without
    # the flush the stream ends at the last whole second)
    assert charge[-1].first_index + len(charge[-1].values) == round(states[-1].t_model_s * 100) + 1


def test_a_reset_sends_the_old_runs_rows_then_starts_a_new_stream(rclpy_node, start_process):
    from std_srvs.srv import Trigger

    from leaf_interfaces.msg import HybridState, SampleBlock

    blocks, states = [], []
    _collect(rclpy_node, SampleBlock, "/model/electrical", blocks, depth=5000)
    _collect(rclpy_node, HybridState, "/model/state", states, depth=5000)
    args = ["-p", "rate_hz:=100.0", "-p", "electrical_block_s:=1.0"]
    proc = start_process([str(EXE), "--ros-args", *args])
    assert rclpy_node.spin_until(lambda: len(blocks) >= 4, timeout=30), proc.output()
    rclpy_node.spin_until(lambda: False, timeout=0.5)  # into the next block
    cli = rclpy_node.create_client(Trigger, "/sim_node/reset")
    assert cli.wait_for_service(timeout_sec=20)
    fut = cli.call_async(Trigger.Request())
    assert rclpy_node.spin_until(fut.done, timeout=15) and fut.result().success
    charge = lambda: [b for b in blocks if b.quantity == "charge"]  # noqa: E731
    assert rclpy_node.spin_until(lambda: charge()[-1].first_index == 0, timeout=15)
    got = charge()
    k = next(i for i, b in enumerate(got) if i and b.first_index == 0)
    before = got[:k]
    assert all(a.first_index + len(a.values) == b.first_index for a, b in zip(before, before[1:]))
    # the old run's stream ends with its last state (the rows held were sent before the new
    # stream began; without that they went into the new run's first block)
    j = next(i for i, m in enumerate(states) if i and m.t_model_s < states[i - 1].t_model_s)
    assert (
        before[-1].first_index + len(before[-1].values) == round(states[j - 1].t_model_s * 100) + 1
    )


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


def _get(node, name):
    from rcl_interfaces.srv import GetParameters

    cli = node.create_client(GetParameters, "/sim_node/get_parameters")
    assert cli.wait_for_service(timeout_sec=20)
    fut = cli.call_async(GetParameters.Request(names=[name]))
    assert node.spin_until(fut.done, timeout=10)
    return fut.result().values[0].double_value


def test_out_of_range_parameter_is_rejected_and_node_keeps_running(rclpy_node, start_process):
    from leaf_interfaces.msg import HybridState

    hs = []
    _collect(rclpy_node, HybridState, "/model/state", hs)
    proc = start_process([str(EXE), "--ros-args", "-p", "rate_hz:=50.0"])
    assert rclpy_node.spin_until(lambda: len(hs) > 5, timeout=30), proc.output()
    res = _set(rclpy_node, "wind_speed", 80.0)
    assert not res.successful
    assert res.reason == "Parameter wind_speed out of range Min: 0.0, Max: 30.0, value: 80.0"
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
    proc = start_process(
        [str(EXE), "--ros-args", "-p", "use_sim_time:=true", "-p", "rate_hz:=100.0"]
    )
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


# tip impacts within the first second, the solver through the whole second with the flexible
# model's calibrated petioles (kappa 1 stops in the solver at 0.36 s: docs/model.md)
FLEX = ["-p", "lamina:=flexible", "-p", "mu:=0.6", "-p", "kappa:=0.6", "-p", "wind_speed:=8.0"]


def test_flexible_offline_run_publishes_laminae_and_located_events(rclpy_node, start_process):
    from leaf_interfaces.msg import ContactEvent, HybridState, SampleBlock

    events, states, blocks = [], [], []
    _collect(rclpy_node, ContactEvent, "/model/contacts", events)
    _collect(rclpy_node, SampleBlock, "/model/electrical", blocks, depth=5000)
    _collect(rclpy_node, HybridState, "/model/state", states, depth=5000)
    args = ["-p", "realtime:=false", "-p", "duration_s:=1.0", "-p", "rate_hz:=100.0"]
    args += ["-p", "wait_for_subscribers_s:=30.0"]
    proc = start_process([str(EXE), "--ros-args", *FLEX, *args])
    assert rclpy_node.spin_until(lambda: proc.p.poll() is not None, timeout=120), proc.output()
    rclpy_node.spin_until(lambda: len(states) >= 101, timeout=5)
    assert proc.p.returncode == 0, proc.output()
    assert len(states) == 101
    s = states[-1]
    assert len(s.natural.lamina_x_m) == len(s.artificial.lamina_y_m) == 5  # 3 hinges
    # the published points are the bent lamina: base to tip along them = its length
    arc = np.hypot(np.diff(s.artificial.lamina_x_m), np.diff(s.artificial.lamina_y_m)).sum()
    assert arc == pytest.approx(0.105, rel=1e-9)  # the prototype's 105 mm blade
    assert all(x.lamina_gap_min_m <= x.lamina_gap_mean_m for x in states)
    assert any(x.laminae_in_contact for x in states) and not all(
        x.laminae_in_contact for x in states
    )
    assert any(x.lamina_gap_mean_m != x.gap_m for x in states)  # not the rigid fill
    where = {e.location for e in events}
    assert ContactEvent.LOCATION_TIP in where, where
    tips = [e for e in events if e.location == ContactEvent.LOCATION_TIP]
    assert all(0.05 < e.position_along_m <= 0.11 for e in tips), tips
    # predicted charge on every impact whose +-10 ms window lies inside the 1 s run
    t0 = states[0].header.stamp.sec + states[0].header.stamp.nanosec * 1e-9
    inside = [
        e
        for e in events
        if e.kind == ContactEvent.IMPACT
        and e.header.stamp.sec + e.header.stamp.nanosec * 1e-9 - t0 < 0.99
    ]
    assert inside and all(math.isfinite(e.charge_c) for e in inside)
    charge = [b for b in blocks if b.quantity == "charge"]
    assert sum(len(b.values) for b in charge) == 101
    # the TENG follows the gap along the laminae: the charge is not constant over the run
    q = np.concatenate([b.values for b in charge])
    assert np.ptp(q) > 0


def test_flexible_live_run_publishes_shapes(rclpy_node, start_process):
    from leaf_interfaces.msg import HybridState

    states = []
    _collect(rclpy_node, HybridState, "/model/state", states)
    proc = start_process([str(EXE), "--ros-args", *FLEX, "-p", "rate_hz:=50.0"])
    assert rclpy_node.spin_until(lambda: len(states) > 10, timeout=120), proc.output()
    assert len(states[-1].artificial.lamina_x_m) == 5
    assert states[-1].petioles_in_contact in (True, False)
    assert proc.p.poll() is None, proc.output()  # still running: realtime, forever


def test_state_rate_below_the_grid_sends_fewer_states_and_keeps_the_grid(
    rclpy_node, start_process
):
    """state_rate_hz (the rig's world: the camera's fps) thins /model/state only: the gap
    blocks (the virtual 6517B's TENG input) keep every 500 Hz grid sample. electrical:=gap
    (the rig's world too): only those blocks, contact events without the TENG's figures."""
    from leaf_interfaces.msg import ContactEvent, HybridState, SampleBlock

    states, blocks, events = [], [], []
    _collect(rclpy_node, HybridState, "/model/state", states, depth=5000)
    _collect(rclpy_node, SampleBlock, "/model/electrical", blocks, depth=5000)
    _collect(rclpy_node, ContactEvent, "/model/contacts", events)
    args = ["realtime:=false", "duration_s:=1.0", "rate_hz:=500.0", "state_rate_hz:=100.0"]
    args += ["fast_chunk_s:=0.02", "wait_for_subscribers_s:=30.0", "joint_states_rate_hz:=0.0"]
    args += ["mu:=0.6", "wind_speed:=5.0", "electrical:=gap"]  # an impact at t = 0.986 s
    proc = start_process([str(EXE), "--ros-args", *[x for a in args for x in ("-p", a)]])
    assert rclpy_node.spin_until(lambda: proc.p.poll() is not None, timeout=60), proc.output()
    assert proc.p.returncode == 0, proc.output()
    rclpy_node.spin_until(lambda: False, 0.5)
    # the grid samples 0, 5, 10, ... (t = 0, 10, 20 ms): 101 of the 501
    t_model = np.array([m.t_model_s for m in states])
    np.testing.assert_allclose(t_model, np.arange(101) * 0.01, atol=1e-12)
    assert {b.quantity for b in blocks} == {"gap"}
    assert sum(len(b.values) for b in blocks) == 501
    assert all(b.sample_period_s == pytest.approx(0.002) for b in blocks)
    impacts = [e for e in events if e.kind == ContactEvent.IMPACT]
    assert impacts and all(math.isnan(e.charge_c) and math.isnan(e.energy_j) for e in impacts)
