"""Player node (``ros2 bag play``, ``ros2 run leaf_lab player``): a bag back onto its topics.

Publishes the stored CDR bytes (never decoded) with the publisher QoS rosbag2 would use
(recorded ``offered_qos_profiles``, or an override file), timed by log_time at ``rate``.
``--clock`` publishes /clock from before the first message to the end. Services ``~/pause``,
``~/resume`` (std_srvs/Trigger) and ``~/set_rate`` (leaf_interfaces/SetRate). The player
measures how late it published each message and reports it (log and /diagnostics).
"""

from __future__ import annotations

import itertools
import sys
import threading
import time
from collections.abc import Callable

import yaml
from rclpy.clock import Clock as RosClock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from leaf_bag import bag_ros, qos
from leaf_bag.errors import BagError
from leaf_bag.info import SERVICE_EVENT_SUFFIX
from leaf_bag.options import PlayOptions, TopicFilter
from leaf_bag.playback import LatenessStats, PlaybackClock
from leaf_bag.reader import BagReader
from leaf_common import topics as suite_topics
from leaf_common.node.diagnostics import Diagnostics
from leaf_common.node.main import run_node
from leaf_interfaces.srv import SetRate


def _overrides(path: str) -> dict[str, dict]:
    if not path:
        return {}
    try:
        data = yaml.safe_load(open(path)) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise BagError(f"{path}: cannot read QoS overrides ({exc})") from None
    if not isinstance(data, dict):
        raise BagError(f"{path}: QoS overrides must map topic names to profiles")
    return {t: qos.normalize(p, f"{path}: {t}") for t, p in data.items()}


class Player(Node):
    def __init__(
        self,
        opts: PlayOptions,
        reader: BagReader,
        now: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] | None = None,
    ) -> None:
        """``now``/``sleep``: the wall clock of the schedule (tests inject a fake one)."""
        super().__init__(opts.node_name)
        opts = bag_ros.declare_options(self, opts, "play", skip=("node_name", "bag_path"))
        self.opts, self.reader = opts, reader
        self._now = now
        self.playback = PlaybackClock(opts.rate, paused=opts.start_paused, now=now, sleep=sleep)
        self.lateness = LatenessStats()
        self.done = threading.Event()
        remaps = dict(r.split(":=", 1) for r in opts.remap)
        keep = TopicFilter(
            not (opts.topics or opts.regex),
            opts.topics,
            opts.regex,
            opts.exclude_regex,
            opts.exclude_topics,
            include_hidden=True,
        )
        overrides = _overrides(opts.qos_profile_overrides_path)
        self._pubs = {}
        for t in reader.metadata.topics:
            if not keep(t.name) or t.name.endswith(SERVICE_EVENT_SUFFIX):
                continue
            if opts.clock_hz and t.name == "/clock":
                continue  # rosbag2: --clock replaces the bag's own /clock
            try:
                cls = bag_ros.message_class(t.type)
            except BagError as exc:
                self.get_logger().warning(
                    f"Skipping topic {t.name} ({t.message_count} messages): {exc}"
                )
                continue
            profile = overrides.get(t.name) or qos.adapt_offer(t.offered_qos_profiles)
            self._pubs[t.name] = self.create_publisher(
                cls, remaps.get(t.name, t.name), bag_ros.dict_to_profile(profile)
            )
        self._clock_pub = None
        if opts.clock_hz:
            self._clock_pub = self.create_publisher(
                Clock,
                suite_topics.CLOCK,
                QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE),
            )
        self.create_service(Trigger, "~/pause", self._pause)
        self.create_service(Trigger, "~/resume", self._resume)
        self.create_service(SetRate, "~/set_rate", self._set_rate)
        self._diag = Diagnostics(self, "leaf_bag")
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0, self._report, clock=steady)
        self.create_timer(0.1, self._end_when_done, clock=steady)
        self._next_clock = 0.0
        self._worker = threading.Thread(target=self.play, name="playback", daemon=True)

    def start(self) -> Player:
        self._worker.start()
        return self

    def _end_when_done(self) -> None:
        if self.done.is_set():
            raise SystemExit(0)  # run_node: the playback ended, shut down

    def on_shutdown(self) -> None:
        # also on a signal arriving just as playback ended: the summary is not cut short
        self.done.set()
        self.playback.resume()  # wake the playback thread
        self._worker.join(timeout=5.0)
        self.get_logger().info(f"Playback of {self.opts.bag_path}: {self.lateness.text()}")

    # -- services ---------------------------------------------------------------------------

    def _pause(self, request, response):
        self.playback.pause()
        response.success, response.message = True, "paused"
        return response

    def _resume(self, request, response):
        self.playback.resume()
        response.success, response.message = True, "playing"
        return response

    def _set_rate(self, request, response):
        try:
            self.playback.set_rate(request.rate)
            response.success, response.message = True, f"rate {request.rate}"
        except BagError as exc:
            response.success, response.message = False, str(exc)
        return response

    def _report(self) -> None:
        values = {k: f"{v:.3f}" for k, v in self.lateness.summary().items()}
        values["rate"] = self.playback.rate
        self._diag.publish("ok", "paused" if self.playback.paused else "playing", values)

    # -- playback (own thread; the executor serves the services meanwhile) -------------------

    def _tick_clock(self, force: bool = False) -> None:
        if self._clock_pub is None:
            return
        now = self._now()
        if force or now >= self._next_clock:
            ns = self.playback.bag_now()
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
            self._clock_pub.publish(msg)
            self._next_clock = now + 1.0 / self.opts.clock_hz

    def _sleep_until(self, wall_deadline: float | None, bag_ns: int | None) -> bool:
        """Wait (publishing /clock) for a wall deadline or a bag time; False when stopping."""
        while not self.done.is_set():
            if bag_ns is not None:
                wait = self.playback.wall_until(bag_ns)
            else:
                wait = wall_deadline - self._now()
            if wait <= 0:
                return True
            if self._clock_pub is not None:
                wait = min(wait, max(0.0, self._next_clock - self._now()))
            self.playback.wait(min(wait, 0.1))
            self._tick_clock()
        return False

    def play(self) -> None:
        o, meta = self.opts, self.reader.metadata
        start = meta.starting_time_ns + int(o.start_offset * 1e9)
        end = start + int(o.playback_duration * 1e9) if o.playback_duration >= 0 else None
        topics = sorted(self._pubs)
        try:
            while not self.done.is_set():
                self.playback.start(start)
                self._tick_clock(force=True)  # /clock before any message
                if o.delay > 0 and not self._sleep_until(self._now() + o.delay, None):
                    return
                # Open the files and read the first chunk before the schedule starts, or the
                # first message is late by the time that takes (tens of ms).
                stream = self.reader.messages(topics=topics, start_ns=start, end_ns=end)
                first = next(stream, None)
                if first is None:
                    self.get_logger().warning(
                        f"{self.opts.bag_path}: no messages to play in "
                        "the selected topics and time range"
                    )
                    return
                self.playback.start(start)
                for msg in itertools.chain([first] if first else [], stream):
                    if not self._sleep_until(None, msg.log_time_ns):
                        return
                    late = -self.playback.wall_until(msg.log_time_ns)
                    self._pubs[msg.topic].publish(msg.data)
                    self.lateness.add(late)
                    self._tick_clock()
                if not o.loop:
                    return
        finally:
            self.done.set()


def run_player(opts: PlayOptions, ros_args: list[str] | None = None) -> int:
    """Play until the end (or SIGINT/SIGTERM, leaf_common's run_node). Returns the exit code;
    a BagError goes to the caller (``ros2 bag play: error:``)."""
    reader = BagReader(opts.bag_path)  # bad bags fail before ROS starts
    for problem in reader.problems:
        print(f"[WARN] {problem}", file=sys.stderr)
    return run_node(
        lambda: Player(opts, reader).start(),
        ["player", *(ros_args or [])],
        name="player",
        reraise=(BagError,),
    )


def main(argv: list[str] | None = None) -> None:
    """``ros2 run leaf_lab player [flags of ros2 bag play] [--ros-args ...]``."""
    from leaf_bag.cli import main as cli_main

    # Not rclpy's remove_ros_args: it would also swallow the OLD:=NEW values of --remap.
    args = list(sys.argv[1:] if argv is None else argv[1:])
    sys.exit(cli_main(["play", *args]))


if __name__ == "__main__":
    main()
