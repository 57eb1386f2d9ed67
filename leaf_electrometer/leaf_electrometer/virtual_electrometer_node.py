"""virtual_electrometer: a 6517B SCPI server on 127.0.0.1:<port> whose signal is a TENG driven by
a gap: the world sim's 'gap' SampleBlocks on /rig/world/electrical (the gap its own TENG sees), or
before the first of them /rig/world/state (HybridState.gap_m, 0 while in_contact), or a function
(``gap_source:=flap:freq_hz=5,amp_m=5e-3,cut=0.3``) or a CSV file (``gap_source:=file:gap.csv``).

Publishes the model's truth on ~/truth (ContactEvent, stamps = wall time of the gap crossing,
charge_c = Q(t+w) - Q(t-w) of the load circuit) and /diagnostics. Every gap sample is placed at
its stamp (virtual_signal.StampBase), never at its arrival, and a buffered reading waits until
the world's samples have passed it (at most ``topic_latency_s``).
"""

from __future__ import annotations

import math
import queue
import time

import numpy as np
from rclpy.node import Node

from leaf_common import topics
from leaf_common.node import qos
from leaf_common.node.diagnostics import Diagnostics
from leaf_common.node.main import run_node
from leaf_common.node.params import declare_params
from leaf_common.node.spec import Param, ParamTable
from leaf_common.teng import TengParams
from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.gap_sources import LiveGap, parse_gap_spec
from leaf_electrometer.node_msgs import stamp
from leaf_electrometer.scpi_server import ScpiServer
from leaf_electrometer.virtual_6517b import Virtual6517B
from leaf_electrometer.virtual_scope import VirtualScope
from leaf_electrometer.virtual_signal import RunWatch, SignalThread, StampBase, VirtualSignal
from leaf_interfaces.msg import ContactEvent, HybridState, SampleBlock

PARAMS = {
    "port": Param(5025, "TCP port on 127.0.0.1 (0 = any free port, printed at start)", 0, 65535),
    "gap_source": Param(
        "topic",
        "topic | flap:freq_hz=..,amp_m=..,cut=.. | file:<time,gap_m csv>",
        choices=("topic", "flap:*", "file:*"),
    ),
    "gap_topic": Param(topics.RIG_WORLD_STATE, "HybridState topic read when gap_source is topic"),
    "gap_block_topic": Param(
        "/rig/world/electrical",
        "SampleBlock topic whose quantity 'gap' blocks (sim_node) drive the TENG when gap_source "
        "is topic; once one arrives gap_topic is no longer read ('' = gap_topic only)",
    ),
    "topic_latency_s": Param(
        1.0,
        "topic gap source: a buffered reading is final once the world's samples have passed "
        "it, and at the latest this long after it is taken (a stalled or absent world: its "
        "last gap is held from there; the driver takes 2 s without readings as a lost link) "
        "[s]",
        0.0,
        1.8,
    ),
    "area_m2": Param(5e-4, "TENG contact area S [m^2]", 1e-8, 1.0),
    "sigma_c_m2": Param(1.8e-6, "tribo-charge density sigma [C/m^2]", 1e-9, 1e-2),
    "d0_m": Param(50e-6, "effective dielectric thickness d0 = sum d_i/eps_ri [m]", 1e-8, 1e-2),
    "load_ohm": Param(10e6, "load resistor the TENG drives [Ohm]", 1.0, 1e15),
    "noise_v": Param(5e-3, "reading noise sigma, voltage [V]", 0.0, 10.0),
    "noise_a": Param(5e-10, "reading noise sigma, current [A]", 0.0, 1e-3),
    "noise_c": Param(2e-12, "reading noise sigma, charge [C]", 0.0, 1e-6),
    "line_hz": Param(60.0, "power-line frequency for NPLC timing [Hz]", 50.0, 60.0),
    "model_dt_s": Param(20e-6, "TENG integration step [s]", 1e-6, 1e-3),
    "truth_window_s": Param(
        0.025,
        "half window of the truth charge step [s] (electrometer_node's "
        "default window_s for charge)",
        0.001,
        1.0,
    ),
    "seed": Param(0, "noise seed", 0, 2**31 - 1),
    "scope_port": Param(
        -1,
        "also serve a virtual InfiniiVision scope (CHAN1 = V across the "
        "load) on this port; -1 = no scope",
        -1,
        65535,
    ),
    "scope_noise_v": Param(0.05, "scope noise sigma [V]", 0.0, 10.0),
}


class VirtualElectrometerNode(Node):
    def __init__(self) -> None:
        super().__init__("virtual_electrometer")
        p = declare_params(self, ParamTable("virtual_electrometer", PARAMS))
        self._truth_q: queue.Queue = queue.Queue()
        if p["gap_source"] == "topic":
            self._live = LiveGap()
            gap = self._live
            # deep queue: a state lost in a burst would move a contact to the previous sample
            self._state_sub = self.create_subscription(
                HybridState, p["gap_topic"], self._on_state, qos.DEEP_INPUT
            )
            if p["gap_block_topic"]:
                # the same gap as blocks, 50/s instead of 500 states/s: a starved process
                # keeps up with these (with the states it fell 4-11 s behind on the loaded rig)
                self.create_subscription(
                    SampleBlock, p["gap_block_topic"], self._on_gap_block, qos.DEEP_INPUT
                )
        else:
            self._live = None
            self._state_sub = None
            gap = parse_gap_spec(p["gap_source"])
        teng = TengParams(p["area_m2"], p["sigma_c_m2"], p["d0_m"], p["load_ohm"])
        self.signal = VirtualSignal(
            gap,
            teng,
            dt_s=p["model_dt_s"],
            window_s=p["truth_window_s"],
            on_truth=self._truth_q.put,
            settle_s=p["topic_latency_s"] if self._live else 0.0,
        )
        # instrument time 0 expressed in wall time, for the truth stamps
        self._wall0 = time.time() - self.signal.now()
        self._stamps = StampBase(self._wall0)
        self._late_max_s = 0.0  # largest (arrival - stamp) of a state in the last second
        self._runs = RunWatch()  # a reset of the world sim: a new run, not a contact
        self.instrument = Virtual6517B(
            self.signal,
            line_hz=p["line_hz"],
            seed=p["seed"],
            noise={"VOLT": p["noise_v"], "CURR": p["noise_a"], "CHAR": p["noise_c"]},
        )
        self.server = ScpiServer(self.instrument.handle, port=p["port"]).start()
        self.scope_server = None
        if p["scope_port"] >= 0:
            scope = VirtualScope(self.signal, noise_v=p["scope_noise_v"], seed=p["seed"] + 1)
            self.scope_server = ScpiServer(scope.handle, port=p["scope_port"]).start()
            self.get_logger().info(
                f"virtual scope listening on TCPIP::127.0.0.1::{self.scope_server.port}::SOCKET"
            )
        self.thread = SignalThread(self.signal).start()
        self.get_logger().info(
            f"virtual 6517B listening on TCPIP::127.0.0.1::"
            f"{self.server.port}::SOCKET (gap: {p['gap_source']})"
        )
        self._truth = self.create_publisher(ContactEvent, "~/truth", qos.EVENTS)
        self._diag = Diagnostics(self, f"127.0.0.1:{self.server.port}")
        self._n = 0
        self._late_said = 0
        self.create_timer(0.02, self._publish_truth)
        self.create_timer(1.0, self._diagnostics)

    def _on_gap_block(self, msg: SampleBlock) -> None:
        if msg.quantity != "gap" or not len(msg.values):
            return
        if self._state_sub is not None:  # the blocks are the source from now on
            self.destroy_subscription(self._state_sub)
            self._state_sub = None
            self.get_logger().info(f"gap from the 'gap' blocks on {msg.header.frame_id!r}")
        t_arrival = self.signal.now()
        t0 = self._stamps(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, t_arrival)
        if self._runs.block(msg.first_index):
            self._restart(t0)
        # one array operation per block: per sample (a Python loop copying the held samples
        # each time) it was the node's largest own cost
        t = t0 + msg.sample_period_s * np.arange(len(msg.values))
        self.signal.feed_many(t, np.asarray(msg.values, dtype=float))
        self._late_max_s = max(self._late_max_s, t_arrival - float(t[-1]))

    def _on_state(self, msg: HybridState) -> None:
        if self._state_sub is None:
            return  # a state already taken before the switch to the blocks
        gap = 0.0 if msg.in_contact else max(msg.gap_m, 0.0)
        t_arrival = self.signal.now()
        t = self._stamps(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, t_arrival)
        if self._runs.state(msg.t_model_s):
            self._restart(t)
        self._late_max_s = max(self._late_max_s, t_arrival - t)
        self.signal.feed(t, gap)

    def _restart(self, t_s: float) -> None:
        """The world was reset (a new run): its jump back to the start state is no contact."""
        self.signal.restart(t_s)
        self.get_logger().info(
            f"world reset at instrument time {t_s:.3f} s: the TENG starts the new run settled "
            "at its first gap (the jump is no contact)"
        )

    def _publish_truth(self) -> None:
        while not self._truth_q.empty():
            ev = self._truth_q.get_nowait()
            msg = ContactEvent(
                kind=ContactEvent.IMPACT if ev.kind == "impact" else ContactEvent.SEPARATION,
                source=ContactEvent.SOURCE_ELECTRICAL,
                index=self._n,
                relative_velocity_rad_s=math.nan,
                relative_velocity_mps=math.nan,
                charge_c=ev.charge_c,
                peak_value=ev.charge_c,
                peak_unit="C",
                energy_j=math.nan,
                load_ohm=self.signal.params.load_ohm,
            )
            msg.header.stamp = stamp(self._wall0 + ev.time_s)
            self._truth.publish(msg)
            self._n += 1

    def _diagnostics(self) -> None:
        self._diag.publish(
            "ok",
            "serving",
            {
                "port": self.server.port,
                "truth_events": self._n,
                "gap_samples_received": self._live.received if self._live else -1,
                # a starved process takes the world's states late: readings wait for them up
                # to topic_latency_s; beyond, the gap is held (held_s) and states arriving for
                # time already computed are lost (late_states)
                "state_latency_max_s": round(self._late_max_s, 4),
                "held_s": round(self.signal.held_s, 4),
                "late_states": self.signal.late_samples,
                "world_resets": self.signal.restarts,
            },
        )
        if self.signal.late_samples > self._late_said:
            self.get_logger().warn(
                f"{self.signal.late_samples} world state(s) arrived after their time had been "
                f"computed (latest {self._late_max_s:.2f} s late; topic_latency_s = "
                f"{self.signal.settle_s:g} s): the contacts near them are off"
            )
            self._late_said = self.signal.late_samples
        self._late_max_s = 0.0

    def on_shutdown(self) -> None:
        self.thread.stop()
        self.server.stop()
        if self.scope_server is not None:
            self.scope_server.stop()


def main(args=None) -> None:
    raise SystemExit(
        run_node(
            VirtualElectrometerNode,
            args,
            name="virtual_electrometer",
            errors=(InstrumentError, OSError),
        )
    )


if __name__ == "__main__":
    main()
