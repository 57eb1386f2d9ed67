"""compare_node: live model-vs-measurement comparison (leaf_lab).

Subscribes /model/state, /model/contacts, /tracking/leaves, /electrometer/events and
/electrometer/samples; publishes leaf_interfaces/ComparisonMetrics on /compare/metrics at
`rate_hz` over a sliding window of `window_s`, and its configuration (JSON, std_msgs/String,
latched) on /compare/config, which the recorder keeps so that `analyze` recomputes with the same
settings; writes the summary into `output_dir` when it stops.
The computation is leaf_lab.compare (the same code `analyze` runs offline on a bag).
"""

from __future__ import annotations

import json
import math
import threading
import time

import numpy as np
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from leaf_bag.intake import Intake as IntakeThread
from leaf_bag.intake import IntakeGroup
from leaf_common import topics
from leaf_common.node import qos
from leaf_common.node.diagnostics import Diagnostics
from leaf_common.node.main import run_node
from leaf_common.node.params import declare_params
from leaf_common.node.spec import Param, ParamTable, executor_param
from leaf_common.teng import TengCircuit, TengParams
from leaf_interfaces.msg import (
    ComparisonMetrics,
    ContactEvent,
    HybridState,
    SampleBlock,
    TrackedLeaves,
)
from leaf_lab.compare import ingest
from leaf_lab.compare.config import BOUNDS, CHOICES, DESCRIPTIONS, CompareConfig, field_names
from leaf_lab.compare.data import CompareData
from leaf_lab.compare.errors import CompareError
from leaf_lab.compare.intake import INTAKE_TOPIC, Intake, cdr_stamp_ns
from leaf_lab.compare.summary import preload_plotting, write_summary
from leaf_lab.compare.window import (
    ELECTROMETER_STALE_S,
    MESSAGE_FIELDS,
    WindowMetrics,
    compute_window,
    context,
    electrical_end,
    electrometer_state,
    window_end,
)

# Deep queues: tracking arrives at up to ~900 fps and a window must not lose samples.
# 60 s of the 500 Hz model: a starved compare_node (seen 4+ s behind on the loaded rig, where
# the 2 s of qos.DEEP_INPUT lost 79 % of the model states) catches up instead of losing samples,
# so its windows and whole run are computed from what the recorder has (analyze's input)
QOS = QoSProfile(depth=30000)
DRAIN_S = 15.0  # at the stop, the queued messages are taken before the summary, for up to this
DRAIN_QUIET_S = 0.3  # ... until nothing more arrived for this long
# /compare/config: latched, so that a recorder (or analyze's reader) that comes later gets it
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
CONFIG_TOPIC = "/compare/config"
MODEL_ELECTRICAL = "/model/electrical"  # leaf_sim sim_node's predicted TENG output
# a window published more than this long after its end (node clock) is reported as behind
BEHIND_WARN_S = 1.0
# at most this share of the node's time goes to windows: a tick that took c seconds is followed
# by none for c * (1 / share - 1), so the inputs are still taken when a window costs more than
# the rate allows (a loaded machine, a long window) and the node does not fall behind them
TICK_SHARE = 0.5
# /compare/intake (its counts, for a recorder; the final one at the stop) and /diagnostics are
# published at most this often, not with every window: at the bench's 20 windows/s the two
# (the counts asking the graph for each input's publishers) took a fifth of the tick's time.
# /diagnostics goes out at once when its level, the electrometer's state, the late events or
# the ticks left out (TICK_SHARE) change.
INTAKE_PERIOD_S = 1.0
DIAG_PERIOD_S = 0.5
# after a wake-up the intake thread waits this long and then takes what every input has (one
# turn for a burst of states, frames and blocks instead of a wake-up per message; leaf_bag
# intake's coalesce_s, the recorder's is 10 ms): at most this much later in a window, against a
# metric latency of ~60 ms
INTAKE_COALESCE_S = 0.005


def config_json(cfg: CompareConfig, quantity: str) -> str:
    """The comparison's configuration as analyze reads it back (leaf_lab.analyze)."""
    return json.dumps(dict(cfg.__dict__, electrical_quantity=quantity), sort_keys=True)


def parameter_table() -> ParamTable:
    """The comparison's fields (compare/config.py: bounds, choices, descriptions, the same
    table analyze's command line uses) plus the node's own output parameters."""
    default = CompareConfig()
    params = {}
    for name in field_names():
        if name in BOUNDS:
            lo, hi, desc = BOUNDS[name]
            params[name] = Param(float(getattr(default, name)), desc, lo, hi, dynamic=True)
        else:
            params[name] = Param(
                getattr(default, name), DESCRIPTIONS[name], choices=CHOICES[name], dynamic=True
            )
    params["output_dir"] = Param(
        "", "folder for summary.json/.md and figures when the node stops ('' = none)", dynamic=True
    )
    params["label"] = Param("live comparison", "title of the summary", dynamic=True)
    params["electrical_quantity"] = Param(
        "voltage",
        "SampleBlock quantity plotted against the separation",
        choices=("voltage", "current", "charge"),
        dynamic=True,
    )
    # the inputs are taken by an intake thread (their message info for the loss accounting);
    # rclpy 7.1's EventsExecutor ignores the callback group that keeps the executor from them
    # (leaf_common/node/spin.py) and would take them too
    params["executor"] = executor_param(
        "single_threaded", why="an intake thread takes its subscriptions' messages"
    )
    return ParamTable("compare_node", params)


def _config(values: dict) -> CompareConfig:
    """The comparison the values describe; CompareError (naming the field) if they do not
    fit together (freq_min_hz < freq_max_hz)."""
    return CompareConfig(**{n: values[n] for n in field_names()})


def _check_config(values: dict) -> None:
    _config(values)


def metrics_to_msg(m: WindowMetrics, msg: ComparisonMetrics | None = None) -> ComparisonMetrics:
    """The window as a message; into `msg` when given (the node reuses one: a new message's
    constructor sets and checks every field once more, a third of this function's time)."""
    msg = ComparisonMetrics() if msg is None else msg
    ns = round(m.t_end_s * 1e9)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    msg.header.frame_id = "compare"
    for name in MESSAGE_FIELDS:
        setattr(msg, name, getattr(m, name))
    return msg


class CompareNode(Node):
    def __init__(self) -> None:
        super().__init__("compare_node")
        self.p = declare_params(
            self, parameter_table(), validate=_check_config, on_change=self._apply
        )
        self.cfg = _config(self.p.values)
        # load the TENG kernel (numba) and matplotlib now: on a loaded machine doing it while
        # the summary is written at the stop took long enough for the launcher to kill the node
        TengCircuit(TengParams(), 1e-3).step(np.zeros(4))
        if self.p["output_dir"]:
            preload_plotting()
        self.data = CompareData()
        self.windows: list[WindowMetrics] = []
        self._last_end = -math.inf
        # per published window: node clock minus window end [s], and the tick's compute time [s]
        self.behind_s: list[float] = []
        self.compute_s: list[float] = []
        self.skipped_ticks = 0  # ticks left out to keep TICK_SHARE
        self.electrical_lag_s: list[float] = []  # per published window with electrical terms
        self._electrometer_said = "none"  # the electrometer state last said on the console
        self._next_tick = -math.inf  # perf_counter time before which a tick is left out
        self._intake_at = -math.inf  # monotonic time of the last /compare/intake
        self._diag_at, self._diag_said = -math.inf, None  # ... of /diagnostics, and what it said
        d = self.data
        self.received = 0  # messages taken (the stop's drain watches it)
        subs = (
            # /model/state (500 Hz) raw: its fields read from the CDR bytes (compare/raw_state.py)
            (HybridState, topics.MODEL_STATE, lambda m: ingest.add_model_raw(d, m), True),
            (ContactEvent, topics.MODEL_CONTACTS, lambda m: ingest.add_model_contact(d, m), False),
            # /tracking/leaves (100-900 Hz) raw likewise
            (
                TrackedLeaves,
                topics.TRACKING_LEAVES,
                lambda m: ingest.add_tracked_leaves_raw(d, m, self.cfg),
                True,
            ),
            (
                ContactEvent,
                topics.ELECTROMETER_EVENTS,
                lambda m: ingest.add_electrical_event(d, m),
                False,
            ),
            (SampleBlock, MODEL_ELECTRICAL, lambda m: ingest.add_model_electrical(d, m), False),
            (
                SampleBlock,
                topics.ELECTROMETER_SAMPLES,
                lambda m: ingest.add_sample_block(d, m, self.p["electrical_quantity"]),
                False,
            ),
        )
        self.intake = Intake([topic for _, topic, _, _ in subs])
        self._subs: dict = {}
        self._gaps_logged = 0.0  # monotonic time of the last loss warning
        # The inputs are taken by a thread waiting on these subscriptions alone (leaf_bag's
        # recorder intake), not by the executor: its wait set rebuilt per wake-up cost
        # ~250-400 us per message (the 500 Hz model arrives one state at a time), more than
        # taking one; the executor serves the timer, parameters and publishers. The lock keeps
        # the data still while a window is computed.
        self._lock = threading.Lock()
        self._takers: dict = {}
        self._thread = IntakeThread(self.context, self._record, coalesce_s=INTAKE_COALESCE_S)
        group = IntakeGroup()
        for cls, topic, take, raw in subs:
            events = SubscriptionEventCallbacks(
                message_lost=lambda e, t=topic: self.intake.middleware_lost(t, e.total_count)
            )
            self._subs[topic] = self.create_subscription(
                cls,
                topic,
                lambda _msg: None,  # never called: the group keeps them from the executor
                QOS,
                raw=True,
                event_callbacks=events,
                callback_group=group,
            )
            self._takers[topic] = (None if raw else cls, self._counted(topic, take))
            self._thread.add(self._subs[topic], topic)
        self._pub = self.create_publisher(ComparisonMetrics, topics.COMPARE_METRICS, qos.METRICS)
        self._metrics_msg = ComparisonMetrics()
        self._config_pub = self.create_publisher(String, CONFIG_TOPIC, LATCHED)
        self._intake_pub = self.create_publisher(String, INTAKE_TOPIC, LATCHED)
        self._publish_config()
        self._diag = Diagnostics(self, "leaf_lab")
        self._timer = self.create_timer(1.0 / self.cfg.rate_hz, self._tick)
        self._thread.start()

    def _counted(self, topic: str, take):
        intake = self.intake

        def one(msg, info) -> None:
            self.received += 1
            if isinstance(msg, bytes):  # the raw /model/state and /tracking/leaves
                stamp = cdr_stamp_ns(msg)
            else:
                stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if intake.observe(topic, info, stamp):
                self._warn_lost()
            try:
                take(msg)
            except CompareError as e:  # bytes that are not their message: counted, said once
                intake.bad[topic] += 1
                if intake.bad[topic] == 1:
                    self.get_logger().warning(f"{topic}: message not taken: {e}")

        return one

    def _record(self, topic: str, data: bytes, info: dict) -> None:
        """One message taken by the intake thread (its CDR bytes and message info)."""
        cls, one = self._takers[topic]
        msg = data if cls is None else deserialize_message(data, cls)
        with self._lock:
            one(msg, info)

    def _warn_lost(self) -> None:
        now = time.monotonic()
        if now - self._gaps_logged >= 5.0:  # own throttle, as the recorder's
            self._gaps_logged = now
            self.get_logger().warning(
                f"{self.intake.lost()} input message(s) lost so far (sequence gaps / "
                "middleware); the whole run and analyze's recomputation may differ"
            )

    def _apply(self, changes: dict) -> None:
        """After a set was accepted (post-set): the comparison and its timer follow."""
        new = _config(self.p.values)
        if new.rate_hz != self.cfg.rate_hz:
            self._timer.cancel()
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / new.rate_hz, self._tick)
        self.cfg = new
        self._publish_config()

    def _publish_config(self) -> None:
        self._config_pub.publish(String(data=config_json(self.cfg, self.p["electrical_quantity"])))

    def _publish_intake(self, final: bool = False) -> None:
        self.intake.late_electrical_events = self.data.late_electrical_events
        for topic in self.intake.topics:  # TopicLoss tells streams apart by their count
            self.intake.publishers[topic] = max(1, self.count_publishers(topic))
        self._intake_pub.publish(String(data=self.intake.to_json(final)))

    def _tick(self) -> None:
        if self._thread.error is not None:  # the intake thread failed: raised here, said
            raise self._thread.error
        with self._lock:
            self._tick_locked()

    def _tick_locked(self) -> None:
        now = time.monotonic()
        if now - self._intake_at >= INTAKE_PERIOD_S:
            self._intake_at = now
            self._publish_intake()
        # rounded to a stamp so that analyze, reading it back, computes the very same window
        t_end = ingest.round_to_stamp(window_end(self.data, self.cfg))
        if not math.isfinite(t_end) or t_end <= self._last_end:
            return  # no new data since the last window (paused bag, stopped sim)
        c0 = time.perf_counter()
        if c0 < self._next_tick:
            self.skipped_ticks += 1
            return
        self._last_end = t_end
        # the electrical terms end where the electrometer's events are complete (also a stamp)
        t_elec = ingest.round_to_stamp(electrical_end(self.data, t_end))
        m = compute_window(
            self.data,
            t_end,
            self.cfg,
            ctx=context(self.data, self.cfg, self.p["electrical_quantity"]),
            t_end_electrical=t_elec,
        )
        m.lag_s = self.data.measured.span()[1] - t_end
        if math.isfinite(t_elec) and math.isfinite(self.data.electrometer_complete_s):
            # an electrical event arriving stamped before this is late: counted, said
            self.data.electrical_used_end_s = max(self.data.electrical_used_end_s, t_elec)
            self.electrical_lag_s.append(m.electrical_lag_s)
        self.windows.append(m)
        msg = metrics_to_msg(m, self._metrics_msg)  # published (serialized) at once
        self._pub.publish(msg)
        # how far the comparison runs behind the measurement: stamps are acquisition times on
        # the node's clock (the system clock live, /clock in a replay)
        behind = self.get_clock().now().nanoseconds * 1e-9 - t_end
        self.behind_s.append(behind)
        self.compute_s.append(time.perf_counter() - c0)
        self._next_tick = c0 + self.compute_s[-1] / TICK_SHARE
        values = {
            k: getattr(m, k)
            for k in ("agreement_score", "samples_model", "samples_measured", "outcome_source")
        }
        state = electrometer_state(self.data, t_end)
        late = self.data.late_electrical_events
        values.update(
            behind_s=f"{behind:.3f}",
            compute_ms=f"{1e3 * self.compute_s[-1]:.1f}",
            skipped_ticks=self.skipped_ticks,
            lost_inputs=self.intake.lost(),
            electrometer=state,
            electrical_lag_s=f"{m.electrical_lag_s:.3f}",
            late_electrical_events=late,
        )
        level, text = "ok", "comparing"
        if behind > BEHIND_WARN_S:
            level, text = "warn", f"comparing {behind:.1f} s behind the measurement"
        if state == "stale":
            behind_e = t_end - self.data.electrometer_complete_s
            level, text = (
                "warn",
                (
                    f"{text}; electrometer stale: its events are complete only {behind_e:.1f} s "
                    "before the window end, electrical terms NaN"
                ),
            )
        elif state == "waiting":
            text += "; waiting for the electrometer's first complete block: electrical terms NaN"
        if late:
            level, text = "warn", f"{text}; {late} electrical event(s) arrived after their window"
        if state != self._electrometer_said and state in ("stale", "ok"):
            if state == "stale":
                self.get_logger().warning(
                    "electrometer stale (its events complete more than "
                    f"{ELECTROMETER_STALE_S:g} s before the window end): electrical terms NaN"
                )
            elif self._electrometer_said == "stale":
                self.get_logger().info("electrometer back: electrical terms computed again")
            self._electrometer_said = state
        # not the text (it holds the seconds behind); ticks left out are said at once
        said = (level, state, late, self.skipped_ticks)
        if said != self._diag_said or now - self._diag_at >= DIAG_PERIOD_S:
            self._diag_at, self._diag_said = now, said
            self._diag.publish(level, text, values, stamp=msg.header.stamp)

    def live_figures(self) -> dict:
        """The live node's own timing over the run, for the summary (summary.json "live")."""

        def stats(x: list[float]) -> dict:
            if not x:
                return {"p50": None, "p95": None, "max": None}
            a = np.asarray(x)
            return {
                "p50": float(np.median(a)),
                "p95": float(np.percentile(a, 95)),
                "max": float(a.max()),
            }

        return {
            "windows": len(self.behind_s),
            "behind_s": stats(self.behind_s),
            "compute_s": stats(self.compute_s),
            "behind_warn_s": BEHIND_WARN_S,
            # T - T_e of the windows with electrical terms, and the electrical events that
            # arrived stamped before an electrical window end already published
            "electrical_lag_s": stats(self.electrical_lag_s),
            "late_electrical_events": self.data.late_electrical_events,
            "skipped_ticks": self.skipped_ticks,
            "tick_share": TICK_SHARE,
            # per input topic: messages taken, lost by sequence gaps / middleware, unreadable
            "inputs": self.intake.as_dict(),
            "lost_inputs": self.intake.lost(),
            "model_invalid_states": self.data.model_invalid_states,
        }

    def write_summary(self) -> dict | None:
        out = self.p["output_dir"]
        if not out:
            return None
        return write_summary(
            out,
            self.data,
            self.cfg,
            self.windows,
            self.p["label"],
            quantity=self.p["electrical_quantity"],
            extra={"live": self.live_figures()},
        )

    def _drain(self) -> int:
        """Let the intake thread take what is still queued (a node behind its inputs holds
        seconds of them when the stop comes), so that the whole run is computed from every
        message it was sent; then stop it."""
        self._timer.cancel()  # no window is computed while draining
        n0 = last = self.received
        t_end = time.monotonic() + DRAIN_S
        quiet_since = time.monotonic()
        while time.monotonic() < t_end and time.monotonic() - quiet_since < DRAIN_QUIET_S:
            time.sleep(0.05)
            if self.received != last:
                quiet_since, last = time.monotonic(), self.received
        if not self._thread.stop():
            print("compare_node: the intake thread did not stop within 5 s", flush=True)
        if self._thread.error is not None:
            raise self._thread.error
        return self.received - n0

    def destroy_node(self) -> None:
        self._thread.stop()  # before its subscriptions go
        super().destroy_node()

    def _lost_by_topic(self) -> dict[str, int]:
        return {
            t: v.sequence_gaps + v.middleware_lost
            for t, v in self.intake.topics.items()
            if v.sequence_gaps + v.middleware_lost
        }

    def on_shutdown(self) -> None:
        # The summary is written on every stop (a second signal waits for it): it is what the
        # lab keeps from a live run.
        try:
            drained = self._drain()
        except Exception as exc:  # noqa: BLE001 - the summary matters more than the rest
            print(f"compare_node: queued messages not taken at the stop: {exc}", flush=True)
            drained = 0
        if drained:
            print(f"compare_node: {drained} queued message(s) taken at the stop", flush=True)
        try:  # the final counts, for a recorder still running (analyze reads them)
            self._publish_intake(final=True)
        except Exception as exc:  # noqa: BLE001 - the summary matters more than the rest
            print(f"compare_node: final /compare/intake not published: {exc}", flush=True)
        if self.intake.lost():
            print(
                f"compare_node: {self.intake.lost()} input message(s) lost live "
                f"({', '.join(f'{t} {v}' for t, v in self._lost_by_topic().items())}): "
                "summary.json live.inputs",
                flush=True,
            )
        if self.data.late_electrical_events:
            print(
                f"compare_node: {self.data.late_electrical_events} electrical event(s) arrived "
                "after a published window had covered their time (those windows lack them; "
                "analyze has them): summary.json live.late_electrical_events",
                flush=True,
            )
        paths = self.write_summary()
        if paths:
            live = self.live_figures()["behind_s"]
            behind = (
                f", published {live['p50']:.2f} s (p50) / {live['p95']:.2f} s (p95) after the "
                "window end"
                if live["p50"] is not None
                else ""
            )
            print(
                f"compare_node: summary written to {paths['markdown'].parent} "
                f"({len(self.windows)} windows{behind})",
                flush=True,
            )


def main(args=None) -> None:
    raise SystemExit(run_node(CompareNode, args, name="compare_node", errors=(CompareError,)))


if __name__ == "__main__":
    main()
