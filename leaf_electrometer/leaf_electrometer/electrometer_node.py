"""electrometer_node: a Keithley 6517B (GPIB / serial / TCP adapter via VISA) or a recorded file
-> /electrometer/samples (one SampleBlock per buffer run), /electrometer/events, /diagnostics.

All instrument work happens in leaf_electrometer.acquisition (no rclpy); this node only wires
parameters and topics. Instrument parameters are read at start (restart to change them).
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node

from leaf_electrometer.acquisition import Acquisition, AcquisitionConfig, is_fatal
from leaf_electrometer.node_main import run_node
from leaf_electrometer.node_msgs import TERMINATORS, block_msg, diagnostics_msg, event_msg
from leaf_electrometer.node_params import declare, values
from leaf_electrometer.transport import VisaOptions
from leaf_interfaces.msg import ContactEvent, SampleBlock

PARAMS = {
    "resource": ("TCPIP::127.0.0.1::5025::SOCKET", "VISA resource (GPIB0::27::INSTR, "
                 "ASRL/dev/ttyUSB0::INSTR, TCPIP::host::port::SOCKET) or file:<path.csv>",
                 ("GPIB*", "ASRL*", "TCPIP*", "USB*", "file:*")),
    "function": ("charge", "measurement function", ("charge", "current", "voltage",
                                                      "resistance")),
    "range": (0.0, "fixed range (expected max reading, in the function's unit); 0 = autorange",
              (0.0, 210e15)),
    "nplc": (0.01, "integration time [power-line cycles]", (0.01, 10.0)),
    "buffer_points": (500, "readings per buffer run (= per SampleBlock)", (2, 50000)),
    "interval_s": (0.002, "timer trigger interval = sample period [s]", (0.001, 1000.0)),
    "zero_correct": (False, "acquire and enable zero correction at start", None),
    "auto_discharge": (False, "charge auto-discharge (resets Q at the level)", None),
    "baud_rate": (9600, "serial (ASRL) baud rate, as set on the front panel", (300, 115200)),
    "xonxoff": (False, "serial XON/XOFF flow control", None),
    "termination": ("LF", "read/write terminator: LF (GPIB, TCP), CR or CRLF (RS-232)",
                    tuple(TERMINATORS)),
    "timeout_s": (3.0, "I/O timeout [s]", (0.1, 60.0)),
    "realtime": (True, "file sources: replay at the file's own rate (false: as fast as possible)",
                 None),
    "threshold_sigma": (8.0, "event threshold [noise sigmas]", (2.0, 100.0)),
    "impact_polarity": (-1, "sign of the signal at impact (contact): -1 or +1",
                        frozenset({-1, 1})),
    "window_s": (0.01, "half window for charge/energy per event [s]", (0.001, 1.0)),
    "load_ohm": (10e6, "load the energy per event refers to [Ohm]", (1.0, 1e15)),
    "diagnostics_period_s": (1.0, "period of /diagnostics [s]", (0.1, 60.0)),
}


class ElectrometerNode(Node):
    def __init__(self) -> None:
        super().__init__("electrometer_node")
        declare(self, PARAMS)
        p = values(self, PARAMS)
        term = TERMINATORS[p["termination"]]
        cfg = AcquisitionConfig(
            resource=p["resource"], function=p["function"],
            range_value=p["range"] or None, nplc=p["nplc"], points=p["buffer_points"],
            interval_s=p["interval_s"], zero_correct=p["zero_correct"],
            auto_discharge=p["auto_discharge"], realtime=p["realtime"],
            visa=VisaOptions(timeout_s=p["timeout_s"], read_termination=term,
                             write_termination=term, baud_rate=p["baud_rate"],
                             xonxoff=p["xonxoff"]),
            detector={"threshold_sigma": p["threshold_sigma"],
                      "impact_polarity": p["impact_polarity"], "window_s": p["window_s"],
                      "load_ohm": p["load_ohm"]})
        self._samples = self.create_publisher(SampleBlock, "/electrometer/samples", 10)
        self._events = self.create_publisher(ContactEvent, "/electrometer/events", 50)
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._acq = Acquisition(cfg).start()
        self._n_events = 0
        self.create_timer(0.02, self._drain)
        self.create_timer(p["diagnostics_period_s"], self._diagnostics)

    def _drain(self) -> None:
        while not self._acq.blocks.empty():
            block, events = self._acq.blocks.get_nowait()
            self._samples.publish(block_msg(block))
            for ev in events:
                self._events.publish(event_msg(ev, self._n_events))
                self._n_events += 1

    def _diagnostics(self) -> None:
        self._diag.publish(diagnostics_msg(self, self._acq))
        if is_fatal(self._acq.stats):
            self.get_logger().error(self._acq.stats.last_error)
            raise SystemExit(2)

    def destroy_node(self) -> None:
        self._acq.stop()
        self._drain()  # what was read before the stop is still published
        super().destroy_node()


def main(args=None) -> None:
    run_node("electrometer_node", ElectrometerNode, args)


if __name__ == "__main__":
    main()
