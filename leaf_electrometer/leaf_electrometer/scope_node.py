"""scope_node: an InfiniiVision 7000 (VISA: USB/LAN/GPIB) or a recorded CSV -> /scope/samples
(one SampleBlock per channel and record), /scope/events (voltage spikes), /diagnostics.
"""

from __future__ import annotations

from rclpy.node import Node

from leaf_common import topics
from leaf_common.node import qos
from leaf_common.node.diagnostics import Diagnostics
from leaf_common.node.main import run_node
from leaf_common.node.params import declare_params
from leaf_common.node.spec import Param, ParamTable
from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.node_msgs import TERMINATORS, acquisition_status, block_msg, event_msg
from leaf_electrometer.scope_acquisition import ScopeAcquisition, ScopeConfig
from leaf_electrometer.transport import VisaOptions
from leaf_interfaces.msg import ContactEvent, SampleBlock

PARAMS = {
    "resource": Param(
        "TCPIP::127.0.0.1::5026::SOCKET",
        "VISA resource of the scope "
        "(USB0::...::INSTR, TCPIP::host::INSTR, TCPIP::host::5025::SOCKET, "
        "GPIB0::7::INSTR) or file:<time,volts csv>",
        choices=("GPIB*", "ASRL*", "TCPIP*", "USB*", "file:*"),
    ),
    "channels": Param("CHAN1", "comma-separated channels (CHAN1..CHAN4)"),
    "waveform_format": Param("WORD", "transfer format", choices=("WORD", "BYTE")),
    "points": Param(100000, "points per record", 100, 8000000),
    "points_mode": Param("RAW", "points mode", choices=("RAW", "MAX", "NORM")),
    "timebase_s_per_div": Param(
        0.05, "horizontal scale (record = 10 divisions) [s/div]", 1e-9, 50.0
    ),
    "timeout_s": Param(5.0, "I/O timeout; must exceed one record [s]", 0.1, 600.0),
    "termination": Param("LF", "read/write terminator", choices=tuple(TERMINATORS)),
    "threshold_sigma": Param(8.0, "event threshold on CHAN1 [noise sigmas]", 2.0, 100.0),
    "impact_polarity": Param(-1, "sign of the voltage at impact: -1 or +1", choices=(-1, 1)),
    "load_ohm": Param(10e6, "input/probe resistance the voltage is across [Ohm]", 1.0, 1e15),
    "realtime": Param(True, "file sources: replay at the file's own rate"),
}


class ScopeNode(Node):
    def __init__(self) -> None:
        super().__init__("scope_node")
        p = declare_params(self, ParamTable("scope_node", PARAMS))
        channels = tuple(c.strip().upper() for c in p["channels"].split(",") if c.strip())
        bad = [c for c in channels if c not in ("CHAN1", "CHAN2", "CHAN3", "CHAN4")]
        if bad or not channels:
            raise InstrumentError(f"channels={p['channels']!r}: allowed CHAN1..CHAN4")
        term = TERMINATORS[p["termination"]]
        cfg = ScopeConfig(
            resource=p["resource"],
            channels=channels,
            points=p["points"],
            waveform_format=p["waveform_format"],
            points_mode=p["points_mode"],
            timebase_s_per_div=p["timebase_s_per_div"],
            realtime=p["realtime"],
            visa=VisaOptions(
                timeout_s=p["timeout_s"], read_termination=term, write_termination=term
            ),
            detector={
                "threshold_sigma": p["threshold_sigma"],
                "impact_polarity": p["impact_polarity"],
                "load_ohm": p["load_ohm"],
            },
        )
        self._samples = self.create_publisher(SampleBlock, topics.SCOPE_SAMPLES, qos.SAMPLES)
        self._events = self.create_publisher(ContactEvent, topics.SCOPE_EVENTS, qos.EVENTS)
        self._acq = ScopeAcquisition(cfg).start()
        self._diag = Diagnostics(self, self._acq.source)
        self._n = 0
        self.create_timer(0.02, self._drain)
        self.create_timer(1.0, self._diagnostics)

    def _drain(self) -> None:
        while not self._acq.blocks.empty():
            block, events = self._acq.blocks.get_nowait()
            for ev in events:  # first, and counted in the block (as electrometer_node)
                self._events.publish(event_msg(ev, self._n))
                self._n += 1
            self._samples.publish(block_msg(block, self._n))

    def _diagnostics(self) -> None:
        self._diag.publish(*acquisition_status(self._acq))

    def on_shutdown(self) -> None:
        self._acq.stop()
        self._drain()  # what was read before the stop is still published


def main(args=None) -> None:
    raise SystemExit(run_node(ScopeNode, args, name="scope_node", errors=(InstrumentError,)))


if __name__ == "__main__":
    main()
