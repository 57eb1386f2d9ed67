"""Player node: bags written by rosbags (custom type), by the plain mcap library and by rosbag2
itself play; /clock before and during playback, pause/resume/set_rate services; the schedule
(spacing at a rate, delay) with an injected clock."""

from __future__ import annotations

import subprocess

import pytest
from bag_helpers import TESTDATA, call_trigger, exe, wait_for

pytestmark = pytest.mark.ros


def _rosbags_wind_bag(path, n=40, spacing_ns=20_000_000):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from leaf_bag import msgdef

    store = get_typestore(Stores.ROS2_JAZZY)
    text = msgdef._definition_file("leaf_interfaces/msg/WindSpeed").read_text()
    store.register(get_types_from_msg(text, "leaf_interfaces/msg/WindSpeed"))
    wind = store.types["leaf_interfaces/msg/WindSpeed"]
    header = store.types["std_msgs/msg/Header"]
    stamp = store.types["builtin_interfaces/msg/Time"]
    t0 = 1_700_000_000_000_000_000
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection("/wind", "leaf_interfaces/msg/WindSpeed", typestore=store)
        for i in range(n):
            m = wind(
                header=header(stamp=stamp(sec=i, nanosec=0), frame_id="fan"),
                speed_mps=float(i),
                direction_rad=0.0,
            )
            w.write(conn, t0 + i * spacing_ns, bytes(store.serialize_cdr(m, m.__msgtype__)))
    return t0


def start_when_matched(node, topics: list[str], player_node: str, ready=None) -> None:
    """Resume a player started with -p once its publishers are discovered here.

    Reliable volatile publishers do not resend to late subscribers (rosbag2 behaves the same),
    so the test waits for discovery instead of guessing a delay.
    """
    wait_for(
        lambda: all(node.count_publishers(t) > 0 for t in topics),
        20,
        f"publishers of {topics}",
        lambda t: node.spin_until(lambda: False, t),
    )
    node.spin_until(lambda: False, 0.3)  # the other direction of discovery
    if ready is not None:
        wait_for(
            ready,
            20,
            "the paused player's first output",
            lambda t: node.spin_until(lambda: False, t),
        )
    assert call_trigger(node, f"/{player_node}/resume").success


class Listener:
    """Raw subscription keeping (source timestamp, bytes) of every message.

    The source timestamp is taken by the player's middleware at publish time, so intervals
    between them measure the player's schedule, not this process's scheduling delays.
    """

    def __init__(self, node, topic: str, cls) -> None:
        self.received: list[tuple[int, bytes]] = []
        node.create_subscription(cls, topic, self._on, 100, raw=True)

    def _on(self, data, info) -> None:
        self.received.append((info["source_timestamp"], data))


def test_rosbags_bag_plays_in_order_with_spacing_and_clock(rclpy_node, start_process, tmp_path):
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock

    from leaf_interfaces.msg import WindSpeed

    node = rclpy_node
    t0 = _rosbags_wind_bag(tmp_path / "rb")
    wind = Listener(node, "/wind", WindSpeed)
    clocks = Listener(node, "/clock", Clock)
    player = start_process(
        [exe("player"), str(tmp_path / "rb"), "--clock", "100", "-p", "--node-name", "clockplay"]
    )
    # /clock flows while paused: resume once it arrives here (the first value is then t0)
    start_when_matched(node, ["/wind", "/clock"], "clockplay", lambda: bool(clocks.received))
    node.spin_until(lambda: len(wind.received) >= 40, 30)
    assert player.stop(timeout=20) == 0, player.output()
    msgs = [deserialize_message(d, WindSpeed) for _, d in wind.received]
    assert [m.speed_mps for m in msgs] == [float(i) for i in range(40)]
    times = [t for t, _ in wind.received]
    # The spacing is pinned by test_player_schedule_with_an_injected_clock (exact, no wall
    # clock); here only what the middleware shows: in order, after /clock started.
    assert times == sorted(times)
    clock_values = [deserialize_message(d, Clock).clock for _, d in clocks.received]
    ns = [c.sec * 1_000_000_000 + c.nanosec for c in clock_values]
    assert clocks.received[0][0] < times[0]  # /clock before the first message
    assert ns[0] == t0 and ns == sorted(ns)
    during = [v for (t, _), v in zip(clocks.received, ns) if times[0] <= t <= times[-1]]
    assert len(during) >= 20  # 100 Hz during 0.78 s of playback, loosely
    assert all(t0 <= v <= t0 + 40 * 20_000_000 for v in during)
    assert "lateness mean" in player.output()


def test_bare_plain_mcap_plays(rclpy_node, start_process, tmp_path):
    from mcap.writer import Writer
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from leaf_bag import msgdef

    path = tmp_path / "plain.mcap"
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library="plain")
        sid = w.register_schema(
            "std_msgs/msg/String",
            "ros2msg",
            msgdef.message_definition("std_msgs/msg/String").encode(),
        )
        cid = w.register_channel("/chatter", "cdr", sid)
        for i in range(10):
            w.add_message(
                cid, 1_000_000 + i * 10_000_000, serialize_message(String(data=f"p{i}")), 0
            )
        w.finish()
    listener = Listener(rclpy_node, "/chatter", String)
    player = start_process([exe("player"), str(path), "-p", "-r", "2", "--node-name", "plainplay"])
    start_when_matched(rclpy_node, ["/chatter"], "plainplay")
    rclpy_node.spin_until(lambda: len(listener.received) >= 10, 30)
    assert player.stop(timeout=20) == 0, player.output()
    # compared decoded: DDS pads the serialized payload to 4 bytes on the wire
    from rclpy.serialization import deserialize_message

    assert [deserialize_message(d, String).data for _, d in listener.received] == [
        f"p{i}" for i in range(10)
    ]


def test_pause_resume_set_rate_services(rclpy_node, start_process, tmp_path):
    from leaf_interfaces.msg import WindSpeed
    from leaf_interfaces.srv import SetRate

    node = rclpy_node
    _rosbags_wind_bag(tmp_path / "rb", n=30, spacing_ns=100_000_000)  # 3 s of bag
    wind = Listener(node, "/wind", WindSpeed)
    player = start_process([exe("player"), str(tmp_path / "rb"), "-p", "--node-name", "bagplay"])
    assert call_trigger(node, "/bagplay/pause").success  # service is up: the player runs
    node.spin_until(lambda: False, 1.0)
    assert wind.received == []  # started paused
    answer = call_trigger(node, "/bagplay/set_rate", SetRate, SetRate.Request(rate=0.0))
    assert not answer.success and "must be" in answer.message
    assert call_trigger(node, "/bagplay/set_rate", SetRate, SetRate.Request(rate=4.0)).success
    assert call_trigger(node, "/bagplay/resume").success
    node.spin_until(lambda: len(wind.received) >= 30, 20)
    assert len(wind.received) == 30
    times = [t for t, _ in wind.received]
    gaps_ms = [(b - a) / 1e6 for a, b in zip(times, times[1:])]
    # 100 ms of bag at rate 4 = 25 ms; +-5 ms on the median interval (load: see above)
    assert 20.0 <= sorted(gaps_ms)[len(gaps_ms) // 2] <= 30.0, gaps_ms
    player.p.wait(20)
    assert player.p.returncode == 0, player.output()


@pytest.mark.parametrize(
    "name", ["talker", "wbag", "cdr_test", "bag_with_topics_and_service_events"]
)
def test_rosbag2_testdata_plays(name, ros_env):
    if not TESTDATA.is_dir():
        pytest.skip(f"rosbag2 fixtures not found at {TESTDATA}")
    proc = subprocess.run(
        [exe("player"), str(TESTDATA / name), "-r", "10"],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert "lateness mean" in out
    if name in ("cdr_test", "bag_with_topics_and_service_events"):
        assert "Skipping topic" in out and "test_msgs" in out  # not installed: warned
    else:
        assert "Skipping topic" not in out


def test_remap_offset_duration_and_loop(rclpy_node, start_process, tmp_path):
    from rclpy.serialization import deserialize_message

    from leaf_interfaces.msg import WindSpeed

    node = rclpy_node
    _rosbags_wind_bag(tmp_path / "rb", n=40, spacing_ns=20_000_000)
    wind = Listener(node, "/gust", WindSpeed)
    player = start_process(
        [
            exe("player"),
            str(tmp_path / "rb"),
            "--remap",
            "/wind:=/gust",
            "--start-offset",
            "0.2",
            "--playback-duration",
            "0.3",
            "-r",
            "2",
            "--loop",
            "-p",
            "--node-name",
            "loopplay",
        ]
    )
    start_when_matched(node, ["/gust"], "loopplay")
    node.spin_until(lambda: len(wind.received) >= 45, 30)  # three passes
    assert player.stop(timeout=20) == 0, player.output()
    speeds = [deserialize_message(d, WindSpeed).speed_mps for _, d in wind.received[:45]]
    # 0.2 s into the bag for 0.3 s: messages 10..24, repeated by --loop
    assert speeds == [float(i) for i in range(10, 25)] * 3
    assert node.count_publishers("/wind") == 0


class FakeWallClock:
    """The player's wall clock in a test: sleep advances it by exactly what was asked."""

    def __init__(self, t0: float = 1000.0) -> None:
        self.t = t0

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.t += seconds


class PublishLog:
    def __init__(self, clock: FakeWallClock) -> None:
        self.clock, self.times = clock, []

    def publish(self, data) -> None:
        self.times.append(self.clock.now())


@pytest.mark.parametrize(
    "rate, delay, spacing_s", [(1.0, 0.0, 0.020), (2.0, 0.5, 0.010), (0.5, 0.0, 0.040)]
)
def test_player_schedule_with_an_injected_clock(tmp_path, rate, delay, spacing_s):
    """The schedule itself, not a wall-clock measurement: with a clock that only advances
    when the player sleeps, message k goes out exactly (log_time_k - log_time_0) / rate after
    the delay, whatever the machine's load."""
    import rclpy

    from leaf_bag.options import PlayOptions
    from leaf_bag.player_node import Player
    from leaf_bag.reader import BagReader

    _rosbags_wind_bag(tmp_path / "rb", n=40, spacing_ns=20_000_000)
    clock = FakeWallClock()
    rclpy.init()
    try:
        opts = PlayOptions(
            bag_path=str(tmp_path / "rb"), rate=rate, delay=delay, node_name="schedule_probe"
        )
        player = Player(opts, BagReader(opts.bag_path), now=clock.now, sleep=clock.sleep)
        log = PublishLog(clock)
        player._pubs = {"/wind": log}  # the schedule, without DDS in between
        t_start = clock.now()
        player.play()  # in this thread: returns at the end of the bag
        player.destroy_node()
    finally:
        rclpy.try_shutdown()
    assert len(log.times) == 40
    expected = [t_start + delay + k * spacing_s for k in range(40)]
    # bag time is integer ns (truncated): each send is within 1 ns of bag time of its moment,
    # i.e. 1e-9 / rate s of wall time, plus float round-off of a 1000 s clock (~1e-13)
    assert log.times == pytest.approx(expected, abs=1.01e-9 / rate)
    assert player.lateness.summary()["max_ms"] == pytest.approx(0.0, abs=1e-6)
