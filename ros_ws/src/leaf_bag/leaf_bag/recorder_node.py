"""Recorder node (``ros2 bag record``, ``ros2 run leaf_lab recorder``): raw topics into a bag.

Subscribes with ``raw=True`` (CDR bytes, never deserialized) and message info: log_time is the
middleware's reception time (the node clock under ``use_sim_time``), publish_time the source
time, publication sequence numbers feed the loss accounting. Topics are discovered every
``polling_interval_ms``; the subscription QoS adapts to the publishers as rosbag2's does.
Services ``~/pause``, ``~/resume``, ``~/split_bagfile`` (std_srvs/Trigger). Messages are taken
by the intake thread (leaf_bag/intake.py), not by the executor, which serves the rest.
"""

from __future__ import annotations

import sys
import time
from functools import partial

from rclpy.clock import Clock as RosClock
from rclpy.clock_type import ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_policy_name_from_kind
from std_srvs.srv import Trigger

from leaf_bag import bag_ros, loss, msgdef, qos
from leaf_bag.errors import BagError
from leaf_bag.intake import DRAIN, RECORDER_COALESCE_S, Intake, IntakeGroup
from leaf_bag.metadata import TopicInfo
from leaf_bag.options import RecordOptions, TopicFilter
from leaf_bag.writer import BagWriter
from leaf_common.node.main import run_node
from leaf_common.node.spec import executor_param

# rclpy 7.1's EventsExecutor fails on a callback that takes the message info (SystemError:
# null argument to internal routine, leaf_common/node/spin.py) and ignores callback groups:
# this node runs single_threaded, which only serves its services, timers and QoS events (the
# recorded messages, with their reception/source times and sequence numbers, are taken by the
# intake thread)
_FULL_CHECK_POLLS = 10  # every publisher's QoS looked at (1 s at the default 100 ms polling)
_EXECUTOR = {
    "executor": executor_param(
        "single_threaded", why="the recorder's callbacks take the message info"
    )
}


class _Sub:
    """One recording subscription and the QoS it requested."""

    __slots__ = ("topic", "request", "sub")

    def __init__(self, topic: str, request: dict) -> None:
        self.topic, self.request, self.sub = topic, request, None


class Recorder(Node):
    def __init__(
        self,
        opts: RecordOptions,
        context=None,
        *,
        intake_thread: bool = True,
        coalesce_s: float = RECORDER_COALESCE_S,
    ) -> None:
        """``intake_thread=False``: the messages are taken in executor callbacks instead (the
        way before the intake thread; bench/bags.py's baseline); ``coalesce_s``: the intake
        thread's sleep after a wake-up (leaf_bag/intake.py; 0 = none, bench/bags.py's
        baseline)."""
        super().__init__(
            opts.node_name,
            context=context,
            parameter_overrides=[Parameter("use_sim_time", value=opts.use_sim_time)],
        )
        self.opts = bag_ros.declare_options(
            self, opts, "record", skip=("use_sim_time", "node_name"), extra=_EXECUTOR
        )
        o = self.opts
        self._filter = TopicFilter(
            o.all_topics,
            o.topics,
            o.regex,
            o.exclude_regex,
            o.exclude_topics,
            o.include_hidden_topics,
        )
        self._sim_time = bool(self.get_parameter("use_sim_time").value)
        custom = dict(kv.split("=", 1) for kv in o.custom_data)
        self.writer = BagWriter(
            o.output,
            compression=o.compression,
            chunk_size=o.chunk_size,
            max_bag_size=o.max_bag_size,
            max_bag_duration_s=o.max_bag_duration,
            flush_interval_s=o.flush_interval_s,
            custom_data=custom,
        )
        self.paused = o.start_paused
        self.losses: dict[str, loss.TopicLoss] = {}
        self._subs: dict[str, _Sub] = {}
        self._retiring: list[tuple[_Sub, int, float]] = []  # replaced, publishers, since
        self._seen: dict[str, set] = {}  # topic -> samples recorded while re-adapting
        self._pub_counts: dict[str, int] = {}
        self._pubs_checked: dict[str, int] = {}  # publisher count at the last look at their QoS
        self._recheck: set[str] = set()  # topics whose publishers to look at at the next poll
        self._polls = 0
        self._skipped: dict[str, str] = {}
        self.before_clock = 0
        self._gaps_since_log: dict[str, int] = {}
        self._last_gap_log = 0.0
        self._intake = Intake(self.context, self._record, coalesce_s) if intake_thread else None
        self._group = IntakeGroup() if intake_thread else None
        for name, cb in (
            ("pause", self._pause),
            ("resume", self._resume),
            ("split_bagfile", self._split),
        ):
            self.create_service(Trigger, f"~/{name}", cb)
        # Steady-clock timers: under use_sim_time, ROS-time timers stop when /clock does, and
        # discovery and the flush guarantee must not.
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(o.polling_interval_ms / 1000.0, self._discover, clock=steady)
        self.create_timer(min(0.25, o.flush_interval_s / 2), self._flush_tick, clock=steady)
        self.get_logger().info(f"Recording to {o.output} ({'paused' if self.paused else 'live'})")
        try:
            self._discover()
        except Exception:
            self.writer.close()  # never leave a half-open bag behind
            raise
        if self._intake is not None:
            self._intake.start()

    def _discover(self) -> None:
        """One discovery poll: subscribe to new published topics, re-adapt where needed.

        A recorded topic's publishers (their QoS profiles: ~100 us of rclpy per topic) are
        looked at again only when their count changed, when a publisher offered incompatible
        QoS (the subscription's event), and every ``_FULL_CHECK_POLLS``-th poll."""
        self._polls += 1
        full = self._polls % _FULL_CHECK_POLLS == 0
        recheck, self._recheck = self._recheck, set()  # the intake thread adds to it
        for name, types in self.get_topic_names_and_types():
            if name in self._skipped or not self._filter(name):
                continue
            count = self.count_publishers(name)
            if name in self._subs:
                if count == self._pubs_checked.get(name) and not full and name not in recheck:
                    continue
                self._pubs_checked[name] = count
                infos = self.get_publishers_info_by_topic(name)
                self._pub_counts[name] = max(1, len(infos))
                self._readapt(name, infos)
            elif count or self.opts.include_unpublished_topics:
                # As rosbag2: a topic known only from its subscribers waits for a publisher,
                # whose QoS the subscription must match.
                self._pubs_checked[name] = count
                self._subscribe(name, types, self.get_publishers_info_by_topic(name))
        self._retire()

    def _subscribe(self, name: str, types: list[str], infos: list) -> None:
        if len(types) != 1:
            self._skip(name, f"several types {types}")
            return
        type_name = types[0]
        try:
            cls = bag_ros.message_class(type_name)
        except BagError as exc:
            self._skip(name, str(exc))
            return
        offered = [bag_ros.profile_to_dict(i.qos_profile) for i in infos]
        hashes = {str(i.topic_type_hash) for i in infos} - {""}
        hashes = {h for h in hashes if h.startswith("RIHS01_")}  # unset hashes print otherwise
        topic = TopicInfo(
            name=name,
            type=type_name,
            offered_qos_profiles=offered,
            type_description_hash=hashes.pop() if len(hashes) == 1 else "",
        )
        try:
            topic.schema_text = msgdef.message_definition(type_name)
            topic.schema_encoding = msgdef.ENCODING
        except BagError as exc:
            self.get_logger().warning(f"{name}: recorded without schema: {exc}")
        self.writer.add_topic(topic)
        self.losses[name] = loss.TopicLoss()
        self._pub_counts[name] = max(1, len(infos))
        self._subs[name] = self._create(name, cls, offered)

    def _create(self, name: str, cls: type, offered: list[dict]) -> _Sub:
        request = qos.adapt_request(offered, self.opts.queue_depth)
        entry = _Sub(name, request)
        events = SubscriptionEventCallbacks(
            message_lost=partial(self._lost, name),
            incompatible_qos=partial(self._incompatible, name),
        )
        entry.sub = self.create_subscription(
            cls,
            name,
            partial(self._on_message, entry),
            bag_ros.dict_to_profile(request),
            raw=True,
            event_callbacks=events,
            callback_group=self._group,
        )
        if self._intake is not None:
            self._intake.add(entry.sub, name)
        self.get_logger().info(
            f"Subscribed to topic '{name}' ({cls.__name__}, "
            f"{request['reliability']}, {request['durability']})"
        )
        return entry

    def _readapt(self, name: str, infos: list) -> None:
        """Never hold a subscription that a live publisher cannot match: re-subscribe with the
        QoS adapted to every publisher now offering (rosbag2 only warns here and loses that
        publisher). Both subscriptions run until the new one has matched every publisher;
        samples the two deliver twice are recorded once."""
        entry = self._subs[name]
        offered = [bag_ros.profile_to_dict(i.qos_profile) for i in infos]
        why = qos.incompatible(entry.request, offered)
        if not why:
            return
        self.get_logger().info(
            f"{name}: a new publisher needs another {' and '.join(why)}; "
            "re-subscribing with QoS adapted to all publishers"
        )
        self.writer.add_offered_profiles(name, offered)
        # de-duplicating before the new subscription exists: the intake thread takes from it
        # as soon as it is created
        self._seen.setdefault(name, set())
        new = self._create(name, entry.sub.msg_type, offered)
        self._subs[name] = new
        self._retiring.append((entry, len(infos), time.monotonic()))

    def _retire(self) -> None:
        """Destroy replaced subscriptions once their successor matches every publisher (at
        the latest after 5 s), and stop de-duplicating a while after."""
        now = time.monotonic()
        keep = []
        for entry, publishers, since in self._retiring:
            if entry.sub is None:
                if now - since < 1.0:
                    keep.append((entry, publishers, since))  # de-duplicating a while longer
                elif not any(e.topic == entry.topic for e, _, _ in keep):
                    self._seen.pop(entry.topic, None)
                continue
            successor = self._subs[entry.topic].sub
            if successor.get_publisher_count() >= publishers or now - since > 5.0:
                if self._intake is not None:
                    self._intake.remove(entry.sub)
                self.destroy_subscription(entry.sub)
                entry.sub = None
                since = now
            keep.append((entry, publishers, since))
        self._retiring = keep

    def _skip(self, name: str, why: str) -> None:
        self._skipped[name] = why
        self.get_logger().warning(f"Not recording {name}: {why}")

    def _on_message(self, entry: _Sub, data: bytes, info: dict) -> None:
        """The executor's callback (only without the intake thread)."""
        topic = entry.topic
        record = self._record
        record(topic, data, info)
        # Take what is already queued on this subscription here: a round trip through the
        # executor costs ~100 us per message (wait set, task), more than the rest of recording
        # a message; bounded so that services and timers still get their turn.
        sub = entry.sub
        if sub is None:
            return
        handle, cls = sub.handle, sub.msg_type
        with handle:
            for _ in range(DRAIN):
                taken = handle.take_message(cls, True)
                if taken is None:
                    return
                record(topic, taken[0], taken[1])

    def _record(self, topic: str, data: bytes, info: dict) -> None:
        if self.paused:
            return
        seen = self._seen.get(topic) if self._seen else None
        if seen is not None:  # two subscriptions while re-adapting: each sample once
            key = (info["source_timestamp"], info["publication_sequence_number"])
            if key in seen:
                return
            seen.add(key)
        if self._sim_time:
            log_time = self.get_clock().now().nanoseconds
            if log_time == 0:  # as rosbag2: nothing is written before the first /clock
                self.before_clock += 1
                return
        else:
            log_time = info["received_timestamp"]
        self.writer.write(topic, data, log_time, info["source_timestamp"])
        # counted once written: the counts logged at close are the counts in the bag
        gap = self.losses[topic].observe(
            info["publication_sequence_number"], self._pub_counts[topic]
        )
        if gap:
            self._log_gap(topic, gap)

    def _log_gap(self, topic: str, gap: int) -> None:
        self._gaps_since_log[topic] = self._gaps_since_log.get(topic, 0) + gap
        now = time.monotonic()
        if now - self._last_gap_log >= 1.0:  # our own throttle: rclpy's costs a realpath
            self._last_gap_log = now
            for name, n in self._gaps_since_log.items():
                self.get_logger().warning(f"{name}: {n} message(s) lost (sequence gaps)")
            self._gaps_since_log.clear()

    def _lost(self, topic: str, event) -> None:
        self.losses[topic].middleware_lost = int(event.total_count)

    def _incompatible(self, topic: str, event) -> None:
        # as rosbag2: a publisher that appeared later with QoS our subscription cannot match
        # (and unlike rosbag2 re-adapted to at the next poll)
        self._recheck.add(topic)
        policy = qos_policy_name_from_kind(event.last_policy_kind)
        self.get_logger().warning(
            f"{topic}: a publisher offers QoS incompatible with the "
            f"recording subscription ({policy}); its messages are not "
            "recorded until the subscription is re-adapted"
        )

    def _pause(self, request, response):
        self.paused, response.success, response.message = True, True, "paused"
        return response

    def _resume(self, request, response):
        for t in self.losses.values():
            t.restart()  # messages skipped while paused are not losses
        self.paused, response.success, response.message = False, True, "recording"
        return response

    def _split(self, request, response):
        self.update_custom_data()
        response.message = f"now writing {self.writer.split()}"
        response.success = True
        return response

    def update_custom_data(self) -> None:
        """Loss figures into the metadata (written with it at every flush)."""
        self.writer.set_custom_data(loss.CUSTOM_DATA_KEY, loss.to_custom_data(self.losses))
        if self.before_clock:
            self.writer.set_custom_data("leaf_lab.before_first_clock", str(self.before_clock))

    def _flush_tick(self) -> None:
        if self._intake is not None and self._intake.error is not None:
            raise self._intake.error  # run_node reports it (a BagError: one line)
        if self.writer.flush_due():
            self.update_custom_data()
            self.writer.flush_if_due()

    def on_shutdown(self) -> None:
        if not self.close():
            raise SystemExit(1)

    def close(self) -> bool:
        """Close the bag and log what it holds; never raises (False if closing failed)."""
        log = self.get_logger()
        if not self._stop_intake():
            log.error("the intake thread did not stop within 5 s; closing the bag anyway")
        try:
            self.update_custom_data()
            meta = self.writer.close()
        except Exception as exc:  # noqa: BLE001 - the close path must report, not raise
            log.error(
                f"Closing {self.opts.output} failed: {type(exc).__name__}: {exc}; "
                f"`ros2 bag reindex {self.opts.output}` recovers what was flushed"
            )
            return False
        stored = {t.name: t.message_count for t in meta.topics}
        for name, t in sorted(self.losses.items()):
            text = (
                f"{name}: {stored.get(name, 0)} recorded, {t.sequence_gaps} missing by "
                f"sequence, {t.middleware_lost} reported lost by the middleware"
            )
            # one call site per severity: rclpy refuses a call site that changes severity
            if t.sequence_gaps or t.middleware_lost:
                log.warning(text)
            else:
                log.info(text)
        log.info(
            f"Closed {self.opts.output}: {meta.message_count} messages in "
            f"{len(meta.files)} file(s)"
        )
        return True

    def _stop_intake(self) -> bool:
        # before the bag closes: every message taken is written and counted
        return self._intake is None or self._intake.stop()

    def destroy_node(self) -> None:
        self._stop_intake()  # never destroy a subscription the thread is waiting on
        super().destroy_node()


def run_recorder(opts: RecordOptions, ros_args: list[str] | None = None) -> int:
    """Record until SIGINT/SIGTERM (leaf_common's run_node: the signal only ends the spin, so no
    message is counted and not written); the bag is always closed, a second signal waits for
    it. Returns the exit code; a BagError goes to the caller (``ros2 bag record: error:``)."""
    return run_node(
        lambda: Recorder(opts),
        ["recorder", *(ros_args or [])],
        name="recorder",
        reraise=(BagError,),
    )


def main(argv: list[str] | None = None) -> None:
    """``ros2 run leaf_lab recorder [flags of ros2 bag record] [--ros-args ...]``."""
    from leaf_bag.cli import main as cli_main

    # Not rclpy's remove_ros_args: it would also swallow the OLD:=NEW values of --remap.
    args = list(sys.argv[1:] if argv is None else argv[1:])
    sys.exit(cli_main(["record", *args]))


if __name__ == "__main__":
    main()
