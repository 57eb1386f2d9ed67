"""compare_node: live model-vs-measurement comparison (leaf_lab).

Subscribes /model/state, /model/contacts, /tracking/leaves, /electrometer/events and
/electrometer/samples; publishes leaf_interfaces/ComparisonMetrics on /compare/metrics at
`rate_hz` over a sliding window of `window_s`; writes the summary into `output_dir` when it stops.
The computation is leaf_lab.compare (the same code `analyze` runs offline on a bag).
"""

from __future__ import annotations

import math

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.qos import QoSProfile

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
from leaf_lab.compare.summary import write_summary
from leaf_lab.compare.window import MESSAGE_FIELDS, WindowMetrics, compute_window, window_end

# Deep queues: tracking arrives at up to ~900 fps and a window must not lose samples.
QOS = QoSProfile(depth=2000)


def metrics_to_msg(m: WindowMetrics) -> ComparisonMetrics:
    msg = ComparisonMetrics()
    ns = round(m.t_end_s * 1e9)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    msg.header.frame_id = "compare"
    for name in MESSAGE_FIELDS:
        setattr(msg, name, getattr(m, name))
    return msg


class CompareNode(Node):
    def __init__(self) -> None:
        super().__init__("compare_node")
        default = CompareConfig()
        for name in field_names():
            if name in BOUNDS:
                lo, hi, desc = BOUNDS[name]
                self.declare_parameter(name, float(getattr(default, name)), ParameterDescriptor(
                    description=desc,
                    floating_point_range=[FloatingPointRange(from_value=lo, to_value=hi)]))
            else:
                self.declare_parameter(name, getattr(default, name), ParameterDescriptor(
                    description=f"{DESCRIPTIONS[name]} (one of {', '.join(CHOICES[name])})"))
        self.declare_parameter("output_dir", "", ParameterDescriptor(
            description="folder for summary.json/.md and figures when the node stops ('' = none)"))
        self.declare_parameter("label", "live comparison", ParameterDescriptor(
            description="title of the summary"))
        self.declare_parameter("electrical_quantity", "voltage", ParameterDescriptor(
            description="SampleBlock quantity plotted against the separation (voltage|current|"
                        "charge)"))
        self.cfg = CompareConfig(**{n: self.get_parameter(n).value for n in field_names()})
        self.add_on_set_parameters_callback(self._check)
        self.data = CompareData()
        self.windows: list[WindowMetrics] = []
        self._last_end = -math.inf
        d = self.data
        self.create_subscription(HybridState, "/model/state",
                                 lambda m: ingest.add_model_state(d, m), QOS)
        self.create_subscription(ContactEvent, "/model/contacts",
                                 lambda m: ingest.add_model_contact(d, m), QOS)
        self.create_subscription(TrackedLeaves, "/tracking/leaves",
                                 lambda m: ingest.add_tracked_leaves(d, m, self.cfg), QOS)
        self.create_subscription(ContactEvent, "/electrometer/events",
                                 lambda m: ingest.add_electrical_event(d, m), QOS)
        self.create_subscription(SampleBlock, "/electrometer/samples", lambda m: ingest.
                                 add_sample_block(d, m, self._param("electrical_quantity")), QOS)
        self._pub = self.create_publisher(ComparisonMetrics, "/compare/metrics", 10)
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._timer = self.create_timer(1.0 / self.cfg.rate_hz, self._tick)

    def _param(self, name: str):
        return self.get_parameter(name).value

    def _check(self, params) -> SetParametersResult:
        changes = {p.name: p.value for p in params if p.name in field_names()}
        try:
            new = self.cfg.replace(**changes)
        except (CompareError, TypeError) as e:
            return SetParametersResult(successful=False, reason=str(e))
        if new.rate_hz != self.cfg.rate_hz:
            self._timer.cancel()
            self._timer = self.create_timer(1.0 / new.rate_hz, self._tick)
        self.cfg = new
        return SetParametersResult(successful=True)

    def _tick(self) -> None:
        # rounded to a stamp so that analyze, reading it back, computes the very same window
        t_end = ingest.round_to_stamp(window_end(self.data, self.cfg))
        if not math.isfinite(t_end) or t_end <= self._last_end:
            return  # no new data since the last window (paused bag, stopped sim)
        self._last_end = t_end
        m = compute_window(self.data, t_end, self.cfg)
        self.windows.append(m)
        msg = metrics_to_msg(m)
        self._pub.publish(msg)
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name=self.get_fully_qualified_name(),
                                  message="comparing", hardware_id="leaf_lab")
        status.values = [KeyValue(key=k, value=str(getattr(m, k))) for k in (
            "agreement_score", "samples_model", "samples_measured", "outcome_source")]
        self._diag.publish(DiagnosticArray(header=msg.header, status=[status]))

    def write_summary(self) -> dict | None:
        out = self._param("output_dir")
        if not out:
            return None
        return write_summary(out, self.data, self.cfg, self.windows, self._param("label"))


def main(args=None) -> None:
    rclpy.init(args=args)
    node = CompareNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except RuntimeError:
        # SIGINT shuts the context down while the executor may be inside take_message, which
        # then fails with a pybind RuntimeError: that is the shutdown, not a failure.
        if node.context.ok():
            raise
    finally:
        # The summary is written even on SIGINT: it is what the lab keeps from a live run.
        paths = node.write_summary()
        if paths:
            print(f"compare_node: summary written to {paths['markdown'].parent} "
                  f"({len(node.windows)} windows)", flush=True)
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
