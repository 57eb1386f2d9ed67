"""Static smoke test of the driver through pyvisa + pyvisa-sim (a GPIB resource string)."""

import re
from pathlib import Path

import pytest

from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.keithley6517b import Keithley6517B
from leaf_electrometer.transport import VisaOptions

SIM = Path(__file__).parent / "data" / "6517b_sim.yaml"


def test_gpib_resource_through_pyvisa_sim():
    k = Keithley6517B("GPIB0::27::INSTR", VisaOptions(backend=f"{SIM}@sim", timeout_s=1.0))
    try:
        assert k.id.startswith("KEITHLEY INSTRUMENTS INC.,MODEL 6517B")
        assert k.function == "voltage"  # '"VOLT:DC"' at power-up
        k.function = "charge"
        assert k.function == "charge"
        k.charge_nplc = 0.1
        assert k.charge_nplc == pytest.approx(0.1)
        k.check_errors()
        k.write(":SENS:BOGUS 1")  # unknown to the (simulated) instrument
        with pytest.raises(InstrumentError, match="-222"):
            k.check_errors()
        r = k.read()
        assert r.value == pytest.approx(8.876e-10) and r.unit == "COUL"
    finally:
        k.close()


def test_unreachable_adapter_is_a_clear_link_error():
    import socket

    with socket.socket() as sock:  # a port nobody listens on
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    resource = f"TCPIP::127.0.0.1::{port}::SOCKET"
    # pyvisa-py may report the refused connection at open or at the first I/O: either way it
    # must be an InstrumentError that names the resource and says the link is lost
    with pytest.raises(InstrumentError, match=re.escape(resource)) as info:
        k = Keithley6517B(resource, VisaOptions(timeout_s=0.5))
        k.id  # noqa: B018 - the query is the point
    assert info.value.link_lost
