"""The virtual 6517B over TCP on loopback, read through the real driver (pyvisa-py)."""

import math
import time

import numpy as np
import pytest

from leaf_common.teng import TengParams
from leaf_electrometer.errors import InstrumentError
from leaf_electrometer.keithley6517b import Keithley6517B
from leaf_electrometer.readings import FLAG_OK, FLAG_OVERFLOW, FLAG_ZERO_CHECK
from leaf_electrometer.scpi_dialect import normalise, short_form


def test_short_forms_and_optional_nodes():
    assert short_form("SENSe") == "SENS" and short_form("CHARge") == "CHAR"
    assert short_form("ERRor") == "ERR" and short_form("LAYer2") == "LAY2"
    assert normalise(":SENSe:CHARge:RANGe:UPPer") == "CHAR:RANG"
    assert normalise(":SENS:VOLT:DC:NPLC") == "VOLT:NPLC"


def test_power_up_zero_check_and_error_queue(make_rig):
    rig = make_rig()
    k = Keithley6517B(rig.resource)
    try:
        assert "6517B" in k.id
        r = k.read()
        assert r.flag == FLAG_ZERO_CHECK and r.status == "Z" and math.isnan(r.value)
        k.write(":SENS:FROB 1")  # unknown header
        k.write(":SENS:CHAR:NPLC 50")  # out of range
        k.write(":SENS:FUNC 'TEMP'")  # illegal value
        with pytest.raises(
            InstrumentError,
            match="-113 Undefined header; -222 Parameter data "
            "out of range; -224 Illegal parameter value",
        ):
            k.check_errors()
        k.check_errors()  # the queue was drained
    finally:
        k.close()


def test_long_forms_compound_and_queries(make_rig):
    rig = make_rig()
    k = Keithley6517B(rig.resource)
    try:
        # SCPI: a header without ':' continues at the level of the previous one
        k.write(":SENSe:FUNCtion 'CHARge';:SENSe:CHARge:NPLC 0.1;RANGe:UPPer 2e-9")
        assert k.function == "charge"
        assert k.charge_range == pytest.approx(2e-9)
        assert k.charge_autorange is False
        assert k.charge_nplc == pytest.approx(0.1)
        k.check_errors()
    finally:
        k.close()


def test_charge_readings_follow_the_model(make_rig):
    rig = make_rig()
    k = Keithley6517B(rig.resource)
    try:
        k.configure("charge", range_value=2e-9, nplc=0.01)
        values, stamps = [], []
        while not stamps or stamps[-1] - stamps[0] < 0.45:  # >= 2 flap cycles (5 Hz)
            r = k.read()
            assert r.flag == FLAG_OK and r.unit == "COUL"
            values.append(r.value)
            stamps.append(r.timestamp_s)
            assert len(values) < 20000, "instrument timestamps do not advance"
        # zero check left while the laminae were apart or touching: the readings swing by the
        # short-circuit charge S sigma x/(d0+x) ~ 0.89 nC at 5 mm (+- 2 pC noise, +- sampling)
        swing = max(values) - min(values)
        assert 0.8e-9 < swing < 0.95e-9
    finally:
        k.close()


def test_buffer_run_and_overflow(make_rig):
    rig = make_rig(params=TengParams(sigma_c_m2=8e-6))  # ~4 nC: beyond a fixed 2 nC range
    k = Keithley6517B(rig.resource)
    try:
        k.configure("charge", range_value=2e-9, nplc=0.01)
        k.start_buffer(200, 0.002)
        deadline = time.monotonic() + 10
        while k.buffer_count < 200 and time.monotonic() < deadline:
            time.sleep(0.05)
        readings, bad = k.buffer_data()
        assert bad == 0 and len(readings) == 200
        assert [r.number for r in readings] == list(range(200))
        tst = np.array([r.timestamp_s for r in readings])
        assert np.diff(tst) == pytest.approx(0.002, abs=1.5e-3)  # 1 ms print resolution
        flags = {r.flag for r in readings}
        assert FLAG_OVERFLOW in flags and FLAG_OK in flags  # 0.4 s = 2 cycles: both phases
    finally:
        k.close()


def test_unknown_query_times_out_as_a_lost_link(make_rig):
    # the real instrument answers nothing to an undefined query; the driver must not hang
    from leaf_electrometer.transport import VisaOptions

    rig = make_rig()
    k = Keithley6517B(rig.resource, VisaOptions(timeout_s=0.3))
    try:
        with pytest.raises(InstrumentError) as info:
            k.ask(":FROB?")
        assert info.value.link_lost
    finally:
        k.close()


def test_a_triggered_reading_is_stamped_by_the_instruments_timing_not_by_a_late_wake_up(
    monkeypatch,
):
    # :READ? integrates for NPLC line cycles from its arrival; a sleep that overshoots (a
    # loaded host: here by 3 ms) once moved the stamp with it, and made every clock anchor
    # loose by that much: stamps early by the overshoot
    import leaf_electrometer.virtual_6517b as v6517b
    from leaf_electrometer.gap_sources import flapping_gap
    from leaf_electrometer.virtual_signal import VirtualSignal

    now = {"t": 100.0}
    signal = VirtualSignal(flapping_gap(), clock=lambda: now["t"], history_s=1.0)
    now["t"] += 0.01  # the instrument's zero reads the signal's first 10 ms
    inst = v6517b.Virtual6517B(signal, line_hz=50.0)

    def sleep(s):
        now["t"] += s + 0.003

    monkeypatch.setattr(v6517b.time, "sleep", sleep)
    for cmd in (":SYST:ZCH OFF", ":SENS:FUNC 'CHAR'", ":SENS:CHAR:NPLC 1", ":SYST:TST:REL:RES"):
        inst.handle(cmd)
    now["t"] = 100.2502  # arrival; 1 NPLC at 50 Hz = 20 ms
    stamp = inst.handle(":READ?").split(",")[1]
    assert stamp == "+0000000.260secs", stamp  # 0.2502 - 0.01 (the reset) + 0.02
    # a timer run: the first reading ends its integration 20 ms after the :INIT arrives
    for cmd in (":TRAC:CLE", ":TRAC:POIN 10", ":TRAC:FEED:CONT NEXT", ":TRIG:SOUR TIM"):
        inst.handle(cmd)
    inst.handle(":TRIG:TIM 0.05")
    inst.handle(":TRIG:COUN 3")
    t_init = now["t"]
    inst.handle(":INIT")
    now["t"] = t_init + 0.5
    stamps = [part for part in inst.handle(":TRAC:DATA?").split(",") if part.endswith("secs")]
    first = float(stamps[0][:-4])
    assert first == pytest.approx(t_init - 100.01 + 0.02, abs=6e-4)


def _reference_take_due(inst):
    """The per-reading buffer fill the batched one replaced (one integration each)."""

    def take_due(k, end, t_first, period, now):
        n = 0
        while k + n < end:
            t_k = t_first + (k + n) * period
            if t_k > now:
                break
            inst.buffer.append(inst._format(inst._integrate(t_k), t_k, k + n))
            n += 1
        return n

    return take_due


@pytest.mark.parametrize("func, adis", [("VOLT", False), ("CHAR", True), ("CHAR", False)])
def test_the_batched_buffer_fill_gives_the_per_reading_readings(func, adis):
    """The ring's readings computed in one pass per request are those of one integration per
    reading: the same numbers, stamps, status and noise stream, values within a few ulp;
    polled at irregular times (a late poll brings hundreds at once), through an
    auto-discharge of the charge integrator and the ring's overwrite."""
    from leaf_electrometer.gap_sources import flapping_gap
    from leaf_electrometer.virtual_6517b import Virtual6517B
    from leaf_electrometer.virtual_signal import VirtualSignal

    replies = []
    for batched in (True, False):
        now = {"t": 0.0}
        signal = VirtualSignal(flapping_gap(), clock=lambda now=now: now["t"], history_s=2.0)
        inst = Virtual6517B(signal, seed=5)
        if not batched:
            inst._take_due = _reference_take_due(inst)
        setup = f":SYST:ZCH OFF;:SENS:FUNC '{func}';:SENS:{func}:NPLC 0.01"
        if adis:
            setup += ";:SENS:CHAR:ADIS ON;:SENS:CHAR:ADIS:LEV 2e-10"
        inst.handle(setup)
        inst.handle(":TRAC:CLE;:TRAC:POIN 300;:TRAC:FEED:CONT ALW;:TRIG:SOUR TIM")
        inst.handle(":TRIG:TIM 0.002;:TRIG:COUN INF;:INIT")
        got = []
        for dt in [0.05, 0.0013, 0.7, 0.05, 0.0, 0.002, 0.4, 0.05]:
            now["t"] += dt
            got.append(inst.handle(":TRAC:DATA?").split(","))
        replies.append(got)
    new, old = replies
    assert [len(r) for r in new] == [len(r) for r in old]
    assert sum(len(r) for r in new) > 3 * 600  # several full rings of 300 readings
    for a, b in zip(new, old):
        assert a[1::3] == b[1::3] and a[2::3] == b[2::3]  # stamps, numbers
        va = np.array([float(x[:13]) for x in a[0::3]])  # '+1.234567E-09'
        vb = np.array([float(x[:13]) for x in b[0::3]])
        assert [x[13:] for x in a[0::3]] == [x[13:] for x in b[0::3]]  # status + unit
        assert va == pytest.approx(vb, rel=2e-6, abs=1e-15)  # the print's 7th digit at most


def test_a_ring_read_comes_off_the_socket_in_few_reads(make_rig):
    """A ring read of the defaults (~94 kB) arrives whole, in one or two of pyvisa-py's
    session reads (it took five of 20 kB, each five 4 kB recvs with a scan of everything
    held for the terminator: 0.3 ms CPU per poll, 0.12 ms now); the next reply follows
    intact."""
    from leaf_electrometer.transport import VisaTransport

    rig = make_rig()
    inst = rig.instrument
    inst.handle(":SYST:ZCH OFF;:SENS:FUNC 'VOLT'")
    with inst.lock:  # a full 4 s ring at 2 ms, as after 4 s of a running ring
        t_k = np.arange(2000) * 0.002
        inst.buffer = inst._format_many(np.full(2000, -1.5e-3), t_k + inst.t_zero, 4000)
    t = VisaTransport(rig.resource)
    try:
        session = t._inst.visalib.sessions[t._inst.session]
        reads = []
        read = session.read
        session.read = lambda count: reads.append(count) or read(count)
        reply = t.query(":TRAC:DATA?")
        assert len(reply) > 80_000 and reply.count("RDNG#") == 2000 and not reply.endswith(",")
        assert len(reads) <= 2
        assert t.query("*IDN?").startswith("KEITHLEY")
    finally:
        t.close()
