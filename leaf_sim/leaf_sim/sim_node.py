"""sim_node: the hybrid leaf-pair model live on ROS 2.

Publishes /model/state (HybridState, every rate_hz grid sample, or at state_rate_hz: the
first grid sample at or after each 1/state_rate_hz, leaf_sim.state_rate), /model/joint_states
(sensor_msgs/JointState, for display: at joint_states_rate_hz, while something subscribes),
/model/contacts (ContactEvent, with the predicted charge/energy), /model/electrical
(SampleBlocks: the TENG's charge, voltage into load_ohm and current, leaf_sim.electrical, and the
gap that drives it, quantity "gap"; one block per quantity per electrical_block_s; with
electrical:=gap the gap blocks alone, no TENG: the rig's world) and
/diagnostics. `realtime:=true` locks model time to the node
clock (sim time under use_sim_time); `realtime:=false` runs `duration_s` of model time as fast
as possible and exits.
"""

from __future__ import annotations

import math
import time

import numpy as np
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.serialization import serialize_message
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from leaf_common import topics
from leaf_common.node import qos
from leaf_common.node.diagnostics import Diagnostics
from leaf_common.node.main import run_node
from leaf_common.node.params import declare_params
from leaf_common.teng import TengParams
from leaf_interfaces.msg import ContactEvent, HybridState, SampleBlock, WindSpeed
from leaf_interfaces.srv import SetWind
from leaf_sim.electrical import Block, PredictedTeng
from leaf_sim.errors import ModelError
from leaf_sim.live import LiveSim
from leaf_sim.node_params import TABLE, pair_from_parameters
from leaf_sim.ros_convert import (
    StateSerializer,
    event_msg,
    float64_values,
    sample_blocks,
    stamp,
)
from leaf_sim.sample_buffer import SampleBuffer
from leaf_sim.state_rate import StatePicker

TICK_S = 0.02  # realtime loop: 50 Hz ticks, each publishing the grid samples that came due
FAST_TICK_S = 0.001  # offline: ticks back to back, each running steps for up to FAST_BUDGET_S
FAST_BUDGET_S = 0.05  # then the executor serves services, parameters and the wind topic
WIND_KEYS = ("wind_speed", "gust_amplitude", "gust_period", "wind_direction_deg")
TURBULENCE_KEYS = {
    "turbulence_intensity": "intensity",
    "turbulence_length_scale": "length_scale_m",
    "turbulence_spectrum": "spectrum",
    "turbulence_cutoff_hz": "cutoff_hz",
    "seed": "seed",
}


class SimNode(Node):
    def __init__(self) -> None:
        super().__init__("sim_node")
        self.p = declare_params(self, TABLE, validate=_check_model, on_change=self._apply)
        self.pub_js = self.create_publisher(JointState, topics.MODEL_JOINT_STATES, qos.STATE)
        self.pub_state = self.create_publisher(HybridState, topics.MODEL_STATE, qos.STATE)
        self.pub_ev = self.create_publisher(ContactEvent, topics.MODEL_CONTACTS, qos.EVENTS)
        self.pub_el = self.create_publisher(SampleBlock, topics.MODEL_ELECTRICAL, qos.SAMPLES)
        self.serializer = StateSerializer(serialize_message)
        self.diag = Diagnostics(self, "leaf_sim")
        self._build()
        self.create_service(Trigger, "~/reset", self._srv_reset)
        self.create_service(SetWind, "~/set_wind", self._srv_set_wind)
        self.create_subscription(WindSpeed, self.p["wind_topic"], self._on_wind, qos.WIND)
        self.create_timer(TICK_S if self.p["realtime"] else FAST_TICK_S, self._tick)
        self.create_timer(1.0, self._diagnose)
        self.get_logger().info(
            f"sim_node: U = {self.p['wind_speed']} m/s, mu = {self.p['mu']}, kappa = "
            f"{self.p['kappa']}, {self.p['lamina']} laminae, {self.p['rate_hz']} Hz, "
            f"{'realtime' if self.p['realtime'] else 'as fast as possible'}"
        )

    # -- model -----------------------------------------------------------------------------
    def _build(self) -> None:
        pair = pair_from_parameters(self.p)  # the turbulence is part of the pair's wind
        self.sim = LiveSim(pair, self.p["rate_hz"])
        teng = TengParams(
            self.p["area_m2"], self.p["sigma_c_m2"], self.p["d0_m"], self.p["load_ohm"]
        )
        self.teng = PredictedTeng(
            teng, dt_s=self.p["model_dt_s"], window_s=self.p["charge_window_s"]
        )
        # electrical:=gap (the rig's world): no TENG here, the gap blocks only
        self._predict = self.p["electrical"] == "teng"
        self._pending = []  # model events waiting for their charge window to be computed
        self.n_el = 0  # electrical samples published since the start / reset
        # electrical rows of several ticks, published as one block per electrical_block_s
        self._el = SampleBuffer(self.p["electrical_block_s"])
        self._js_k = 0  # states since the start / reset: every js_every-th gets a joint state
        # /model/state at state_rate_hz (the rig's world: what the camera renders)
        self._states = StatePicker(self.p["state_rate_hz"], self.p["rate_hz"])
        self.t0: Time | None = None
        self._hold = False
        self.n_pub = 0
        self.n_events = 0
        self.wall0 = time.monotonic()
        self.wall_fast0 = self.wall0  # offline pacing (max_real_time_factor) counts from here
        self.done = False

    def _apply(self, changes: dict) -> None:
        """After a set was accepted (post-set): the running model follows the parameters."""
        st = self.sim.stepper
        if "mu" in changes:
            st.set_mu(self.p["mu"])
        if "kappa" in changes:
            st.set_kappa(self.p["kappa"])
        if changes.keys() & set(WIND_KEYS):
            st.set_wind(
                speed_mps=self.p["wind_speed"],
                gust_amplitude=self.p["gust_amplitude"],
                gust_period_s=self.p["gust_period"],
                direction_rad=_direction(self.p["wind_direction_deg"]),
            )
        if changes.keys() & TURBULENCE_KEYS.keys():
            st.set_turbulence(**{arg: self.p[k] for k, arg in TURBULENCE_KEYS.items()})
        if "rate_hz" in changes:
            self._publish_electrical(force=True)  # a block has one sample period
            self.sim.set_rate(self.p["rate_hz"])
        if changes.keys() & {"rate_hz", "state_rate_hz"}:
            self._states.set_rates(self.p["state_rate_hz"], self.p["rate_hz"])

    # -- loop ------------------------------------------------------------------------------
    def _tick(self) -> None:
        if self.done:
            return
        now = self.get_clock().now()
        if now.nanoseconds == 0:
            return  # use_sim_time and no /clock yet
        if self._hold:  # a reset on the grid: model time starts at t0, in the future
            if now < self.t0:
                return
            self._hold = False
        if self.t0 is None and not self.p["realtime"] and not self._subscribers_ready():
            return
        if self.t0 is None or now < self.t0:
            if self.t0 is not None:  # clock went back (a looped bag): start over
                self.get_logger().warn("clock jumped back; resetting the model")
                self._reset_model()
            self.t0 = now
            self.wall_fast0 = time.monotonic()
        if self.p["realtime"]:
            target = (now - self.t0).nanoseconds * 1e-9
            if self.p["duration_s"] > 0:
                target = min(target, self.p["duration_s"])
            self._publish_until(target)
        else:
            self._run_fast()
        if self.p["duration_s"] > 0 and self.sim.t_s >= self.p["duration_s"] - 1e-12:
            self._publish_electrical(force=True)
            self._flush_events(final=True)
            self.done = True
            self._diagnose()
            self.get_logger().info(
                f"model time {self.p['duration_s']} s done: {self.n_pub} states, "
                f"{self.n_events} contact events"
            )
            if self.p["exit_when_done"]:
                # an offline run ends within ms of its last messages: let the reliable
                # subscribers (a recorder, a test) take them before the process goes
                for pub in (self.pub_ev, self.pub_state, self.pub_js, self.pub_el):
                    pub.wait_for_all_acked(Duration(seconds=5.0))
                raise SystemExit(0)

    def _run_fast(self) -> None:
        """Offline: steps of fast_chunk_s back to back for up to FAST_BUDGET_S of wall time
        (as fast as the solver and the publishing allow), or paced by max_real_time_factor."""
        wall_end = time.monotonic() + FAST_BUDGET_S
        cap = self.p["max_real_time_factor"]
        while not self.done and time.monotonic() < wall_end:
            target = self.sim.t_s + self.p["fast_chunk_s"]
            if cap > 0:
                target = min(target, cap * (time.monotonic() - self.wall_fast0))
            if self.p["duration_s"] > 0:
                target = min(target, self.p["duration_s"])
            if target <= self.sim.t_s:
                break
            self._publish_until(target)
            if self.sim.stepper.status != "ok" or (
                self.p["duration_s"] > 0 and self.sim.t_s >= self.p["duration_s"] - 1e-12
            ):
                break

    def _subscribers_ready(self) -> bool:
        wait = self.p["wait_for_subscribers_s"]
        if wait <= 0 or time.monotonic() - self.wall0 > wait:
            return True
        return (
            self.pub_state.get_subscription_count() > 0
            and self.pub_ev.get_subscription_count() > 0
        )

    def _publish_until(self, t_model: float) -> None:
        cols, events = self.sim.due_columns(t_model)
        t0 = self.t0.nanoseconds
        frame = self.p["frame_id"]
        if cols:
            js_rows = self._joint_state_rows(cols["t_s"].size)
            # serialised once per batch (StateSerializer): ~1 us a state, not ~50 us
            js_raw, hs_raw = self.serializer.serialize(
                cols, t0, frame, self.sim.stepper.pair, js_rows, self._states.rows(cols["t_s"])
            )
            for js in js_raw:
                self.pub_js.publish(js)
            for hs in hs_raw:
                self.pub_state.publish(hs)
            self.n_pub += len(hs_raw)
            # the TENG sees the gap between the laminae: rigid gap_m, 0 while they touch;
            # flexible the blade-area-weighted mean of max(gap, 0) along the laminae (a part
            # in contact counts 0, the rest keeps its gap)
            gap = cols["lamina_gap_mean_m"].copy()
            if not self.sim.flexible:
                gap[cols["laminae_in_contact"]] = 0.0
            if self._predict:
                block = self.teng.feed(cols["t_s"], gap)
                rows = {"charge_c": block.charge_c, "current_a": block.current_a}
                self._el.add(cols["t_s"], {**rows, "voltage_v": block.voltage_v, "gap": gap})
            else:  # electrical:=gap (the rig's world): the virtual 6517B's TENG input only
                self._el.add(cols["t_s"], {"gap": gap})
            self._publish_electrical()
        self._pending += events
        self._flush_events()
        if self.sim.stepper.status != "ok" and not self.done:
            self._publish_electrical(force=True)
            self.get_logger().error(f"solver failed: {self.sim.stepper.message}")
            self.done = True

    def _joint_state_rows(self, n: int) -> np.ndarray | None:
        """The rows of this batch that get a joint state (display only: RViz,
        robot_state_publisher): every round(rate_hz / joint_states_rate_hz)-th state since the
        start / reset; none while nobody subscribes (the rig's world) or with rate 0. A publish
        costs ~50 us of rclpy + middleware, and each one recorded ~250 us (issue 15)."""
        k0, self._js_k = self._js_k, self._js_k + n
        rate = self.p["joint_states_rate_hz"]
        if rate <= 0 or self.pub_js.get_subscription_count() == 0:
            return np.zeros(0, dtype=np.int64)
        every = max(1, round(self.sim.rate_hz / rate))
        first = (-k0) % every
        return np.arange(first, n, every)

    def _publish_electrical(self, force: bool = False) -> None:
        """The TENG's rows (charge, voltage, current) and the gap that drives it as one block
        per quantity once they span electrical_block_s (every tick with 0; all held with
        force): the same samples and stamps as one block per tick, in fewer messages."""
        period = 1.0 / self.sim.rate_hz
        got = None if self.t0 is None else self._el.take(period, force)
        if got is None:
            return
        t_s, c = got
        t0, frame = self.t0.nanoseconds, self.p["frame_id"]
        if self._predict:
            block = Block(t_s, c["charge_c"], c["current_a"], c["voltage_v"])
            for msg in sample_blocks(block, t0, frame, self.n_el, period):
                self.pub_el.publish(msg)
        # the gap itself (quantity "gap", m): what the rig's virtual 6517B integrates its
        # TENG from, as blocks rather than from 500 states/s (a starved virtual_electrometer
        # took them seconds late: leaf_electrometer docs)
        gap_msg = SampleBlock(
            source="model:teng",
            quantity="gap",
            unit="m",
            sample_period_s=period,
            first_index=self.n_el,
            values=float64_values(c["gap"]),
        )
        gap_msg.header.stamp = stamp(t0, float(t_s[0]))
        gap_msg.header.frame_id = frame
        self.pub_el.publish(gap_msg)
        self.n_el += t_s.size

    def on_shutdown(self) -> None:
        """Stopped (Ctrl-C, the launch's end): the rows still held go out as a last block."""
        self._publish_electrical(force=True)

    def _flush_events(self, final: bool = False) -> None:
        """Publish the events whose charge window has been computed (all of them when final:
        a window reaching past the run's end gets NaN figures; with electrical:=gap at once,
        without figures)."""
        t0, frame = self.t0.nanoseconds, self.p["frame_id"]
        ready = self.teng.ready if self._predict else lambda _t: True
        while self._pending and (final or ready(self._pending[0].t_s)):
            ev = self._pending.pop(0)
            self.n_events += 1
            figures = self.teng.event(ev.t_s) if self._predict else None
            self.pub_ev.publish(
                event_msg(ev, t0, frame, self.n_events, figures, self.p["load_ohm"])
            )

    # -- wind topic, services, diagnostics -------------------------------------------------
    def _on_wind(self, msg: WindSpeed) -> None:
        if self.p["wind_source"] != "topic" or self.t0 is None:
            return
        t_model = (Time.from_msg(msg.header.stamp) - self.t0).nanoseconds * 1e-9
        try:
            self.sim.stepper.feed_wind(max(t_model, self.sim.t_s), msg.speed_mps)
        except ModelError as exc:
            self.get_logger().warn(f"wind sample ignored: {exc}")

    def _reset_model(self) -> None:
        self._publish_electrical(force=True)  # the old run's last rows, then a new stream
        self.sim.reset()
        self.teng.reset()
        self._states.reset()
        self._pending.clear()
        self.n_el = 0
        self._js_k = 0
        self.wall_fast0 = time.monotonic()

    def _srv_reset(self, _req, resp):
        self._reset_model()
        # Model time restarts at the moment of the reset (not at the next 50 Hz tick), or at the
        # next multiple of reset_grid_s (nothing is published until then): two sims reset within
        # the same grid period (the virtual rig's world and model) then have the very same t0,
        # whatever the latency, and no stamp of the new run repeats one of the old run.
        now = self.get_clock().now()
        grid = round(self.p["reset_grid_s"] * 1e9)
        if grid > 0 and now.nanoseconds:
            now = Time(
                nanoseconds=now.nanoseconds + (-now.nanoseconds) % grid, clock_type=now.clock_type
            )
            self._hold = True
        self.t0 = now if now.nanoseconds else None
        self.done = False
        resp.success, resp.message = True, "model reset to its initial conditions"
        return resp

    def _srv_set_wind(self, req, resp):
        """All given fields or none (one parameter set); a NaN field keeps its value."""
        vals = {
            "wind_speed": req.speed_mps,
            "gust_amplitude": req.gust_amplitude,
            "gust_period": req.gust_period_s,
            "wind_direction_deg": math.degrees(req.direction_rad),
        }
        ok, reason = self.p.set_many({k: float(v) for k, v in vals.items() if not math.isnan(v)})
        resp.success = ok
        resp.message = "wind set" if ok else f"nothing changed: {reason}"
        return resp

    def _diagnose(self) -> None:
        st = self.sim.stepper
        wall = time.monotonic() - self.wall0
        self.diag.publish(
            "ok" if st.status == "ok" else "error",
            st.message,
            {
                "model_time_s": f"{self.sim.t_s:.3f}",
                "states_published": self.n_pub,
                "contact_events": self.n_events,
                "real_time_factor": f"{self.sim.t_s / wall:.2f}" if wall > 0 else "nan",
                "solver_status": st.status,
            },
        )


def _check_model(values: dict) -> None:
    """The cross-check of a set of values: the model they describe builds (leaf files, ranges
    of the core); ModelError names what is wrong."""
    pair_from_parameters(values)


def _direction(deg: float) -> float | None:
    return None if math.isnan(deg) else math.radians(deg)


def main(args=None) -> None:
    raise SystemExit(run_node(SimNode, args, name="sim_node", errors=(ModelError,)))


if __name__ == "__main__":
    main()
