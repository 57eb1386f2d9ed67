"""electrometer_node: a Keithley 6517B (GPIB / serial / TCP adapter via VISA) or a recorded file
-> /electrometer/samples (one SampleBlock per block_s; runs mode: per buffer run),
/electrometer/events, /diagnostics.

All instrument work happens in leaf_electrometer.acquisition (no rclpy); this node only wires
parameters and topics. Instrument parameters are read at start (restart to change them).
"""

from __future__ import annotations

from rclpy.node import Node

from leaf_common import topics
from leaf_common.node import qos
from leaf_common.node.diagnostics import Diagnostics
from leaf_common.node.main import run_node
from leaf_common.node.params import declare_params
from leaf_common.node.spec import Param, ParamTable
from leaf_electrometer.acquisition import Acquisition, AcquisitionConfig, is_fatal
from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.node_msgs import TERMINATORS, acquisition_status, block_msg, event_msg
from leaf_electrometer.transport import VisaOptions
from leaf_interfaces.msg import ContactEvent, SampleBlock

PARAMS = {
    "resource": Param(
        "TCPIP::127.0.0.1::5025::SOCKET",
        "VISA resource (GPIB0::27::INSTR, "
        "ASRL/dev/ttyUSB0::INSTR, TCPIP::host::port::SOCKET) or file:<path.csv>",
        choices=("GPIB*", "ASRL*", "TCPIP*", "USB*", "file:*"),
    ),
    "function": Param(
        "charge", "measurement function", choices=("charge", "current", "voltage", "resistance")
    ),
    "range": Param(
        0.0,
        "fixed range (expected max reading, in the function's unit); 0 = autorange",
        0.0,
        210e15,
    ),
    "nplc": Param(0.01, "integration time [power-line cycles]", 0.01, 10.0),
    "buffer_points": Param(
        500, "runs mode: readings per buffer run = per SampleBlock (continuous: block_s)", 2, 25000
    ),
    "block_s": Param(
        0.05,
        "continuous mode: length of a published SampleBlock, also the ring's poll period [s] "
        "(rounded to whole readings, >= 2); a contact's events are out about this much sooner",
        0.004,
        10.0,
    ),
    "ring_s": Param(
        4.0,
        "continuous mode: readings the instrument's ring holds [s] (capped at 50000 readings, "
        ">= 4 blocks): a host or link stalled for less loses none; every poll reads the whole "
        "ring, so its cost grows with ring_s / block_s",
        0.2,
        100.0,
    ),
    "buffer_mode": Param(
        "continuous",
        "continuous: one endless timer run into a ring read "
        "while it fills (no sampling gaps); runs: fill-and-stop runs re-armed "
        "in between",
        choices=("continuous", "runs"),
    ),
    "interval_s": Param(0.002, "timer trigger interval = sample period [s]", 0.001, 1000.0),
    "zero_correct": Param(False, "acquire and enable zero correction at start"),
    "auto_discharge": Param(False, "charge auto-discharge (resets Q at the level)"),
    "baud_rate": Param(9600, "serial (ASRL) baud rate, as set on the front panel", 300, 115200),
    "xonxoff": Param(False, "serial XON/XOFF flow control"),
    "termination": Param(
        "LF",
        "read/write terminator: LF (GPIB, TCP), CR or CRLF (RS-232)",
        choices=tuple(TERMINATORS),
    ),
    "timeout_s": Param(3.0, "I/O timeout [s]", 0.1, 60.0),
    "realtime": Param(
        True, "file sources: replay at the file's own rate (false: as fast as possible)"
    ),
    "threshold_sigma": Param(8.0, "event threshold [noise sigmas]", 2.0, 100.0),
    "impact_polarity": Param(
        -1, "sign of the signal at impact (contact): -1 or +1", choices=(-1, 1)
    ),
    "window_s": Param(
        0.0,
        "half window for charge/energy per event [s]; 0 = the function's "
        "default (charge 0.025; current/voltage: each event's own extent)",
        0.0,
        1.0,
    ),
    "load_ohm": Param(10e6, "load the energy per event refers to [Ohm]", 1.0, 1e15),
    "allow_other_model": Param(False, "accept an instrument whose *IDN? is not a 6517B"),
    "diagnostics_period_s": Param(1.0, "period of /diagnostics [s]", 0.1, 60.0),
}


class ElectrometerNode(Node):
    def __init__(self) -> None:
        super().__init__("electrometer_node")
        p = declare_params(self, ParamTable("electrometer_node", PARAMS))
        term = TERMINATORS[p["termination"]]
        cfg = AcquisitionConfig(
            resource=p["resource"],
            function=p["function"],
            range_value=p["range"] or None,
            nplc=p["nplc"],
            points=(
                p["buffer_points"]
                if p["buffer_mode"] == "runs"
                else max(2, round(p["block_s"] / p["interval_s"]))
            ),
            ring_s=p["ring_s"],
            interval_s=p["interval_s"],
            zero_correct=p["zero_correct"],
            auto_discharge=p["auto_discharge"],
            realtime=p["realtime"],
            allow_other_model=p["allow_other_model"],
            buffer_mode=p["buffer_mode"],
            visa=VisaOptions(
                timeout_s=p["timeout_s"],
                read_termination=term,
                write_termination=term,
                baud_rate=p["baud_rate"],
                xonxoff=p["xonxoff"],
            ),
            detector={
                "threshold_sigma": p["threshold_sigma"],
                "impact_polarity": p["impact_polarity"],
                "window_s": p["window_s"] or None,
                "load_ohm": p["load_ohm"],
            },
        )
        self._samples = self.create_publisher(
            SampleBlock, topics.ELECTROMETER_SAMPLES, qos.SAMPLES
        )
        self._events = self.create_publisher(ContactEvent, topics.ELECTROMETER_EVENTS, qos.EVENTS)
        self._acq = Acquisition(cfg).start()
        self._diag = Diagnostics(self, self._acq.source)
        self._n_events = 0
        self.create_timer(0.02, self._drain)
        self.create_timer(p["diagnostics_period_s"], self._diagnostics)

    def _drain(self) -> None:
        log = self.get_logger()
        while not self._acq.messages.empty():
            level, text = self._acq.messages.get_nowait()
            # one call site per severity: rclpy refuses a severity change at the same line
            if level == "info":
                log.info(text)
            elif level == "warn":
                log.warning(text)
            else:
                log.error(text)
        while not self._acq.blocks.empty():
            block, events = self._acq.blocks.get_nowait()
            # the events these samples complete go first, and the block says how many were
            # sent: a subscriber that took the block before them knows they are still coming
            for ev in events:
                self._events.publish(event_msg(ev, self._n_events))
                self._n_events += 1
            self._samples.publish(block_msg(block, self._n_events))

    def _diagnostics(self) -> None:
        self._diag.publish(*acquisition_status(self._acq))
        if is_fatal(self._acq.stats):
            self.get_logger().error(self._acq.stats.last_error)
            raise SystemExit(2)

    def on_shutdown(self) -> None:
        self._acq.stop()
        self._drain()  # what was read before the stop is still published


def main(args=None) -> None:
    raise SystemExit(
        run_node(ElectrometerNode, args, name="electrometer_node", errors=(InstrumentError,))
    )


if __name__ == "__main__":
    main()
